"""Benchmarks: what ``drakegrasp bench`` measures, one module per thing measured.

A package of its own outside the core: nothing in the core, the Drake layer or the other front
ends imports it; the ``bench`` command (:mod:`drakegrasp.cli.bench`) is its caller. Its modules
may use the core and the Drake layer alike. Each returns its report as a dict (the command's
``--json``) and prints nothing.
"""
