"""plan(): from an edge model to the optimal immobilizing grasp (method.md sections 2-5)."""

from __future__ import annotations

import functools
import time
from typing import Callable, Optional

import numpy as np

from drakegrasp.config import PLANNER_NAMES, PlannerParams
from drakegrasp.geometry.edges import EdgeModel
from drakegrasp.geometry.mesh import area_moments
from drakegrasp.errors import InvalidParameterError
from drakegrasp.planning.context import PlanningContext
from drakegrasp.planning.evaluation import Evaluation, rank, ranking_eligible, resolve_false_minimum_offset
from drakegrasp.planning.grasp_points import GrownObject, grasp_point_set, segment_combinations
from drakegrasp.planning.result import INSIDE_OUT, OUTSIDE_IN, FingerContact, Grasp, PlanResult


def implementations() -> dict[str, Callable[[PlanningContext], Evaluation]]:
    from drakegrasp.planning.fast import evaluate_fast
    from drakegrasp.planning.reference import evaluate_reference
    from drakegrasp.planning.vectorized import evaluate_vectorized

    return {"fast": evaluate_fast, "fast-numpy": functools.partial(evaluate_fast, compiled=False),
            "vectorized": evaluate_vectorized, "reference": evaluate_reference}


def prepare(model: EdgeModel, params: PlannerParams) -> PlanningContext:
    """Feasible grasp points, segment combinations and grown-object queries."""
    grown = GrownObject(model, params)
    points = grasp_point_set(model, params, grown)
    combos = segment_combinations(points, params.n_fingers, params.segment_mode)
    _, com, r_g = area_moments(model.material)
    return PlanningContext(model=model, params=params, points=points, combinations=combos, grown=grown,
                           false_minimum_offset=resolve_false_minimum_offset(model, params),
                           length_tolerance=params.length_change_tolerance * params.path_displacement,
                           centre_of_mass=com, radius_of_gyration=r_g)


def plan(model: EdgeModel, params: PlannerParams | None = None, planner: str = "fast") -> PlanResult:
    """Plan the optimal immobilizing grasp of ``model``.

    ``planner`` picks the implementation: ``"fast"`` (default), ``"fast-numpy"``,
    ``"vectorized"`` or ``"reference"``; all of them return the same result.
    """
    params = params or PlannerParams()
    impls = implementations()
    if planner not in impls:
        raise InvalidParameterError(f"unknown planner {planner!r}; known: {', '.join(PLANNER_NAMES)}")
    t0 = time.perf_counter()
    ctx = prepare(model, params)
    t1 = time.perf_counter()
    evaluation = impls[planner](ctx)
    t2 = time.perf_counter()
    found = evaluation.found
    if params.ceva_tangent_error > 0 and params.equilibrium_test == "ceva" and params.n_fingers == 3:
        from drakegrasp.planning.vectorized import ceva_worst_residual

        found.ceva_worst_residual = ceva_worst_residual(ctx.points, found.points, params.ceva_tangent_error)
    best_index = rank(found, params)
    robust = {}
    if best_index is not None and params.robust_samples > 0:
        best_index, robust = _robust_best(ctx, found, best_index)
    t3 = time.perf_counter()
    best = None if best_index is None else _grasp(ctx, evaluation, best_index)
    return PlanResult(
        n_potential=evaluation.n_potential,
        n_trials=evaluation.n_trials,
        n_immobilizing=len(evaluation.found),
        rejected=evaluation.rejected,
        n_infeasible_contacts=ctx.points.n_infeasible,
        params={**params.to_dict(), "spacing": model.spacing, "false_minimum_offset": ctx.false_minimum_offset},
        timings_s={"grasp_points": t1 - t0, "immobilization": t2 - t1, "ranking": t3 - t2},
        frame=model.frame,
        best=best,
        edge_summary=model.summary(),
        immobilizing=evaluation.found,
        context=ctx,
        planner=planner,
        segments_used={"concave": int(ctx.points.is_concave.sum()),
                       "non-concave": int((~ctx.points.is_concave).sum())},
        robust_choice=robust,
    )


def ranking_order(found, params, best_index: int) -> np.ndarray:
    """The immobilizing grasps in the order the robust choice tries them: the paper's optimum
    (``best_index``, :func:`~drakegrasp.planning.evaluation.rank`), then every other grasp eligible
    under the ranking options by decreasing Q_g, ties in enumeration order."""
    order = np.lexsort((found.key, -found.quality))
    eligible = ranking_eligible(found, params)  # the optimum is eligible: rank chose it among these
    rest = order[(order != best_index) & eligible[order]]
    return np.concatenate([[best_index], rest]).astype(np.int64)


def _robust_best(ctx: PlanningContext, found, best_index: int) -> tuple[int, dict]:
    from drakegrasp.planning.robustness import error_model, robust_choice

    params = ctx.params
    chosen, passed = robust_choice(ctx, found, ranking_order(found, params, best_index))
    position, normal = error_model(ctx)
    return chosen, {"threshold": params.robustness_threshold, "samples": params.robust_samples,
                    "position_error": position, "normal_error": normal,
                    "evaluated": int(np.count_nonzero(np.isfinite(found.robustness))), "passed": passed}


def _grasp(ctx: PlanningContext, evaluation: Evaluation, index: int) -> Grasp:
    found, pts, model = evaluation.found, ctx.points, ctx.model
    fingers = []
    for row in found.points[index]:
        kept = int(pts.segment_of_point[row])
        seg_index = pts.segments[kept]
        seg = model.segments[seg_index]
        fingers.append(FingerContact(
            contact=tuple(float(x) for x in pts.contacts[row]),
            grasp_point=tuple(float(x) for x in pts.g[row]),
            normal=tuple(float(x) for x in pts.normals[row]),
            segment_index=seg_index, segment_kind=seg.kind, edge_kind=seg.edge_kind))
    return Grasp(type=INSIDE_OUT if found.inside_out[index] else OUTSIDE_IN,
                 lambda_mean=float(found.lambda_mean[index]), area=float(found.area[index]),
                 quality=float(found.quality[index]), fingers=tuple(fingers),
                 ceva_residual=_finite_or_none(found.ceva_residual, index),
                 ceva_worst_residual=_finite_or_none(found.ceva_worst_residual, index),
                 robustness=_finite_or_none(found.robustness, index))


def _finite_or_none(values, index: int):
    return float(values[index]) if len(values) > index and np.isfinite(values[index]) else None


def best_index(result: PlanResult) -> int:
    """Index into ``result.immobilizing`` of the planner's optimum (``result.best``)."""
    found, ctx = result.immobilizing, result.context
    if result.best is not None:
        g = np.array([f.grasp_point for f in result.best.fingers])
        frame_matches = np.flatnonzero(np.all(np.isclose(ctx.points.g[found.points], g[None]), axis=(1, 2)))
        if len(frame_matches):
            return int(frame_matches[0])
    return int(rank(found, ctx.params))


#: The planner's order (:func:`planner_order`) computes the robustness of this many times as
#: many grasps after the optimum as it is asked for, and puts those that pass the threshold first.
ORDER_WINDOW = 4


def planner_order(result: PlanResult, top: Optional[int] = None) -> list[int]:
    """Indices into ``result.immobilizing`` of the first ``top`` grasps (all where None) in the
    planner's order of preference: its optimum (the robust choice where on), then, among the next
    ``ORDER_WINDOW`` x ``top`` grasps by decreasing Q_g (ties by enumeration order), those whose
    robustness passes the threshold, then the others of them, then the rest by Q_g."""
    from drakegrasp.planning.robustness import fill_robustness

    found, ctx = result.immobilizing, result.context
    if found is None or ctx is None or len(found) == 0:
        return []
    best = best_index(result)
    by_quality = [int(i) for i in np.lexsort((found.key, -found.quality)) if i != best]
    window = by_quality[: len(by_quality) if top is None else max(0, ORDER_WINDOW * top)]
    fill_robustness(ctx, found, [best] + window)
    if len(found.robustness) == len(found):
        threshold = ctx.params.robustness_threshold
        window = sorted(window, key=lambda i: not (found.robustness[i] >= threshold))  # passing first
    order = [best] + window + by_quality[len(window):]
    return order if top is None else order[:top]


def ranked_grasps(result: PlanResult, count: Optional[int] = None) -> list[Grasp]:
    """The immobilizing grasps of ``result`` in the planner's order (:func:`planner_order`: its
    optimum first, matched by its grasp points, so in the model's frame), as Grasps with their
    robustness. ``count`` limits how many are built."""
    found, ctx = result.immobilizing, result.context
    order = planner_order(result, count)  # their robustness evaluated
    if not order:
        return []
    holder = Evaluation(n_potential=result.n_potential, n_trials=result.n_trials, rejected=result.rejected,
                        found=found)
    return [_grasp(ctx, holder, int(i)) for i in order]
