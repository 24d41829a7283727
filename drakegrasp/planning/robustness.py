"""How well a grasp survives small errors of where its contacts are (drakegrasp's robust choice).

The optimum by Q_g sits where stiffness and area are largest, often at the edge of what the tests
accept: a contact near a corner, a settle just inside its tolerance. The robustness of a grasp is
the share of ``robust_samples`` perturbed copies of it that the planner's own tests still accept:
each contact slid along its edge by a normal draw of ``contact_position_error`` (m) and its
normal turned by one of ``contact_normal_error`` (rad), then steps 1 to 4, the stiffness step and
the feasibility steps applied to the copy (a contact slid off its segment fails, and so does a
copy one of whose fingertip discs cuts into the part elsewhere, as in a bay barely wider than
the fingertip, or where the whole grasp shifted by a two-dimensional draw of the same error
would lower a fingertip onto the part, as in a hole barely wider than the fingertip). The errors
default to the model's resolution: one pixel footprint and half a degree for an image, a drawing
tolerance for analytic input (``ANALYTIC_POSITION_ERROR``, ``ANALYTIC_NORMAL_ERROR``). The draws of
a grasp come from a generator seeded with ``robust_seed`` and the grasp's enumeration key, so a
grasp's figure does not depend on which others were evaluated.

The planner's choice (:func:`robust_choice`) is the best grasp by Q_g among those whose robustness
is at least ``robustness_threshold`` (Dex-Net's robust quality does the same for force closure),
found by evaluating the immobilizing grasps best first, ``ROBUST_BATCH`` at a time, at most
``robust_candidates`` of them; when none of those passes, the most robust of them is chosen and
the result says so.

A copy's contact moves along the edge's osculating circle (curvature kappa, exact on an analytic
side or arc), the grasp point follows at R_f along the turned normal, and its motions by +-dg
along the grown edge's osculating circle (curvature kappa / (1 - kappa R_f)).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

#: Contact position error (m, standard deviation along the edge) of analytic input (an outline
#: drawing or a built-in example): a drawing tolerance.
ANALYTIC_POSITION_ERROR = 0.1e-3
#: Normal direction error (rad, standard deviation) of analytic input.
ANALYTIC_NORMAL_ERROR = math.radians(0.25)
#: Normal direction error (rad) of image input: the tangents of the palm camera's edges err by
#: 0.1 to 0.7 degrees (part2), docs/limits.md.
IMAGE_NORMAL_ERROR = math.radians(0.5)
#: Offsets tried, from 0 to ``PlannerParams.lowering_clearance``, for where a finger is lowered.
LOWERING_STEPS = 4
#: Grasps evaluated together while looking for the robust optimum.
ROBUST_BATCH = 8


def error_model(ctx) -> tuple[float, float]:
    """(position error m, normal error rad) of the robustness figure for ``ctx``: the parameters',
    else one pixel footprint and ``IMAGE_NORMAL_ERROR`` for an image, the analytic defaults otherwise."""
    p, model = ctx.params, ctx.model
    image = model.pixel_size is not None
    position = p.contact_position_error if p.contact_position_error is not None else \
        (model.pixel_size if image else ANALYTIC_POSITION_ERROR)
    normal = p.contact_normal_error if p.contact_normal_error is not None else \
        (IMAGE_NORMAL_ERROR if image else ANALYTIC_NORMAL_ERROR)
    return float(position), float(normal)


def _arc_step(kappa: np.ndarray, d) -> tuple[np.ndarray, np.ndarray]:
    """(along the tangent, along the normal) of a move by arc length d on a circle of curvature kappa
    that curves towards the normal (a line where kappa = 0): sin(kappa d) / kappa, (1 - cos) / kappa."""
    x = kappa * d
    along = d * np.sinc(x / np.pi)
    half = np.sinc(x / (2.0 * np.pi))
    return along, 0.5 * x * d * half * half


def perturbed_points(points, rows: np.ndarray, slides: np.ndarray, turns: np.ndarray, params):
    """A GraspPointSet of the copies: grasp m's copy p has its fingers' rows ``rows[m]`` slid by
    ``slides[m, p]`` (m, along each tangent) and turned by ``turns[m, p]`` (rad); the copies' rows
    are m P + p times the fingers, finger by finger. Also the bool[M P] of copies whose every
    contact stayed on its segment."""
    from drakegrasp.planning.grasp_points import GraspPointSet

    M, P, n = slides.shape
    r = np.broadcast_to(rows[:, None, :], (M, P, n)).reshape(-1)
    d, e = slides.reshape(-1), turns.reshape(-1)
    c, t, nrm, kappa = points.contacts[r], points.tangents[r], points.normals[r], points.curvature[r]
    along, across = _arc_step(kappa, d)
    contact = c + along[:, None] * t + across[:, None] * nrm
    angle = kappa * d + e  # the edge's tangent turns with the slide along a curve, then by the error
    cos, sin = np.cos(angle), np.sin(angle)
    tangent = cos[:, None] * t + sin[:, None] * nrm
    normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)
    R, dg = params.finger_radius, params.path_displacement
    g = contact + R * normal
    kg = kappa / (1.0 - kappa * R)
    along_g, across_g = _arc_step(kg, dg)
    g_plus = g + along_g[:, None] * tangent + across_g[:, None] * normal
    along_m, across_m = _arc_step(kg, -dg)
    g_minus = g + along_m[:, None] * tangent + across_m[:, None] * normal
    ends = points.end_distance[r] + np.stack([d, -d], axis=1) if points.end_distance is not None else None
    on_segment = np.ones(len(r), dtype=bool) if ends is None else np.all(ends >= 0.0, axis=1)
    copies = GraspPointSet(contacts=contact, tangents=tangent, normals=normal, g=g, g_plus=g_plus, g_minus=g_minus,
                           segment_of_point=points.segment_of_point[r], segments=points.segments,
                           starts=points.starts, is_concave=points.is_concave, is_hole=points.is_hole, n_infeasible=0,
                           curvature=kappa, end_distance=ends)
    return copies, on_segment.reshape(M * P, n).all(axis=1)


def accepted(ctx, copies, sigma: np.ndarray) -> np.ndarray:
    """bool[K]: copies (rows 0 .. K n - 1, n fingers each, in cyclic order) that pass steps 1 to 4,
    the stiffness step and the feasibility steps, each as its grasp's type (sigma +1 / -1)."""
    from drakegrasp.planning.feasibility import feasibility_masks
    from drakegrasp.planning.vectorized import side_stretch_table, step1_mask, step2_mask, step3_mask, step4_rows

    n = ctx.params.n_fingers
    rows = np.arange(len(copies.g)).reshape(-1, n)
    trial = replace(ctx, points=copies)
    ok = np.zeros(len(rows), dtype=bool)
    for s in (+1, -1):
        chosen = np.flatnonzero(sigma == s)
        if not len(chosen):
            continue
        sub = rows[chosen]
        table = side_stretch_table(trial, sub, s)
        good = step1_mask(table)
        good[good] = step2_mask(table[good])
        good[good] = step3_mask(trial, copies.g[sub[good]], s)
        if good.any():
            ok4, _, firm, slide = step4_rows(trial, sub[good])
            apart, clear = feasibility_masks(trial, sub[good], slide)
            good[good] = ok4 & firm & apart & clear
        ok[chosen] = good
    return ok


def _lowering_points(ctx, rows: np.ndarray) -> np.ndarray:
    """(M, n, 2): where each finger of the grasps ``rows`` is lowered: on its normal through g, at
    the one of ``LOWERING_STEPS`` offsets from 0 to ``lowering_clearance`` with the most room."""
    pts, p = ctx.points, ctx.params
    g, nrm = pts.g[rows], pts.normals[rows]
    offsets = np.linspace(0.0, p.lowering_clearance, LOWERING_STEPS)
    candidates = g[:, :, None, :] + offsets[None, None, :, None] * nrm[:, :, None, :]
    room = ctx.grown.clearance(candidates.reshape(-1, 2)).reshape(candidates.shape[:3])
    best = np.argmax(room, axis=2)
    return np.take_along_axis(candidates, best[:, :, None, None], axis=2)[:, :, 0, :]


def robustness(ctx, found, indices) -> np.ndarray:
    """The robustness (share of accepted copies, module docstring) of the immobilizing grasps
    ``indices`` of ``found`` (an ImmobilizingSet over ``ctx``'s points)."""
    p = ctx.params
    indices = np.asarray(indices, dtype=np.int64)
    if p.robust_samples <= 0 or len(indices) == 0:
        return np.full(len(indices), np.nan)
    position, normal = error_model(ctx)
    n, P = p.n_fingers, p.robust_samples
    slides = np.empty((len(indices), P, n))
    turns = np.empty((len(indices), P, n))
    shifts = np.empty((len(indices), P, 2))
    for j, i in enumerate(indices.tolist()):
        rng = np.random.default_rng([p.robust_seed, int(found.key[i])])
        slides[j] = rng.normal(0.0, position, (P, n))
        turns[j] = rng.normal(0.0, normal, (P, n))
        shifts[j] = rng.normal(0.0, position, (P, 2))
    copies, on_segment = perturbed_points(ctx.points, found.points[indices], slides, turns, p)
    sigma = np.repeat(np.where(found.inside_out[indices], -1, +1), P)
    # the hand lowers each fingertip beside its contact where the room is largest (up to
    # lowering_clearance out along the normal, as the cell's Drop point), off by the same error for
    # all fingers (a camera that is off moves the whole grasp): no fingertip may land on the part
    lowered = (_lowering_points(ctx, found.points[indices])[:, None, :, :] + shifts[:, :, None, :]).reshape(-1, 2)
    fit = ctx.grown.fits(lowered).reshape(-1, n).all(axis=1) & ctx.grown.fits(copies.g).reshape(-1, n).all(axis=1)
    good = on_segment & fit
    if good.any():
        keep = np.flatnonzero(good)
        sub_rows = (keep[:, None] * n + np.arange(n)).reshape(-1)
        sub = replace(copies, **{name: getattr(copies, name)[sub_rows] for name in
                                 ("contacts", "tangents", "normals", "g", "g_plus", "g_minus", "curvature",
                                  "segment_of_point")},
                      end_distance=None if copies.end_distance is None else copies.end_distance[sub_rows])
        good[keep] = accepted(ctx, sub, sigma[keep])
    return good.reshape(len(indices), P).mean(axis=1)


def fill_robustness(ctx, found, indices) -> None:
    """Evaluate the robustness of the grasps ``indices`` of ``found`` that have none yet (kept in
    ``found.robustness``, NaN where not evaluated)."""
    if ctx.params.robust_samples <= 0 or not len(indices):
        return
    if len(found.robustness) != len(found):
        found.robustness = np.full(len(found), np.nan)
    indices = np.asarray(indices, dtype=np.int64)
    todo = indices[np.isnan(found.robustness[indices])]
    if len(todo):
        found.robustness[todo] = robustness(ctx, found, todo)


def robust_choice(ctx, found, order: np.ndarray) -> tuple[int, bool]:
    """(index into ``found`` of the chosen grasp, whether it passes the threshold): the first of
    ``order`` (immobilizing grasps, best Q_g first) whose robustness reaches
    ``robustness_threshold``, evaluating at most ``robust_candidates``; else the most robust of
    those evaluated (the earlier in ``order`` on ties). Fills ``found.robustness`` where evaluated."""
    p = ctx.params
    limit = min(len(order), p.robust_candidates)
    best, best_value = int(order[0]), -1.0
    for lo in range(0, limit, ROBUST_BATCH):
        batch = order[lo:min(lo + ROBUST_BATCH, limit)]
        fill_robustness(ctx, found, batch)
        for i in batch.tolist():
            value = float(found.robustness[i])
            if value >= p.robustness_threshold:
                return i, True
            if value > best_value:
                best, best_value = i, value
    return best, False
