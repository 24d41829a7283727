"""Builds the fast planner's optional compiled kernel; the rest of the build is in pyproject.toml.

Without a C compiler the package installs all the same and the fast planner runs its numpy
code (same results). -ffp-contract=off keeps every multiply and add separate, as numpy's.
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("drakegrasp.planning._kernel", ["drakegrasp/planning/_kernel.c"],
                             extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"],
                             optional=True)])
