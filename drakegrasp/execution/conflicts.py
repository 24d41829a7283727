"""Whether the fingers' moves bring two fingertips together (execution planning's check).

Plain numbers and shapely: no pydrake.
"""

from __future__ import annotations

import numpy as np
import shapely

from drakegrasp.execution.params import ExecutionParams, Fingertip
from drakegrasp.execution.positions import FingerPlan


def _segments_apart(a0, a1, b0, b1) -> float:
    return float(shapely.LineString([a0, a1]).distance(shapely.LineString([b0, b1]))) if \
        not (np.allclose(a0, a1) and np.allclose(b0, b1)) else float(np.linalg.norm(np.subtract(a0, b0)))


def fingertip_conflicts(plans: list[FingerPlan], parked_T: dict[int, np.ndarray], tip: Fingertip,
                        params: ExecutionParams) -> str:
    """Why the fingers' moves would bring two fingertips together, or "".

    Fingers probe one at a time (parked -> Probe -> Contact -> Retract -> Drop), the others
    waiting at their parked corners or Drop points, all at the safe height; then all move
    together Drop -> Approach -> Grasp.
    """
    gap = 2 * tip.radius + params.fingertip_clearance
    waiting = {p.finger: np.asarray(parked_T[p.finger]) for p in plans}
    for plan in plans:
        moves = [(waiting[plan.finger], np.asarray(plan.probe[:2])), (np.asarray(plan.probe[:2]),
                                                                       np.asarray(plan.drop[:2]))]
        for other in plans:
            if other.finger == plan.finger:
                continue
            for start, end in moves:
                if _segments_apart(start, end, waiting[other.finger], waiting[other.finger]) < gap:
                    return f"fingers {plan.finger} and {other.finger} would meet while finger {plan.finger} probes"
        waiting[plan.finger] = np.asarray(plan.drop[:2])
    for i, a in enumerate(plans):
        for b in plans[i + 1:]:
            if _segments_apart(a.drop[:2], a.grasp[:2], b.drop[:2], b.grasp[:2]) < gap:
                return f"fingers {a.finger} and {b.finger} would meet on the way to the grasp"
    return ""
