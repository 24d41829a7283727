"""Execution planning (pure: no pydrake): a planned grasp -> palm pose, six finger positions, checks.

- :class:`~.params.ExecutionParams`: every choice, one named field;
  :class:`~.params.PartFacts`, :class:`~.params.Fingertip`: what execution knows of the part and tip;
- :func:`~.plan.plan_execution` -> :class:`~.plan.ExecutionPlan` (palm placement
  :class:`~.palm.PalmPlacement`, per finger :class:`~.positions.FingerPlan`);
- :func:`~.positions.with_probed_height`: a finger's plan once probing measured its height.

The simulated execution in the station is :mod:`drakegrasp.sim.execute`.
"""
