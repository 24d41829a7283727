"""The edge model: edges of a part split into concave and non-concave segments.

Both the vision stage (from an image) and analytic shapes produce an
:class:`EdgeModel`. Every point carries its contact position, unit tangent
(direction of travel, material on the left), unit outward normal (from the
material into free space) and signed curvature (positive = concave as seen
from the material), all in metres and in the model's frame (``"P"`` for a part
or analytic shape, ``"C"`` for camera coordinates on the table plane, ``"T"``
for the table frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from drakegrasp.config import SAMPLING_RULES
from drakegrasp.geometry.shapes import POINT_COUNT_SLACK, Arc, Line, Primitive, Shape, points_on_primitive

CONCAVE = "concave"
NON_CONCAVE = "non-concave"
OUTSIDE = "outside"
HOLE = "hole"

#: Angle (rad, in the model's frame) about which the "centred" rule lays a full circle's points:
#: its lowest point. A mirror in x (x -> -x) keeps that point where it is, so a left-right mirrored
#: shape gets its circles' points mirrored, as it gets its sides' and arcs'.
CIRCLE_REFERENCE_ANGLE = -0.5 * math.pi
#: Largest point count :func:`point_count` reports; any count above it is that many or more.
POINT_COUNT_CAP = 2 ** 62


@dataclass(frozen=True, eq=False)
class Edge:
    """One closed border of the part: the outside edge or a hole edge."""

    kind: str
    points: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray


@dataclass(frozen=True, eq=False)
class Segment:
    """A run of edge points that is either concave or non-concave.

    ``primitive``/``arc_lengths`` are set for analytic segments (the grown
    object is then followed exactly); ``point_indices`` into the parent edge
    for segments found in an image (the grown object is the offset polyline
    of the whole edge).
    """

    kind: str
    edge_index: int
    edge_kind: str
    contacts: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    primitive: Optional[Primitive] = None
    arc_lengths: Optional[np.ndarray] = None
    point_indices: Optional[np.ndarray] = None

    @property
    def n_points(self) -> int:
        return len(self.contacts)


@dataclass(frozen=True, eq=False)
class EdgeModel:
    """Edges, segments and the material region of one part.

    ``material`` is a shapely Polygon of the part in the model's frame.
    ``pixel_size`` (m/pixel) is set when the model came from an image.
    """

    edges: tuple[Edge, ...]
    segments: tuple[Segment, ...]
    spacing: float
    material: object
    frame: str = "P"
    pixel_size: Optional[float] = None
    source: str = "analytic"
    info: dict = field(default_factory=dict)

    @property
    def n_concave(self) -> int:
        return sum(seg.kind == CONCAVE for seg in self.segments)

    @property
    def n_non_concave(self) -> int:
        return sum(seg.kind == NON_CONCAVE for seg in self.segments)

    def summary(self) -> dict:
        """Counts a person (or a JSON consumer) wants to see first."""
        return {
            "n_edges": len(self.edges),
            "n_holes": sum(e.kind == HOLE for e in self.edges),
            "n_concave_segments": self.n_concave,
            "n_non_concave_segments": self.n_non_concave,
            "n_edge_points": int(sum(len(e.points) for e in self.edges)),
        }


def outward_normals(tangents: np.ndarray) -> np.ndarray:
    """Right of the direction of travel: away from the material (which lies left)."""
    return np.stack([tangents[:, 1], -tangents[:, 0]], axis=1)


def point_count(length: float, spacing: float) -> int:
    """Edge points on a side or arc of ``length`` at ``spacing`` (m): n = floor(L / s) - 1, at least 0,
    as :func:`~drakegrasp.geometry.shapes.points_on_primitive` counts them (both rules); capped at
    ``POINT_COUNT_CAP`` (so that an absurd ratio is a large number, not an overflow)."""
    ratio = length / spacing * (1 + POINT_COUNT_SLACK) if spacing > 0 else math.inf
    if not ratio < POINT_COUNT_CAP:
        return POINT_COUNT_CAP
    return max(int(math.floor(ratio)) - 1, 0)


def shape_point_counts(shape: Shape, spacing: float) -> list[tuple[int, bool]]:
    """(point count, concave) of each primitive of ``shape`` that gets points, in model order: the
    segments :func:`edge_model_from_shape` makes, counted without making them."""
    out = []
    for loop in shape.loops:
        for prim in loop:
            n = point_count(prim.length, spacing)
            if n > 0:
                out.append((n, isinstance(prim, Arc) and prim.sweep < 0))
    return out


def _is_full_circle(prim: Primitive) -> bool:
    return isinstance(prim, Arc) and abs(abs(prim.sweep) - 2 * math.pi) < 1e-12


def centred_points(prim: Primitive, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(arc lengths from the start, points, unit tangents) of the "centred" rule on one primitive.

    As many points as the paper's rule (n = floor(L / s) - 1), spacing s, at the offsets
    u_k = (2 k - (n - 1)) s / 2, k = 0 .. n - 1, from the primitive's middle: a set symmetric
    about it, so a side or arc traversed the other way gets the same points (in reverse order).
    A full circle has no middle: its points are centred on ``CIRCLE_REFERENCE_ANGLE``, whatever
    its start angle. A side's points are its midpoint plus u_k times its direction, so that its
    reversal gives them bit for bit.
    """
    n = point_count(prim.length, spacing)
    u = (2.0 * np.arange(n) - (n - 1)) * (0.5 * spacing)
    if isinstance(prim, Line):
        p0, p1 = np.asarray(prim.start, float), np.asarray(prim.end, float)
        t = (p1 - p0) / prim.length
        mid = 0.5 * (p0 + p1)
        return 0.5 * prim.length + u, mid + u[:, None] * t, np.broadcast_to(t, (n, 2)).copy()
    direction = math.copysign(1.0, prim.sweep)
    if _is_full_circle(prim):
        mid = CIRCLE_REFERENCE_ANGLE
        from_start = math.fmod(direction * (mid - prim.start_angle), 2 * math.pi) % (2 * math.pi)
    else:
        mid = prim.start_angle + 0.5 * prim.sweep
        from_start = 0.5 * abs(prim.sweep)
    phi = mid + direction * u / prim.radius
    radial = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    points = np.asarray(prim.center, float) + prim.radius * radial
    tangents = direction * np.stack([-radial[:, 1], radial[:, 0]], axis=1)
    arc_lengths = np.mod(from_start * prim.radius + u, prim.length)
    return arc_lengths, points, tangents


def _primitive_segment(prim: Primitive, spacing: float, edge_index: int, edge_kind: str,
                       sampling: str = "paper") -> Segment:
    if sampling == "centred":
        s, points, tangents = centred_points(prim, spacing)
    else:
        s = points_on_primitive(prim, spacing)
        points, tangents = prim.point_at(s)
    if isinstance(prim, Line):
        kind, kappa = NON_CONCAVE, 0.0
    else:
        concave = prim.sweep < 0  # turns away from the material on its left
        kind, kappa = (CONCAVE, 1.0 / prim.radius) if concave else (NON_CONCAVE, -1.0 / prim.radius)
    return Segment(kind=kind, edge_index=edge_index, edge_kind=edge_kind, contacts=points,
                   tangents=tangents, normals=outward_normals(tangents),
                   curvature=np.full(len(s), kappa), primitive=prim, arc_lengths=s)


def edge_model_from_shape(shape: Shape, spacing: float, sampling: str = "paper") -> EdgeModel:
    """The analytic edge model: each side and arc is one segment (method.md section 1).

    ``sampling`` (``SAMPLING_RULES``) places each primitive's points: "paper", from its first end
    (s, 2 s, ..., n s), or "centred" (:func:`centred_points`). Both put n = floor(L / s) - 1 points
    on a primitive of length L.
    """
    from drakegrasp.errors import InvalidParameterError

    try:
        good = math.isfinite(float(spacing)) and spacing > 0
    except (TypeError, ValueError):
        good = False
    if not good:
        raise InvalidParameterError(f"edge point spacing must be a positive number of metres, got {spacing!r}")
    if sampling not in SAMPLING_RULES:
        raise InvalidParameterError(f"sampling must be one of {SAMPLING_RULES}, got {sampling!r}")
    edges, segments = [], []
    for edge_index, loop in enumerate(shape.loops):
        edge_kind = "outside" if edge_index == 0 else HOLE
        loop_segments = [_primitive_segment(p, spacing, edge_index, edge_kind, sampling) for p in loop]
        nonempty = [seg for seg in loop_segments if seg.n_points > 0]
        segments.extend(nonempty)
        if nonempty:
            edges.append(Edge(edge_kind, *(np.concatenate([getattr(seg, name) for seg in nonempty])
                                           for name in ("contacts", "tangents", "normals", "curvature"))))
        else:
            empty = np.zeros((0, 2))
            edges.append(Edge(edge_kind, empty, empty, empty, np.zeros(0)))
    return EdgeModel(edges=tuple(edges), segments=tuple(segments), spacing=float(spacing),
                     material=shape.polygon(), frame="P", source="analytic",
                     info={"shape": shape.name, "sampling": sampling})


def arc_offset_motion(arc: Arc, g: np.ndarray, displacement: float) -> np.ndarray:
    """Grasp points moved by ``displacement`` (m) along the arc's offset circle."""
    center = np.asarray(arc.center, float)
    rel = g - center
    radius = np.hypot(rel[:, 0], rel[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        angle = np.where(radius > 0, math.copysign(1.0, arc.sweep) * displacement / radius, 0.0)
    c, s = np.cos(angle), np.sin(angle)
    return center + np.stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]], axis=1)


def rotated_model(model: EdgeModel, angle: float) -> EdgeModel:
    """``model`` turned by ``angle`` (rad) about its frame's origin: every point, tangent and
    normal, and the material (curvatures and point order are unchanged). An image's edge model
    has no analytic primitives; a segment's primitive, where there is one, is refused."""
    import shapely.affinity

    if any(seg.primitive is not None for seg in model.segments):
        raise ValueError("rotated_model turns image edge models, which have no analytic primitives")
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s], [s, c]])
    turn = lambda a: np.asarray(a, float) @ R.T  # noqa: E731
    edges = tuple(Edge(e.kind, turn(e.points), turn(e.tangents), turn(e.normals), e.curvature) for e in model.edges)
    segments = tuple(Segment(seg.kind, seg.edge_index, seg.edge_kind, turn(seg.contacts), turn(seg.tangents),
                             turn(seg.normals), seg.curvature, None, seg.arc_lengths, seg.point_indices)
                     for seg in model.segments)
    material = shapely.affinity.rotate(model.material, angle, origin=(0.0, 0.0), use_radians=True)
    return EdgeModel(edges, segments, model.spacing, material, model.frame, model.pixel_size, model.source,
                     dict(model.info))
