"""One grasp, given by its contact points, tested on an analytic edge model.

This is what executing a grasp planned elsewhere (through the palm camera)
gives on the true outline: each contact is carried to the nearest point of the
model's sides and arcs, and the reference planner's steps 1 to 4 and metrics
are evaluated there, with the exact tangents, normals and motions of that
point, not those of the nearest of the model's edge points (on a small hole
the nearest edge point, up to s/2 away, can turn the tangent by degrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from drakegrasp.geometry.edges import CONCAVE, HOLE, EdgeModel, outward_normals
from drakegrasp.errors import InvalidParameterError
from drakegrasp.planning.context import PlanningContext
from drakegrasp.planning.grasp_points import GraspPointSet, segment_end_distances, segment_grasp_points
from drakegrasp.planning.result import STEP_NAMES
from drakegrasp.geometry.shapes import Line, Primitive


@dataclass(frozen=True)
class GraspCheck:
    """Steps 1 to 4 of one grasp at given contacts, and its metrics."""

    failed_step: Optional[str]
    """The first test it fails ("feasibility": a finger there would overlap the part; "step1" ..
    "step4"; "finger_gap", "segment_end"), or None: immobilizing."""
    offsets: np.ndarray
    """Distance (m) from each given contact to the outline point it was carried to."""
    segments: tuple[int, ...]
    """Model segment of each finger."""
    lambda_mean: float
    area: float
    ceva_residual: float

    @property
    def immobilizing(self) -> bool:
        return self.failed_step is None


def nearest_on_primitive(prim: Primitive, p: np.ndarray) -> tuple[float, float]:
    """Arc length along ``prim`` of its point nearest to ``p``, and the distance to it."""
    if isinstance(prim, Line):
        p0, p1 = np.asarray(prim.start, float), np.asarray(prim.end, float)
        s = float(np.clip(np.dot(p - p0, (p1 - p0) / prim.length), 0.0, prim.length))
    else:
        c = np.asarray(prim.center, float)
        angle = math.atan2(p[1] - c[1], p[0] - c[0])
        travelled = ((angle - prim.start_angle) * math.copysign(1.0, prim.sweep)) % (2 * math.pi)
        s = travelled * prim.radius
        if s > prim.length:  # beyond the arc: the nearer end
            ends = [0.0, prim.length]
            s = min(ends, key=lambda e: float(np.linalg.norm(prim.point_at(np.array([e]))[0][0] - p)))
    point = prim.point_at(np.array([s]))[0][0]
    return s, float(np.linalg.norm(point - p))


def _carried(model: EdgeModel, p: np.ndarray) -> tuple[int, float, float]:
    """Model segment, arc length on it and distance of the outline point nearest to ``p``."""
    best = None
    for index, seg in enumerate(model.segments):
        if seg.primitive is None:
            raise InvalidParameterError("check_grasp needs an analytic edge model (sides and arcs)")
        s, distance = nearest_on_primitive(seg.primitive, p)
        if best is None or distance < best[2]:
            best = (index, s, distance)
    return best


def check_grasp(ctx: PlanningContext, contacts: np.ndarray, inside_out: bool) -> GraspCheck:
    """Test the grasp with these contacts (n x 2, the model's frame) on ``ctx``'s analytic
    model, as outside-in or inside-out, with the reference planner's steps."""
    from drakegrasp.planning.reference import Trial, cyclic_order

    model, params = ctx.model, ctx.params
    contacts = np.asarray(contacts, float).reshape(-1, 2)
    if len(contacts) != params.n_fingers:
        raise InvalidParameterError(f"a grasp of {params.n_fingers} fingers needs as many contacts, "
                                    f"got {len(contacts)}")
    rows = {name: [] for name in ("contacts", "tangents", "normals", "g", "g_plus", "g_minus", "end_distance",
                                  "curvature")}
    segments, offsets = [], []
    for p in contacts:
        index, s, distance = _carried(model, p)
        seg = model.segments[index]
        point, tangent = seg.primitive.point_at(np.array([s]))
        one = replace(seg, contacts=point, tangents=tangent, normals=outward_normals(tangent),
                      curvature=seg.curvature[:1], arc_lengths=np.array([s]))
        g, g_plus, g_minus = segment_grasp_points(model, one, params)
        ends = segment_end_distances(model, one)
        for name, value in zip(rows, (one.contacts, one.tangents, one.normals, g, g_plus, g_minus, ends,
                                             np.asarray(one.curvature, float))):
            rows[name].append(value)
        segments.append(index)
        offsets.append(distance)
    n = len(contacts)
    points = GraspPointSet(**{name: np.concatenate(v) for name, v in rows.items()},
                           segment_of_point=np.arange(n), segments=tuple(segments), starts=np.arange(n + 1),
                           is_concave=np.array([model.segments[i].kind == CONCAVE for i in segments]),
                           is_hole=np.array([model.segments[i].edge_kind == HOLE for i in segments]),
                           n_infeasible=0)
    order = cyclic_order([tuple(g) for g in points.g])
    trial = Trial(replace(ctx, points=points), [int(i) for i in order], -1 if inside_out else +1)
    failed = None
    if not np.all(ctx.grown.fits(points.g)):
        failed = "feasibility"
    else:
        for name in STEP_NAMES:
            if not getattr(trial, name)():
                failed = name
                break
    return GraspCheck(failed_step=failed, offsets=np.array(offsets), segments=tuple(segments),
                      lambda_mean=trial.lambda_mean(), area=trial.area(), ceva_residual=trial.ceva_residual())
