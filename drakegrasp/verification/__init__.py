"""Verification (core, no Drake): which grasps to check and what the planner says of them.

The contact simulation that checks them is in :mod:`drakegrasp.sim.planar_check`; the verdict,
metric and agreement types are in :mod:`drakegrasp.verification.verdict`. Here, on a
:class:`~drakegrasp.planning.result.PlanResult` (which keeps its planning context):

- :func:`ranked` - the immobilizing grasps, best first (the planner's optimum, then by Q_g);
- :func:`contacts_verdict` - the planner's own verdict on contacts given by hand, carried to
  the nearest points of the model's edge as :func:`~drakegrasp.planning.check_grasp.check_grasp`
  does (``immobilizing``, ``rejected`` by a step, or ``not a candidate`` and why);
- :func:`sample` - K immobilizing grasps and K rejected candidates, the rejected spread evenly
  over the steps that rejected any (drawn at random and tested with the reference planner's steps).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from drakegrasp.errors import InvalidParameterError
from drakegrasp.geometry.edges import HOLE, outward_normals
from drakegrasp.planning.result import IMMOBILIZATION_STEPS, INSIDE_OUT, OUTSIDE_IN, STEP_NAMES, PlanResult
from drakegrasp.verification.agreement import Agreement
from drakegrasp.verification.planar_params import PlanarCheckParams
from drakegrasp.verification.verdict import (PLANNER_IMMOBILIZING, PLANNER_NOT_A_CANDIDATE, PLANNER_REJECTED,
                                             GraspGeometry, PlanarVerdict, PlannerVerdict, VerifiedGrasp, judge)

__all__ = ["ranked", "contacts_verdict", "sample", "select_grasps", "Agreement", "GraspGeometry", "PlanarCheckParams",
           "PlannerVerdict", "PlanarVerdict", "VerifiedGrasp", "judge"]

#: Random candidates drawn per rejected grasp asked for, at most, when sampling.
DRAWS_PER_SAMPLE = 2000


def _geometry(result: PlanResult, rows) -> GraspGeometry:
    pts = result.context.points
    rows = [int(r) for r in rows]
    return GraspGeometry.of(pts.contacts[rows], pts.g[rows], pts.normals[rows],
                            [pts.segments[int(pts.segment_of_point[r])] for r in rows])


def _immobilizing_verdict(result: PlanResult, index: int) -> PlannerVerdict:
    found = result.immobilizing
    residual = float(found.ceva_residual[index]) if len(found.ceva_residual) > index else math.nan
    return PlannerVerdict(PLANNER_IMMOBILIZING, type=INSIDE_OUT if found.inside_out[index] else OUTSIDE_IN,
                          lambda_mean=float(found.lambda_mean[index]), area=float(found.area[index]),
                          quality=float(found.quality[index]),
                          ceva_residual=residual if math.isfinite(residual) else None)


def _need_context(result: PlanResult) -> None:
    if result.context is None or result.immobilizing is None:
        raise InvalidParameterError("this plan result keeps no planning context "
                                    "(plan it with drakegrasp.planning.plan)")


def ranked(result: PlanResult, count: Optional[int] = None) -> list[tuple[GraspGeometry, PlannerVerdict]]:
    """The immobilizing grasps best first: the planner's optimum, then by decreasing Q_g (ties in
    enumeration order), each with the planner's verdict; at most ``count``."""
    _need_context(result)
    found = result.immobilizing
    if len(found) == 0:
        return []
    order = [int(i) for i in np.lexsort((found.key, -found.quality))]
    if result.best is not None:
        g_best = np.array([f.grasp_point for f in result.best.fingers])
        best = next((i for i in order if np.allclose(result.context.points.g[found.points[i]], g_best)), order[0])
        order = [best] + [i for i in order if i != best]
    order = order[:count] if count is not None else order
    return [(_geometry(result, found.points[i]), _immobilizing_verdict(result, i)) for i in order]


def _carry(result: PlanResult, contacts: np.ndarray) -> tuple[GraspGeometry, np.ndarray]:
    """Each contact carried to the nearest point of the model's edge: its geometry and offsets (m)."""
    from drakegrasp.planning.check_grasp import nearest_on_primitive
    from drakegrasp.planning.grasp_points import segment_grasp_points
    from dataclasses import replace

    ctx = result.context
    model = ctx.model
    rows = {"c": [], "g": [], "n": [], "seg": [], "off": []}
    for p in contacts:
        if all(seg.primitive is not None for seg in model.segments):
            best = min(((i,) + nearest_on_primitive(seg.primitive, p) for i, seg in enumerate(model.segments)),
                       key=lambda x: x[2])
            index, s, distance = best
            seg = model.segments[index]
            point, tangent = seg.primitive.point_at(np.array([s]))
            one = replace(seg, contacts=point, tangents=tangent, normals=outward_normals(tangent),
                          curvature=seg.curvature[:1], arc_lengths=np.array([s]))
            g = segment_grasp_points(model, one, ctx.params)[0]
            rows["c"].append(point[0]), rows["g"].append(g[0]), rows["n"].append(one.normals[0])
        else:  # an image's edge model: the nearest of its edge points
            candidates = [(i, k) for i, seg in enumerate(model.segments) for k in range(seg.n_points)]
            xy = np.array([model.segments[i].contacts[k] for i, k in candidates])
            j = int(np.argmin(np.linalg.norm(xy - p, axis=1)))
            index, k = candidates[j]
            seg = model.segments[index]
            distance = float(np.linalg.norm(xy[j] - p))
            rows["c"].append(seg.contacts[k]), rows["n"].append(seg.normals[k])
            rows["g"].append(seg.contacts[k] + ctx.params.finger_radius * seg.normals[k])
        rows["seg"].append(index), rows["off"].append(distance)
    return GraspGeometry.of(rows["c"], rows["g"], rows["n"], rows["seg"]), np.array(rows["off"])


def contacts_verdict(result: PlanResult, contacts) -> tuple[GraspGeometry, PlannerVerdict]:
    """The grasp at ``contacts`` (n x 2, m, in the model's frame) carried onto the model's edge,
    and the planner's verdict on it."""
    _need_context(result)
    ctx = result.context
    flat = np.asarray(contacts, float).reshape(-1)
    n = ctx.params.n_fingers
    contacts = flat.reshape(-1, 2) if flat.size % 2 == 0 else flat
    if flat.size != 2 * n:
        raise InvalidParameterError(f"--contacts: a grasp of {n} fingers needs {2 * n} numbers "
                                    f"(X1 Y1 ... X{n} Y{n}), got {flat.size}")
    if not np.all(np.isfinite(contacts)):
        raise InvalidParameterError(f"--contacts must be finite numbers, got {contacts.reshape(-1).tolist()}")
    geometry, offsets = _carry(result, contacts)
    offsets_t = tuple(float(x) for x in offsets)
    segments = geometry.segments
    duplicated = sorted({s for s in segments if segments.count(s) > 1})
    kept = {int(m): i for i, m in enumerate(ctx.points.segments)}

    def not_candidate(reason):
        return geometry, PlannerVerdict(PLANNER_NOT_A_CANDIDATE, reason=reason, contact_offsets=offsets_t)

    if duplicated:
        return not_candidate(f"two fingers on segment {duplicated[0]} (one finger per segment)")
    missing = [s for s in segments if s not in kept]
    if missing:
        return not_candidate(f"segment {missing[0]} has no contact a finger can reach")
    if tuple(sorted(kept[s] for s in segments)) not in set(ctx.combinations):
        return not_candidate(f"the segment combination {sorted(segments)} is not tried in "
                             f"{ctx.params.segment_mode} mode")
    model = ctx.model
    analytic = all(seg.primitive is not None for seg in model.segments)
    all_holes = all(model.segments[s].edge_kind == HOLE for s in segments)
    sigmas = (False, True) if (all_holes and ctx.params.inside_out) else (False,)
    outcomes = []
    for inside_out in sigmas:
        if analytic:
            from drakegrasp.planning.check_grasp import check_grasp

            chk = check_grasp(ctx, geometry.contacts, inside_out)
            outcomes.append((chk.failed_step, chk.lambda_mean, chk.area, chk.ceva_residual))
        else:
            outcomes.append(_trial_on_rows(ctx, geometry, inside_out))
    for inside_out, (failed, lam, area, residual) in zip(sigmas, outcomes):
        if failed is None:
            return geometry, PlannerVerdict(PLANNER_IMMOBILIZING, type=INSIDE_OUT if inside_out else OUTSIDE_IN,
                                            lambda_mean=lam, area=area, contact_offsets=offsets_t,
                                            ceva_residual=residual if math.isfinite(residual) else None)
    failed, lam, area, residual = outcomes[0]
    if failed == "feasibility":
        return not_candidate("a finger there would overlap the part")
    return geometry, PlannerVerdict(PLANNER_REJECTED, failed_step=failed, type=OUTSIDE_IN,
                                    reason=f"rejected by {failed}", lambda_mean=lam, area=area,
                                    ceva_residual=residual if math.isfinite(residual) else None,
                                    contact_offsets=offsets_t)


def _trial_on_rows(ctx, geometry: GraspGeometry, inside_out: bool):
    """Steps 1 to 4 on the planner's nearest grasp-point rows (an image's edge model)."""
    from drakegrasp.planning.reference import Trial, cyclic_order

    pts = ctx.points
    rows = [int(np.argmin(np.linalg.norm(pts.g - np.array(g), axis=1))) for g in geometry.grasp_points]
    order = [rows[i] for i in cyclic_order([tuple(pts.g[r]) for r in rows])]
    trial = Trial(ctx, order, -1 if inside_out else +1)
    failed = next((s for s in STEP_NAMES if not getattr(trial, s)()), None)
    return failed, trial.lambda_mean(), trial.area(), trial.ceva_residual()


def _try_candidate(ctx, rows: list[int]):
    """(first failing step or None, sigma, trial) of a candidate, inside-out too where allowed."""
    from drakegrasp.planning.reference import Trial, cyclic_order

    pts = ctx.points
    ordered = [rows[i] for i in cyclic_order([tuple(pts.g[r]) for r in rows])]
    all_holes = all(pts.is_hole[pts.segment_of_point[r]] for r in rows)
    first = None
    for sigma in ((+1, -1) if (all_holes and ctx.params.inside_out) else (+1,)):
        trial = Trial(ctx, ordered, sigma)
        failed = next((s for s in STEP_NAMES if not getattr(trial, s)()), None)
        if failed is None:
            return None, sigma, trial
        first = first or (failed, sigma, trial)
    return first


def sample(result: PlanResult, k: int, seed: int = 0) -> list[tuple[str, GraspGeometry, PlannerVerdict]]:
    """``k`` immobilizing grasps drawn at random and ``k`` rejected candidates, the rejected
    spread evenly over the immobilization steps that rejected any (steps 1 to 4 and the
    stiffness step; a step with too few among the draws gives its share to the others), each as
    (label, geometry, planner verdict). Candidates of the feasibility steps are not drawn: those
    steps say that no hand can place the grasp or that the second-order model does not hold at
    a contact so near its segment's end, not that the part moves."""
    _need_context(result)
    if not isinstance(k, int) or k < 1:
        raise InvalidParameterError(f"--sample must be a positive integer, got {k!r}")
    rng = np.random.default_rng(seed)
    ctx, found = result.context, result.immobilizing
    out = []
    picks = rng.choice(len(found), size=min(k, len(found)), replace=False) if len(found) else []
    for j, i in enumerate(sorted(int(x) for x in picks)):
        out.append((f"immobilizing {j + 1}", _geometry(result, found.points[i]), _immobilizing_verdict(result, i)))
    steps = [s for s in IMMOBILIZATION_STEPS if result.rejected.get(s, 0) > 0]
    if not steps or not ctx.combinations:
        return out
    quota = {s: k // len(steps) for s in steps}
    for s in sorted(steps, key=lambda s: -result.rejected[s])[:k % len(steps)]:
        quota[s] += 1
    counts = ctx.points.counts()
    weights = np.array([float(np.prod([counts[i] for i in combo])) for combo in ctx.combinations])
    weights /= weights.sum()
    pools = {s: [] for s in steps}
    seen = set()
    for _ in range(DRAWS_PER_SAMPLE * k):
        if all(len(pools[s]) >= k for s in steps):
            break
        combo = ctx.combinations[int(rng.choice(len(ctx.combinations), p=weights))]
        rows = [int(rng.integers(ctx.points.starts[i], ctx.points.starts[i + 1])) for i in combo]
        if tuple(sorted(rows)) in seen:
            continue
        seen.add(tuple(sorted(rows)))
        outcome = _try_candidate(ctx, rows)
        failed, sigma, trial = outcome
        if failed is None or failed not in pools or len(pools[failed]) >= k:
            continue
        residual = trial.ceva_residual()
        verdict = PlannerVerdict(PLANNER_REJECTED, failed_step=failed, type=OUTSIDE_IN if sigma > 0 else INSIDE_OUT,
                                 reason=f"rejected by {failed}", lambda_mean=trial.lambda_mean(), area=trial.area(),
                                 ceva_residual=residual if math.isfinite(residual) else None)
        pools[failed].append((_geometry(result, trial.rows), verdict))
    short = sum(max(0, quota[s] - len(pools[s])) for s in steps)
    for s in sorted(steps, key=lambda s: -len(pools[s])):  # hand the missing shares on
        extra = min(short, len(pools[s]) - quota[s]) if len(pools[s]) > quota[s] else 0
        quota[s] += extra
        short -= extra
    for s in steps:
        for j, (geometry, verdict) in enumerate(pools[s][:quota[s]]):
            out.append((f"rejected {s} {j + 1}", geometry, verdict))
    return out


def select_grasps(result: PlanResult, contacts=None, n_sample: Optional[int] = None, rank: Optional[int] = None,
                  seed: int = 0) -> list[tuple[str, GraspGeometry, PlannerVerdict]]:
    """(label, geometry, planner verdict) of the grasps a verification checks: the ``contacts``
    given (X1 Y1 X2 Y2 ..., m, in the model's frame), or a sample of ``n_sample`` immobilizing
    grasps and as many rejected candidates, or the immobilizing grasp of ``rank`` (1, the
    default, is the planner's optimum; no grasp at all where none is immobilizing and no rank
    was asked for)."""
    if contacts is not None:
        geometry, verdict = contacts_verdict(result, contacts)
        return [("contacts", geometry, verdict)]
    if n_sample is not None:
        return sample(result, n_sample, seed=seed)
    k = rank or 1
    grasps = ranked(result, count=k)
    if not grasps and rank is None:  # no immobilizing grasp: a result (the plan's message says why)
        return []
    if len(grasps) < k:
        raise InvalidParameterError(f"--rank {k}: there are only {len(grasps)} immobilizing grasps")
    geometry, verdict = grasps[k - 1]
    return [("best" if k == 1 else f"rank {k}", geometry, verdict)]
