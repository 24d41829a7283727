"""The planner's own verdict on contacts given by hand (core, no Drake).

:func:`contacts_verdict` carries each given contact to the nearest point of the model's edge as
:func:`~drakegrasp.planning.check_grasp.check_grasp` does, and says what the planner makes of
the grasp there: ``immobilizing``, ``rejected`` by a step, or ``not a candidate`` and why
(``drakegrasp verify --contacts``).
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.errors import InvalidParameterError
from drakegrasp.geometry.edges import HOLE, outward_normals
from drakegrasp.planning.result import INSIDE_OUT, OUTSIDE_IN, STEP_NAMES, PlanResult
from drakegrasp.verification.ranking import require_context
from drakegrasp.verification.verdict import (PLANNER_IMMOBILIZING, PLANNER_NOT_A_CANDIDATE, PLANNER_REJECTED,
                                             GraspGeometry, PlannerVerdict)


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
    require_context(result)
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
