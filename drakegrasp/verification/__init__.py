"""Verification (core, no Drake): which grasps to check, what the planner says of them, and the verdicts.

The contact simulations that check them are in :mod:`drakegrasp.sim` (the planar check, and the
full check of a grasp executed in the cell). Here, each in its module:

- :mod:`~drakegrasp.verification.ranking` - :func:`ranked`: the immobilizing grasps of a
  :class:`~drakegrasp.planning.result.PlanResult` (which keeps its planning context), best first
  (the planner's optimum, then by Q_g);
- :mod:`~drakegrasp.verification.contacts` - :func:`contacts_verdict`: the planner's own verdict
  on contacts given by hand, carried to the nearest points of the model's edge as
  :func:`~drakegrasp.planning.check_grasp.check_grasp` does (``immobilizing``, ``rejected`` by a
  step, or ``not a candidate`` and why);
- :mod:`~drakegrasp.verification.sampling` - :func:`sample`: K immobilizing grasps and K rejected
  candidates, the rejected spread evenly over the steps that rejected any;
- :mod:`~drakegrasp.verification.selection` - :func:`select_grasps`: one of the three, as the
  ``verify`` command's flags choose;
- :mod:`~drakegrasp.verification.planar_params` - the planar check's parameters
  (:class:`PlanarCheckParams`) and the friction coefficients;
- :mod:`~drakegrasp.verification.verdict` - the planar check's and the planner's verdicts on one
  grasp, and the metric types; :mod:`~drakegrasp.verification.agreement` - how far planner and
  simulation agree over many grasps;
- :mod:`~drakegrasp.verification.full` - the full check's parameters and verdict;
  :mod:`~drakegrasp.verification.closing` - fingers closed on the true part along their approach;
  :mod:`~drakegrasp.verification.loop` - the first of the top grasps that a check holds.

Import the modules themselves (``from drakegrasp.verification.ranking import ranked``): this
package loads nothing.
"""
