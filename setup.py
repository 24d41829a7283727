"""The build steps pyproject.toml cannot say: the optional compiled kernel and the model package.

- The fast planner's kernel: without a C compiler the package installs all the
  same and the fast planner runs its numpy code (same results).
  -ffp-contract=off keeps every multiply and add separate, as numpy's.
- The Drake model package: the repository's top-level ``models/`` folder is
  shipped inside the wheel as ``drakegrasp/models`` (package data of
  ``drakegrasp.models``); an editable install reads ``models/`` in place
  (:func:`drakegrasp.hardware.package.package_dir`).
"""

from setuptools import Extension, find_packages, setup

setup(packages=find_packages(include=["drakegrasp", "drakegrasp.*"]) + ["drakegrasp.models"],
      package_dir={"drakegrasp.models": "models"},
      package_data={"drakegrasp.models": ["*.xml", "*.yaml", "**/*.urdf", "**/*.sdf", "**/*.obj", "**/*.yaml"]},
      ext_modules=[Extension("drakegrasp.planning._kernel", ["drakegrasp/planning/_kernel.c"],
                             extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"],
                             optional=True)])
