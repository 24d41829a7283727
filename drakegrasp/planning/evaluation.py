"""What every planner implementation receives and returns.

A :class:`PlanningContext` holds the feasible grasp points, the segment
combinations to enumerate and the grown-object queries; an implementation
(reference, vectorized or fast) turns it into an :class:`Evaluation`: how many
candidates there were, how many each step rejected, and the immobilizing set
with lambda_mean and area. Ranking by Q_g is common to all of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import EdgeModel
from drakegrasp.planning.result import ImmobilizingSet


@dataclass
class Evaluation:
    n_potential: int
    n_trials: int
    rejected: dict
    found: ImmobilizingSet


def resolve_false_minimum_offset(model: EdgeModel, params: PlannerParams) -> float:
    """Step 3's choice: 2 pixels for image input, 2 s for analytic input, unless given."""
    if params.false_minimum_offset is not None:
        return params.false_minimum_offset
    if model.pixel_size is not None:
        return 2.0 * model.pixel_size
    return 2.0 * model.spacing


def grasp_quality(lambda_mean, area, lambda_max: float, area_max: float, params: PlannerParams):
    """Q_g = w1 lambda_mean / lambda_max + w2 area / area_max (a term is 0 where its maximum is)."""
    w1, w2 = params.weights
    return ((w1 * lambda_mean / lambda_max if lambda_max > 0 else 0.0)
            + (w2 * area / area_max if area_max > 0 else 0.0))


def ranking_eligible(found: ImmobilizingSet, params: PlannerParams) -> np.ndarray:
    """bool[n_im]: the grasps the ranking may choose: those that keep ``ceva_margin`` to Ceva's
    tolerance and stay within it under ``ceva_tangent_error``; all of them when none does."""
    eligible = np.ones(len(found), dtype=bool)
    if params.ceva_margin > 0 and len(found.ceva_residual) == len(found):
        # NaN (step 4 is not Ceva's test) compares False: no grasp is excluded then
        eligible = ~(found.ceva_residual > params.ceva_tolerance - params.ceva_margin)
    if params.ceva_tangent_error > 0 and len(found.ceva_worst_residual) == len(found):
        eligible &= ~(found.ceva_worst_residual > params.ceva_tolerance)
    if not eligible.any():
        eligible[:] = True
    return eligible


def rank(found: ImmobilizingSet, params: PlannerParams) -> int | None:
    """Fill ``found.quality`` with Q_g and return the index of the optimum (None if empty):
    among the grasps that keep ``ceva_margin`` to Ceva's tolerance, and stay within it under
    ``ceva_tangent_error`` (``found.ceva_worst_residual``), when any does.

    Ties (within ``quality_tie_tolerance``) go to the earliest grasp in
    enumeration order, so every implementation picks the same one.
    """
    if len(found) == 0:
        found.quality = np.zeros(0)
        return None
    q = np.zeros(len(found)) + grasp_quality(found.lambda_mean, found.area, float(found.lambda_mean.max()),
                                             float(found.area.max()), params)
    found.quality = q
    eligible = ranking_eligible(found, params)
    near_best = np.flatnonzero(eligible & (q >= q[eligible].max() - params.quality_tie_tolerance))
    return int(near_best[np.argmin(found.key[near_best])])
