"""Execution planning: a planned grasp -> the palm pose, the six positions of every finger, the checks.

:func:`plan_execution` tries the planner's immobilizing grasps best first; the first that can be
executed (a probe point and a drop point for every contact, the palm placed with every position
inside the joint ranges, no fingertip meeting another, the arm reaching the palm) is the plan,
and the result says why each better one could not be. "No executable grasp" is a result.
Numbers and shapely only: no pydrake.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable, Optional

import numpy as np

from drakegrasp.execution.palm import PalmPlacement, finger_joint_positions, parked_T, place_palm, to_palm
from drakegrasp.execution.params import ExecutionParams, Fingertip, PartFacts
from drakegrasp.execution.positions import POSITION_NAMES, FingerPlan, MaterialQueries, finger_plan, grip_friction
from drakegrasp.execution.conflicts import fingertip_conflicts
from drakegrasp.execution.touch_plan import TouchPlan, assign_touches, plan_touches

#: How many of the best grasps are tried before giving up.
MAX_GRASPS_TRIED = 20


@dataclass
class ExecutionPlan:
    """The palm placement and, per finger (in finger order), its six positions in T.

    ``grasp_rank`` is the rank (0 = the planner's optimum) of the grasp executed; ``skipped`` says
    why each better grasp could not be executed. ``fingers`` is empty and ``palm`` None when no
    grasp can be (``reason`` then says why the last one tried failed). ``grip_basis`` and
    ``grip_friction`` say how the grip force was planned
    (:func:`~drakegrasp.execution.positions.grip_friction`), ``fingertip_friction`` the
    fingertips' own friction with the part. ``touches`` are the touch localisation's moves
    (:mod:`drakegrasp.execution.touch_plan`; None when it is off; not ``planned``, with the
    reason, when the grasp is executed where the camera put it).
    """

    palm: Optional[PalmPlacement]
    fingers: list[FingerPlan]
    grasp_rank: Optional[int]
    skipped: list[dict] = field(default_factory=list)
    reason: str = ""
    seconds: float = 0.0
    grip_basis: str = ""
    grip_friction: Optional[float] = None
    fingertip_friction: Optional[float] = None
    touches: Optional[TouchPlan] = None

    @property
    def executable(self) -> bool:
        return self.palm is not None

    def hand_joint_positions(self, name: str) -> np.ndarray:
        """The nine finger joint positions (m) that put every finger at its position ``name``."""
        q = np.zeros(3 * len(self.fingers))
        for plan in self.fingers:
            p_HF = to_palm(getattr(plan, name), self.palm.X_TH)[0]
            q[3 * (plan.finger - 1):3 * plan.finger] = finger_joint_positions(plan.finger, p_HF)
        return q

    def to_dict(self) -> dict:
        return {"executable": self.executable, "grasp_rank": self.grasp_rank, "skipped": self.skipped,
                "reason": self.reason, "palm": None if self.palm is None else self.palm.to_dict(),
                "grip": {"basis": self.grip_basis, "friction": self.grip_friction,
                         "fingertip_friction": self.fingertip_friction},
                "fingers": [f.to_dict() for f in self.fingers],
                "touches": None if self.touches is None else self.touches.to_dict()}


def plan_grasp_execution(contacts_T, normals_T, queries: MaterialQueries, part: PartFacts, tip: Fingertip,
                         height_at: Callable[[np.ndarray], float], params: ExecutionParams,
                         q_reference=None, touches: Optional[TouchPlan] = None
                         ) -> tuple[Optional[PalmPlacement], list[FingerPlan], str, Optional[TouchPlan]]:
    """Palm placement, finger plans and the touches (assigned to the fingers, or not planned with
    the reason) for one grasp (contacts and normals in T), or (None, [], reason, None). The palm
    is placed for the grasp's and the touches' positions together; where none fits both, for the
    grasp's alone, and the grasp is executed where the camera put it."""
    n = len(contacts_T)
    plans = []
    for k, (c, normal) in enumerate(zip(contacts_T, normals_T)):
        plan, why = finger_plan(k + 1, c, normal, queries, part, tip, n, params, height_at)
        if plan is None:
            return None, [], why.replace(f"finger {k + 1}", f"contact {k + 1}"), None
        plans.append(plan)
    xy = [np.array([getattr(p, name)[:2] for name in POSITION_NAMES]) for p in plans]
    z_low = min(min(p.grasp[2], p.height_estimate - params.probe_depth) for p in plans)
    z_low = max(z_low, params.table_clearance)
    z_high = max(p.probe[2] for p in plans)
    palm = None
    if touches is not None and touches.fingers:
        low, high = touches.heights()
        palm, _ = place_palm(xy, (max(min(z_low, low), params.table_clearance), max(z_high, high)), part.top,
                             params.joint_margin, params.palm_clearance, params.yaw_steps, q_reference,
                             also_T=touches.points_T())
        touches = assign_touches(touches, palm.X_TH, tip, params) if palm is not None else \
            replace(touches, reason="no palm placement reaches the touches and the grasp together")
    if palm is None:
        palm, why = place_palm(xy, (z_low, z_high), part.top, params.joint_margin, params.palm_clearance,
                               params.yaw_steps, q_reference)
    if palm is None:
        return None, [], why, None
    plans = sorted((_renumbered(p, palm.fingers[k]) for k, p in enumerate(plans)), key=lambda p: p.finger)
    conflict = fingertip_conflicts(plans, parked_T(palm.X_TH), tip, params)
    if conflict:
        return None, [], conflict, None
    return palm, plans, "", touches


def _renumbered(plan: FingerPlan, finger: int) -> FingerPlan:
    return replace(plan, finger=finger)


def plan_execution(grasps_T: list[tuple[np.ndarray, np.ndarray]], material_T, part: PartFacts, tip: Fingertip,
                   height_at: Callable[[np.ndarray], float], params: ExecutionParams | None = None,
                   q_reference=None) -> ExecutionPlan:
    """The execution of the best executable grasp of ``grasps_T`` (best first: (contacts, normals)
    per grasp, N x 2 each, m, in T) on the part whose material (a shapely geometry in T) and top
    heights (``height_at(p_T) -> z``, m: an estimate such as the palm camera's depth) are given."""
    params = params or ExecutionParams()
    t = time.perf_counter()
    skipped = []
    why = "the planner found no immobilizing grasp"
    queries = MaterialQueries(material_T, tip.radius + params.probe_margin)
    mu, basis = grip_friction(part, tip, params)
    grip = {"grip_basis": basis, "grip_friction": mu, "fingertip_friction": part.friction}
    touches = plan_touches(material_T, part, tip, height_at, params) if params.localise_by_touch else None
    for rank, (contacts, normals) in enumerate(grasps_T[:MAX_GRASPS_TRIED]):
        palm, plans, why, touched = plan_grasp_execution(np.asarray(contacts), np.asarray(normals), queries, part,
                                                         tip, height_at, params, q_reference, touches)
        if palm is not None:
            return ExecutionPlan(palm, plans, rank, skipped, "", time.perf_counter() - t, **grip, touches=touched)
        skipped.append({"rank": rank, "reason": why})
    return ExecutionPlan(None, [], None, skipped, why, time.perf_counter() - t, **grip)
