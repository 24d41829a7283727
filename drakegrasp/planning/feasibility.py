"""The planner's feasibility steps: what a hand can place and where the second-order model holds.

Run on the grasps that pass the paper's four steps (method.md section 4), in every planner
alike (the reference planner one grasp at a time, the array planners on their survivors of
step 4 with these functions), and counted in ``PlanResult.rejected`` under their own names:

- ``finger_gap``: every two fingers' discs keep ``PlannerParams.finger_gap`` R_f between them
  (grasp points at least (2 + finger_gap) R_f apart);
- ``segment_end``: every contact lies at least ``PlannerParams.segment_end_margin`` dg along its
  segment from the segment's ends (:func:`~drakegrasp.planning.grasp_points.segment_end_distances`),
  plus ``segment_end_slide`` times the slide the settled step 4 predicts under its disturbance.

A parameter of 0 switches its step off.
"""

from __future__ import annotations

import numpy as np

#: Relative slack of both comparisons: a distance within this fraction of its limit passes, so
#: that edge points laid at exact multiples of the spacing are not decided by rounding.
FEASIBILITY_SLACK = 1e-9


def min_gap_distance(params) -> float:
    """Least distance (m) between two grasp points of a grasp: (2 + finger_gap) R_f."""
    return (2.0 + params.finger_gap) * params.finger_radius


def min_end_distance(params) -> float:
    """Least distance (m) of a contact from its segment's ends: segment_end_margin dg."""
    return params.segment_end_margin * params.path_displacement


def fingers_apart(g: np.ndarray, params) -> np.ndarray:
    """bool[M]: the grasps whose grasp points g (M, n, 2) all keep the finger gap."""
    if params.finger_gap <= 0 or len(g) == 0:
        return np.ones(len(g), dtype=bool)
    limit = min_gap_distance(params) * (1.0 - FEASIBILITY_SLACK)
    n = g.shape[1]
    ok = np.ones(len(g), dtype=bool)
    for a in range(n):
        for b in range(a + 1, n):
            d = g[:, a] - g[:, b]
            ok &= np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]) >= limit
    return ok


def end_limits(params, slide=None) -> np.ndarray | float:
    """Least distance (m) of a contact from its segment's ends: segment_end_margin dg, plus
    segment_end_slide times each grasp's predicted ``slide`` (m; None or 0 where not predicted)."""
    limit = min_end_distance(params)
    if slide is None or params.segment_end_slide <= 0:
        return limit
    return limit + params.segment_end_slide * np.asarray(slide, float)


def clear_of_ends(end_distance: np.ndarray, params, slide=None) -> np.ndarray:
    """bool[M]: the grasps whose contacts' end distances (M, n, 2: back to the start, on to the end
    of each contact's segment; m) all keep the margin (:func:`end_limits` with each grasp's
    predicted ``slide``, M metres, or None)."""
    if params.segment_end_margin <= 0 or len(end_distance) == 0:
        return np.ones(len(end_distance), dtype=bool)
    limit = np.broadcast_to(end_limits(params, slide) * (1.0 - FEASIBILITY_SLACK), (len(end_distance),))
    return np.all(end_distance >= limit[:, None, None], axis=(1, 2))


def feasibility_masks(ctx, rows: np.ndarray, slide=None) -> tuple[np.ndarray, np.ndarray]:
    """(finger gap kept, segment ends kept) of grasps given as point rows (M, n) of ``ctx.points``,
    with each grasp's predicted slide under load (m) or None."""
    pts, params = ctx.points, ctx.params
    rows = np.asarray(rows, dtype=np.int64).reshape(-1, params.n_fingers)
    apart = fingers_apart(pts.g[rows], params)
    if pts.end_distance is None:
        return apart, np.ones(len(rows), dtype=bool)
    return apart, clear_of_ends(pts.end_distance[rows], params, slide)
