"""The immobilizing grasps of a plan, best first, as the verification checks them (core, no Drake).

On a :class:`~drakegrasp.planning.result.PlanResult` that keeps its planning context:
:func:`ranked` lists the immobilizing grasps (the planner's optimum, then by Q_g), each as a
:class:`~drakegrasp.verification.verdict.GraspGeometry` with the planner's
:class:`~drakegrasp.verification.verdict.PlannerVerdict`. :func:`geometry_of` and
:func:`immobilizing_verdict` turn the plan's rows into those types for the other selections
(:mod:`~drakegrasp.verification.contacts`, :mod:`~drakegrasp.verification.sampling`).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from drakegrasp.errors import InvalidParameterError
from drakegrasp.planning.result import INSIDE_OUT, OUTSIDE_IN, PlanResult
from drakegrasp.verification.verdict import PLANNER_IMMOBILIZING, GraspGeometry, PlannerVerdict


def geometry_of(result: PlanResult, rows) -> GraspGeometry:
    """The grasp of the plan's grasp-point ``rows``: contacts, grasp points, normals, segments."""
    pts = result.context.points
    rows = [int(r) for r in rows]
    return GraspGeometry.of(pts.contacts[rows], pts.g[rows], pts.normals[rows],
                            [pts.segments[int(pts.segment_of_point[r])] for r in rows])


def immobilizing_verdict(result: PlanResult, index: int) -> PlannerVerdict:
    """The planner's verdict on its immobilizing grasp ``index``: type, lambda_mean, area, Q_g, Ceva."""
    found = result.immobilizing
    residual = float(found.ceva_residual[index]) if len(found.ceva_residual) > index else math.nan
    return PlannerVerdict(PLANNER_IMMOBILIZING, type=INSIDE_OUT if found.inside_out[index] else OUTSIDE_IN,
                          lambda_mean=float(found.lambda_mean[index]), area=float(found.area[index]),
                          quality=float(found.quality[index]),
                          ceva_residual=residual if math.isfinite(residual) else None)


def require_context(result: PlanResult) -> None:
    """Refuse a plan result that keeps no planning context (the selections need its rows)."""
    if result.context is None or result.immobilizing is None:
        raise InvalidParameterError("this plan result keeps no planning context "
                                    "(plan it with drakegrasp.planning.plan)")



def ranked(result: PlanResult, count: Optional[int] = None) -> list[tuple[GraspGeometry, PlannerVerdict]]:
    """The immobilizing grasps best first: the planner's optimum, then by decreasing Q_g (ties in
    enumeration order), each with the planner's verdict; at most ``count``."""
    require_context(result)
    found = result.immobilizing
    if len(found) == 0:
        return []
    order = [int(i) for i in np.lexsort((found.key, -found.quality))]
    if result.best is not None:
        g_best = np.array([f.grasp_point for f in result.best.fingers])
        best = next((i for i in order if np.allclose(result.context.points.g[found.points[i]], g_best)), order[0])
        order = [best] + [i for i in order if i != best]
    order = order[:count] if count is not None else order
    return [(geometry_of(result, found.points[i]), immobilizing_verdict(result, i)) for i in order]
