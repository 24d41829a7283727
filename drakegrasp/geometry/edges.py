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

from drakegrasp.geometry.shapes import Arc, Line, Primitive, Shape, points_on_primitive

CONCAVE = "concave"
NON_CONCAVE = "non-concave"
OUTSIDE = "outside"
HOLE = "hole"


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


def _primitive_segment(prim: Primitive, spacing: float, edge_index: int, edge_kind: str) -> Segment:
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


def edge_model_from_shape(shape: Shape, spacing: float) -> EdgeModel:
    """The analytic edge model: each side and arc is one segment (method.md section 1)."""
    if not spacing > 0:
        from drakegrasp.errors import InvalidParameterError

        raise InvalidParameterError(f"edge point spacing must be positive, got {spacing!r}")
    edges, segments = [], []
    for edge_index, loop in enumerate(shape.loops):
        edge_kind = "outside" if edge_index == 0 else HOLE
        loop_segments = [_primitive_segment(p, spacing, edge_index, edge_kind) for p in loop]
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
                     info={"shape": shape.name})


def arc_offset_motion(arc: Arc, g: np.ndarray, displacement: float) -> np.ndarray:
    """Grasp points moved by ``displacement`` (m) along the arc's offset circle."""
    center = np.asarray(arc.center, float)
    rel = g - center
    radius = np.hypot(rel[:, 0], rel[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        angle = np.where(radius > 0, math.copysign(1.0, arc.sweep) * displacement / radius, 0.0)
    c, s = np.cos(angle), np.sin(angle)
    return center + np.stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]], axis=1)
