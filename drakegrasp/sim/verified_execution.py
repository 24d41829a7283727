"""``execute --verify planar``: execute the best grasp that the cell can execute and that holds.

The camera plan's grasps are taken in the planner's order
(:func:`~drakegrasp.planning.planner.planner_order`). Each is first planned for execution (reach,
palm yaw, probe room: no simulation, a few milliseconds), then held in the planar contact check on
the camera's own outline (:class:`~drakegrasp.sim.planar_check.PlanarCheck`, a few seconds). The
first that passes both is executed; the result lists why each better one was passed over.
"""

from __future__ import annotations


def verified_execution_plan(camera_plan, facts, tip, height_at, params, q_reference, top: int,
                            check_params=None):
    """(ExecutionPlan, LoopResult) of the camera plan's first ``top`` grasps: the plan of the
    first executable grasp that the planar check holds, or a plan that is not executable, whose
    reason is the loop's message."""
    from drakegrasp.execution.plan import ExecutionPlan, plan_execution
    from drakegrasp.sim.planar_check import PlanarCheck, part_body
    from drakegrasp.verification.loop import first_that_holds, why_passed_over

    result = camera_plan.camera
    shift = camera_plan.X_T_camera_model[:2, 3]
    material_T = camera_plan.material_T()
    found, points = result.immobilizing, result.context.points
    plans = []  # the execution plan of each grasp accepted for the check, in order

    def accept(index: int) -> str:
        rows = found.points[index]
        grasp_T = (points.contacts[rows] + shift, points.normals[rows])
        plan = plan_execution([grasp_T], material_T, facts, tip, height_at, params, q_reference=q_reference)
        if not plan.executable:
            return f"not executable: {plan.reason}"
        plans.append(plan)
        return ""

    planner = result.context.params
    check = PlanarCheck(part_body(camera_plan.camera_model, None, check_params), planner.finger_radius,
                        planner.n_fingers, check_params)
    loop = first_that_holds(result, check, top, accept=accept)
    skipped = [{"rank": c.rank - 1, "reason": why_passed_over(c)} for c in loop.passed_over]
    if loop.chosen is None:
        return ExecutionPlan(None, [], None, skipped, loop.message, 0.0), loop
    plan = plans[-1]  # the chosen grasp is the last one accepted: the loop stops when it holds
    plan.grasp_rank, plan.skipped = loop.chosen.rank - 1, skipped
    return plan, loop
