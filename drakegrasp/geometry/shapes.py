"""Analytic planar shapes: closed loops of straight sides and circular arcs.

A :class:`Shape` is an outside loop and zero or more hole loops, in metres, in
the part frame P (x, y in the plane of the table). Loops are normalized on
construction so that the material always lies to the left of the direction of
travel (outside loop counter-clockwise, holes clockwise, in a right-handed
x-y frame). With that orientation an arc that turns clockwise (``sweep < 0``)
has its centre on the free side: it is concave as seen from the material.

Every shape is validated on construction
(:func:`drakegrasp.geometry.validate.validate_loops`): closed, finite, simple
loops, holes strictly inside the outside loop and apart from each other;
otherwise :class:`~drakegrasp.errors.InvalidShapeError`.

Shapes are plain data. :meth:`Shape.polygon` gives the material as a shapely
polygon (arcs polygonized to a chord error far below any planner tolerance),
which the planner queries for finger clearance and the false-minimum test.

:func:`arc_through`, :func:`arc_from_tangent` and :func:`cubic_to_primitives`
build primitives from end points, tangents and Bezier curves (the outline file
readers of :mod:`drakegrasp.geometry.outline_files` use them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence, Union

import numpy as np

from drakegrasp.errors import InvalidParameterError, InvalidShapeError
from drakegrasp.geometry.validate import validate_loops

#: Relative slack when counting how many spacings fit on a side, so that a
#: 20 mm side at s = 1 mm carries 19 points despite floating-point rounding.
POINT_COUNT_SLACK = 1e-9

#: Default chord error of polygonized arcs, as a fraction of the arc radius.
ARC_CHORD_ERROR_FRACTION = 1e-5


@dataclass(frozen=True)
class Line:
    """A straight side from ``start`` to ``end`` (metres)."""

    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    def reversed(self) -> "Line":
        return Line(self.end, self.start)

    def scaled(self, k: float) -> "Line":
        return Line(_scale(self.start, k), _scale(self.end, k))

    def point_at(self, arc_length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and unit tangents at the given arc lengths from ``start``."""
        p0, p1 = np.asarray(self.start, float), np.asarray(self.end, float)
        t = (p1 - p0) / self.length
        s = np.asarray(arc_length, float)[:, None]
        return p0 + s * t, np.broadcast_to(t, (len(s), 2)).copy()

    def polyline(self, chord_error: float) -> np.ndarray:
        return np.array([self.start], float)


@dataclass(frozen=True)
class Arc:
    """A circular arc: centre and radius (metres), start angle and signed sweep (radians).

    The arc runs from ``center + radius * (cos a0, sin a0)`` through the angle
    ``a0 + sweep``; ``sweep > 0`` is counter-clockwise. ``abs(sweep) == 2 pi``
    is a full circle.
    """

    center: tuple[float, float]
    radius: float
    start_angle: float
    sweep: float

    def __post_init__(self):
        if not (self.radius > 0 and math.isfinite(self.radius)):
            raise InvalidShapeError(f"arc radius must be positive and finite, got {self.radius!r}")
        if not math.isfinite(self.sweep) or self.sweep == 0 or abs(self.sweep) > 2 * math.pi + 1e-12:
            raise InvalidShapeError(f"arc sweep must be in (0, 2 pi] in magnitude, got {self.sweep!r}")

    @property
    def length(self) -> float:
        return self.radius * abs(self.sweep)

    @property
    def start(self) -> tuple[float, float]:
        return self._at(self.start_angle)

    @property
    def end(self) -> tuple[float, float]:
        return self._at(self.start_angle + self.sweep)

    def _at(self, angle: float) -> tuple[float, float]:
        return (self.center[0] + self.radius * math.cos(angle),
                self.center[1] + self.radius * math.sin(angle))

    def reversed(self) -> "Arc":
        return Arc(self.center, self.radius, self.start_angle + self.sweep, -self.sweep)

    def scaled(self, k: float) -> "Arc":
        return Arc(_scale(self.center, k), self.radius * k, self.start_angle, self.sweep)

    def point_at(self, arc_length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and unit tangents (direction of travel) at the given arc lengths."""
        direction = math.copysign(1.0, self.sweep)
        phi = self.start_angle + direction * np.asarray(arc_length, float) / self.radius
        radial = np.stack([np.cos(phi), np.sin(phi)], axis=1)
        points = np.asarray(self.center, float) + self.radius * radial
        tangents = direction * np.stack([-radial[:, 1], radial[:, 0]], axis=1)
        return points, tangents

    def polyline(self, chord_error: float) -> np.ndarray:
        """Vertices from the start point on, excluding the end point."""
        ratio = min(chord_error / self.radius, 1.0)
        max_step = 2.0 * math.acos(1.0 - ratio)
        n = max(int(math.ceil(abs(self.sweep) / max_step)), 8)
        angles = self.start_angle + self.sweep * np.arange(n) / n
        return np.asarray(self.center) + self.radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)


Primitive = Union[Line, Arc]
Loop = tuple[Primitive, ...]


def _scale(p: Sequence[float], k: float) -> tuple[float, float]:
    return (p[0] * k, p[1] * k)


def _loop_polyline(loop: Loop, chord_error_fraction: float) -> np.ndarray:
    parts = [prim.polyline(chord_error_fraction * getattr(prim, "radius", 1.0)) for prim in loop]
    return np.concatenate(parts, axis=0)


def _signed_area(vertices: np.ndarray) -> float:
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _reverse_loop(loop: Loop) -> Loop:
    return tuple(prim.reversed() for prim in reversed(loop))


def orient_loop(loop: Sequence[Primitive], material_inside: bool) -> Loop:
    """The loop, reversed if needed, so that the material lies to its left."""
    loop = tuple(loop)
    area = _signed_area(_loop_polyline(loop, 1e-3))
    counter_clockwise = area > 0
    return loop if counter_clockwise == material_inside else _reverse_loop(loop)


@dataclass(frozen=True)
class Shape:
    """A planar part: an outside loop and hole loops of lines and arcs (metres, frame P)."""

    name: str
    outside: Loop
    holes: tuple[Loop, ...] = field(default_factory=tuple)

    def __post_init__(self):
        validate_loops(self.outside, self.holes, self.name)
        object.__setattr__(self, "outside", orient_loop(self.outside, material_inside=True))
        object.__setattr__(self, "holes", tuple(orient_loop(h, material_inside=False) for h in self.holes))

    @property
    def loops(self) -> tuple[Loop, ...]:
        """Outside loop first, then the holes."""
        return (self.outside,) + tuple(self.holes)

    def scaled(self, k: float) -> "Shape":
        """Every length multiplied by ``k`` (about the origin of P)."""
        if not k > 0:
            raise InvalidParameterError(f"scale must be positive, got {k!r}")
        return Shape(self.name, tuple(p.scaled(k) for p in self.outside),
                     tuple(tuple(p.scaled(k) for p in h) for h in self.holes))

    def polygon(self, chord_error_fraction: float = ARC_CHORD_ERROR_FRACTION):
        """The material as a shapely Polygon (holes as interiors)."""
        import shapely

        outside = _loop_polyline(self.outside, chord_error_fraction)
        holes = [_loop_polyline(h, chord_error_fraction) for h in self.holes]
        return shapely.Polygon(outside, holes)

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the material, metres."""
        v = _loop_polyline(self.outside, 1e-4)
        return (float(v[:, 0].min()), float(v[:, 1].min()), float(v[:, 0].max()), float(v[:, 1].max()))


def polygon_loop(vertices: Sequence[Sequence[float]]) -> Loop:
    """A closed loop of straight sides through the given vertices."""
    v = [tuple(map(float, p)) for p in vertices]
    return tuple(Line(v[i], v[(i + 1) % len(v)]) for i in range(len(v)))


def circle_loop(center: Sequence[float], radius: float) -> Loop:
    """A full circle as one arc starting at angle 0."""
    return (Arc((float(center[0]), float(center[1])), float(radius), 0.0, 2 * math.pi),)


def points_on_primitive(prim: Primitive, spacing: float) -> np.ndarray:
    """Arc lengths of the edge points on one side or arc: s, 2s, ..., n s with n = floor(L/s) - 1."""
    n = int(math.floor(prim.length / spacing * (1 + POINT_COUNT_SLACK))) - 1
    return spacing * np.arange(1, max(n, 0) + 1, dtype=float)


# --- building primitives from end points, tangents and Bezier curves --------------------

#: Tangent-chord angle (radians) below which :func:`arc_from_tangent` gives a Line:
#: an arc turning less has its centre so far away that rounding would move its
#: end points by up to 1e-10 of its chord (a Line in its place strays from the arc
#: by at most 2.5e-7 of the chord).
STRAIGHT_ANGLE = 1e-6

#: Points per piece at which :func:`cubic_to_primitives` measures its distance to the curve.
BEZIER_SAMPLES = 24

#: Bisection steps of :func:`cubic_to_primitives` on the curve's parameter before it gives
#: up finding a piece that fits (a piece 2^-40 of the curve long always does, unless cusped).
BEZIER_MAX_HALVINGS = 40


def arc_through(p0: Sequence[float], p1: Sequence[float], sweep: float) -> Arc:
    """The arc from ``p0`` to ``p1`` (distinct) turning through ``sweep`` (radians, > 0 counter-clockwise)."""
    cx, cy = p1[0] - p0[0], p1[1] - p0[1]
    d = math.hypot(cx, cy)
    half = 0.5 * sweep
    h = 0.5 * d / math.tan(half)  # signed distance of the centre to the left of the chord
    center = (0.5 * (p0[0] + p1[0]) - h * cy / d, 0.5 * (p0[1] + p1[1]) + h * cx / d)
    radius = 0.5 * d / abs(math.sin(half))
    return Arc(center, radius, math.atan2(p0[1] - center[1], p0[0] - center[0]), sweep)


def arc_from_tangent(p: Sequence[float], tangent: Sequence[float], q: Sequence[float]):
    """The arc (or Line) leaving ``p`` along the unit ``tangent`` and reaching ``q``; None if it
    would have to turn back (``q`` straight behind ``p``)."""
    p, q = (float(p[0]), float(p[1])), (float(q[0]), float(q[1]))
    w = (q[0] - p[0], q[1] - p[1])
    along = w[0] * tangent[0] + w[1] * tangent[1]
    left = tangent[0] * w[1] - tangent[1] * w[0]
    alpha = math.atan2(left, along)  # tangent-chord angle: half the sweep
    if abs(alpha) < STRAIGHT_ANGLE:
        return Line(p, q) if along > 0 else None
    return arc_through(p, q, 2.0 * alpha)


def _cubic_at(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    t = np.asarray(t, float)[:, None]
    u = 1.0 - t
    return u ** 3 * ctrl[0] + 3 * u * u * t * ctrl[1] + 3 * u * t * t * ctrl[2] + t ** 3 * ctrl[3]


def _split(ctrl: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The cubic Bezier curve's pieces on [0, t] and [t, 1] (de Casteljau)."""
    a = ctrl[:-1] + t * (ctrl[1:] - ctrl[:-1])
    b = a[:-1] + t * (a[1:] - a[:-1])
    c = b[0] + t * (b[1] - b[0])
    return np.array([ctrl[0], a[0], b[0], c]), np.array([c, b[1], a[2], ctrl[3]])


def _piece(ctrl: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """The control points of the curve's piece on [t0, t1]."""
    tail = _split(ctrl, t0)[1] if t0 > 0 else ctrl
    return _split(tail, (t1 - t0) / (1.0 - t0))[0] if t1 < 1 else tail


def _distance_to_polyline(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    a, ab = vertices[:-1], vertices[1:] - vertices[:-1]
    rel = points[:, None, :] - a
    t = np.clip((rel * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
    return np.hypot(*np.moveaxis(rel - t[..., None] * ab, -1, 0)).min(axis=1)


def _distance_to_primitive(points: np.ndarray, prim: Primitive) -> np.ndarray:
    """Exact distance of each point to a side or an arc."""
    if isinstance(prim, Line):
        return _distance_to_polyline(points, np.array([prim.start, prim.end], float))
    rel = points - np.asarray(prim.center, float)
    along = np.mod((np.arctan2(rel[:, 1], rel[:, 0]) - prim.start_angle) * math.copysign(1.0, prim.sweep),
                   2 * math.pi)
    to_ends = np.minimum(np.hypot(*(points - prim.start).T), np.hypot(*(points - prim.end).T))
    return np.where(along <= abs(prim.sweep), np.abs(np.hypot(rel[:, 0], rel[:, 1]) - prim.radius), to_ends)


def _within(ctrl: np.ndarray, prims: Sequence[Primitive], tolerance: float) -> bool:
    """Whether the curve and the primitives stay within ``tolerance`` of each other, both ways,
    at sample points (the curve's points to the primitives first: most failing fits stop there)."""
    samples = _cubic_at(ctrl, np.linspace(0.0, 1.0, BEZIER_SAMPLES + 1))
    if np.min([_distance_to_primitive(samples, p) for p in prims], axis=0).max() > tolerance:
        return False
    curve = _cubic_at(ctrl, np.linspace(0.0, 1.0, 8 * BEZIER_SAMPLES + 1))
    on_fit = np.vstack([p.point_at(np.linspace(0.0, p.length, BEZIER_SAMPLES + 1))[0] for p in prims])
    return bool(_distance_to_polyline(on_fit, curve).max() <= tolerance)


def _unit(*candidates: np.ndarray):
    for v in candidates:
        n = math.hypot(v[0], v[1])
        if n > 0:
            return v / n
    return None


def _biarc(ctrl: np.ndarray):
    """Two arcs from the curve's start to its end, tangent to it at both ends and to each
    other where they meet (the biarc whose two tangent legs are equally long), or None."""
    p0, p1 = ctrl[0], ctrl[3]
    t0 = _unit(ctrl[1] - ctrl[0], ctrl[2] - ctrl[0])
    t1 = _unit(ctrl[3] - ctrl[2], ctrl[3] - ctrl[1])
    v = p1 - p0
    if t0 is None or t1 is None or not v.any():
        return None
    t = t0 + t1
    vt, vv, a = float(v @ t), float(v @ v), float(t @ t) - 4.0
    # Legs of length d: |v - d t| = 2 d, the positive root of (t.t - 4) d^2 - 2 (v.t) d + v.v = 0.
    root = vt + math.sqrt(max(vt * vt - a * vv, 0.0))
    d = vv / root if root > 0 else math.nan
    if not (d > 0 and math.isfinite(d)):
        return None
    q0, q1 = p0 + d * t0, p1 - d * t1
    joint = 0.5 * (q0 + q1)
    if min(math.dist(joint, p0), math.dist(joint, p1)) < 1e-9 * math.sqrt(vv):
        single = arc_from_tangent(p0, t0, p1)
        return None if single is None else [single]
    first, second = arc_from_tangent(p0, t0, joint), arc_from_tangent(joint, _unit(q1 - q0), p1)
    return None if first is None or second is None else [first, second]


def _fit(ctrl: np.ndarray, tolerance: float):
    """A Line, or else a biarc, within ``tolerance`` of the whole curve; None if neither is."""
    p0, p3 = tuple(map(float, ctrl[0])), tuple(map(float, ctrl[3]))
    if p0 == p3:
        return None
    for fit in ([Line(p0, p3)], _biarc(ctrl)):
        if fit is not None and _within(ctrl, fit, tolerance):
            return fit
    return None


def cubic_to_primitives(ctrl: Sequence[Sequence[float]], tolerance: float) -> list:
    """Lines and circular arcs within ``tolerance`` of the cubic Bezier curve with control points ``ctrl``.

    From the start of the curve on, the longest piece that one Line or one biarc
    (two arcs tangent to the curve at the piece's ends and to each other) fits
    within ``tolerance`` is found by bisection on the curve's parameter, then the
    next. The pieces join with the curve's own tangents, so a concave bay becomes
    a few concave arcs, never a chain of short lines. Distances are measured at
    ``BEZIER_SAMPLES`` points per piece, both ways.
    """
    ctrl = np.asarray(ctrl, float)
    if not np.abs(ctrl - ctrl[0]).max() > 0:
        return []
    out, start = [], 0.0
    while True:
        fit = _fit(_piece(ctrl, start, 1.0), tolerance)
        if fit is not None:
            return out + fit
        good, bad = start, 1.0  # the longest piece from start that fits ends in [good, bad)
        for _ in range(BEZIER_MAX_HALVINGS):
            mid = 0.5 * (good + bad)
            trial = _fit(_piece(ctrl, start, mid), tolerance)
            if trial is None:
                bad = mid
            else:
                good, fit = mid, trial
            if fit is not None and bad - good < 0.03 * (bad - start):
                break
        if fit is None:
            raise InvalidShapeError(f"the Bezier curve from {tuple(map(float, ctrl[0]))} to "
                                    f"{tuple(map(float, ctrl[3]))} cannot be replaced by arcs "
                                    f"within {tolerance:g}")
        out += fit
        start = good
