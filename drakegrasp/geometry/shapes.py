"""Analytic planar shapes: closed loops of straight sides and circular arcs.

A :class:`Shape` is an outside loop and zero or more hole loops, in metres, in
the part frame P (x, y in the plane of the table). Loops are normalized on
construction so that the material always lies to the left of the direction of
travel (outside loop counter-clockwise, holes clockwise, in a right-handed
x-y frame). With that orientation an arc that turns clockwise (``sweep < 0``)
has its centre on the free side: it is concave as seen from the material.

Shapes are plain data. :meth:`Shape.polygon` gives the material as a shapely
polygon (arcs polygonized to a chord error far below any planner tolerance),
which the planner queries for finger clearance and the false-minimum test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence, Union

import numpy as np

from drakegrasp.errors import InvalidParameterError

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
        if not self.radius > 0:
            raise InvalidParameterError(f"arc radius must be positive, got {self.radius!r}")
        if self.sweep == 0 or abs(self.sweep) > 2 * math.pi + 1e-12:
            raise InvalidParameterError(f"arc sweep must be in (0, 2 pi] in magnitude, got {self.sweep!r}")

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


def _check_closed(loop: Loop, what: str) -> None:
    if not loop:
        raise InvalidParameterError(f"{what} has no sides")
    size = max(prim.length for prim in loop)
    for a, b in zip(loop, loop[1:] + loop[:1]):
        if math.dist(a.end, b.start) > 1e-9 * size:
            raise InvalidParameterError(f"{what} is not closed: {a.end} does not meet {b.start}")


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
        _check_closed(tuple(self.outside), f"outside edge of {self.name!r}")
        for i, hole in enumerate(self.holes):
            _check_closed(tuple(hole), f"hole {i} of {self.name!r}")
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
