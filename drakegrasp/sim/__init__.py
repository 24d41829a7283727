"""Simulation in Drake (the Drake layer): the planar check of a grasp and the loads it applies.

:class:`~drakegrasp.sim.planar_check.PlanarCheck` holds a part in the plane between frictionless
servoed fingertips and disturbs it (:mod:`drakegrasp.sim.planar_check`, with the
:class:`~drakegrasp.sim.disturbance.DisturbanceSource` of :mod:`drakegrasp.sim.disturbance`);
its verdicts are the core types of :mod:`drakegrasp.verification.verdict`. Import the modules
themselves (``from drakegrasp.sim.planar_check import PlanarCheck``): this package loads nothing.
"""
