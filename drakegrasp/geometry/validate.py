"""Checks that a shape's loops describe a real planar part.

:func:`validate_loops` runs on every :class:`~drakegrasp.geometry.shapes.Shape`
at construction (built-in, read from an outline file, or made in Python) and
raises :class:`~drakegrasp.errors.InvalidShapeError` on the first fault it
finds, naming the shape, the loop (``"outside loop"``, ``"hole 2"``: holes
count from 1 in the order given) and the offending value:

1. a primitive that is not a Line or an Arc, or holds a NaN or an infinity
   (coordinate, radius, angle);
2. a side or arc of (nearly) zero length;
3. a loop that is not closed (the end of one primitive is not the start of
   the next);
4. a loop that crosses or touches itself (a bow tie), or encloses no area;
5. a hole that lies outside the outside loop, crosses or touches its edge;
6. two holes that overlap, touch, or lie one inside the other.

Tests 1 to 3 are exact on the primitives. Tests 4 to 6 run with shapely on
the loops polygonized to a chord error well below the touching distance, so
two exactly tangent circles count as touching. Every tolerance is relative to
the shape's size ``L`` (:func:`shape_size`), so a shape and its scaled copy
pass or fail together.
"""

from __future__ import annotations

import math
import re
from typing import Optional, Sequence

import numpy as np

from drakegrasp.errors import InvalidShapeError

#: What a primitive offers (duck typing: this module must not import shapes, which calls it).
_PRIMITIVE_ATTRIBUTES = ("start", "end", "length", "polyline")
_ARC_ATTRIBUTES = ("center", "radius", "start_angle", "sweep")

#: Closure tolerance, dimensionless (fraction of the shape size L): the end of
#: each primitive must lie within ``CLOSURE_TOLERANCE * L`` of the start of the next.
CLOSURE_TOLERANCE = 1e-9

#: Shortest side or arc, dimensionless (fraction of L): a primitive shorter
#: than ``MIN_LENGTH_FRACTION * L`` is a zero-length side or arc.
MIN_LENGTH_FRACTION = 1e-9

#: Touching distance, dimensionless (fraction of L): two loops, or two
#: non-adjacent stretches of one loop, closer than ``CLEARANCE_FRACTION * L``
#: touch (for L = 0.3 m: 0.3 um).
CLEARANCE_FRACTION = 1e-6

#: Chord error of the polygonized loops of the shapely tests, dimensionless
#: (fraction of L); a quarter of the touching distance, so that polygonizing
#: can neither hide a contact nor invent one larger than the clearance.
POLYGON_CHORD_FRACTION = 0.25 * CLEARANCE_FRACTION


def loop_name(index: int) -> str:
    """``"outside loop"`` for loop 0, ``"hole k"`` (k from 1) for the others."""
    return "outside loop" if index == 0 else f"hole {index}"


def _fmt(p: Sequence[float]) -> str:
    return f"({p[0]:.9g}, {p[1]:.9g})"


def _is_arc(prim) -> bool:
    return all(hasattr(prim, a) for a in _ARC_ATTRIBUTES)


def _numbers(prim) -> dict:
    if not _is_arc(prim):
        return {"start x": prim.start[0], "start y": prim.start[1], "end x": prim.end[0], "end y": prim.end[1]}
    return {"centre x": prim.center[0], "centre y": prim.center[1], "radius": prim.radius,
            "start angle": prim.start_angle, "sweep": prim.sweep}


def shape_size(loops: Sequence[Sequence]) -> float:
    """The size L of a shape (m): the diagonal of the box around every primitive's
    end points and every arc's whole circle."""
    xs, ys = [], []
    for loop in loops:
        for prim in loop:
            if _is_arc(prim):
                (cx, cy), r = prim.center, prim.radius
                xs += [cx - r, cx + r]
                ys += [cy - r, cy + r]
            else:
                xs += [prim.start[0], prim.end[0]]
                ys += [prim.start[1], prim.end[1]]
    if not xs:
        return 0.0
    return math.hypot(max(xs) - min(xs), max(ys) - min(ys))


def _check_primitives(loops: Sequence[Sequence], names: Sequence[str]) -> None:
    """Test 1: every primitive is a Line or Arc of finite numbers; every loop has one."""
    for loop, what in zip(loops, names):
        if len(loop) == 0:
            raise InvalidShapeError(f"{what} has no sides")
        for k, prim in enumerate(loop):
            if not all(hasattr(prim, a) for a in _PRIMITIVE_ATTRIBUTES):
                raise InvalidShapeError(f"{what}, primitive {k}: {type(prim).__name__} {prim!r} "
                                        "is not a Line or an Arc")
            for label, value in _numbers(prim).items():
                if not math.isfinite(value):
                    raise InvalidShapeError(f"{what}, primitive {k} ({type(prim).__name__}): "
                                            f"{label} is {value!r}, not a finite number")


def _check_lengths_and_closure(loops, names, size: float) -> None:
    """Tests 2 and 3: no zero-length primitive; each primitive ends where the next starts."""
    min_length, gap_tol = MIN_LENGTH_FRACTION * size, CLOSURE_TOLERANCE * size
    for loop, what in zip(loops, names):
        for k, prim in enumerate(loop):
            if not prim.length > min_length:
                raise InvalidShapeError(f"{what}, primitive {k} ({type(prim).__name__} from "
                                        f"{_fmt(prim.start)} to {_fmt(prim.end)}) has zero length: "
                                        f"{prim.length:.3g} m, not above {min_length:.3g} m")
        for k, (a, b) in enumerate(zip(loop, tuple(loop[1:]) + tuple(loop[:1]))):
            gap = math.dist(a.end, b.start)
            if gap > gap_tol:
                nxt = (k + 1) % len(loop)
                raise InvalidShapeError(f"{what} is not closed: primitive {k} ends at {_fmt(a.end)} "
                                        f"but primitive {nxt} starts at {_fmt(b.start)}, {gap:.3g} m "
                                        f"apart (tolerance {gap_tol:.3g} m)")


def _polyline(loop, chord_error: float) -> np.ndarray:
    return np.concatenate([prim.polyline(chord_error) for prim in loop], axis=0)


def _where(geometry) -> str:
    """A point of a (non-empty) shapely geometry, for a message."""
    p = geometry.representative_point() if not geometry.is_empty else None
    return "" if p is None or p.is_empty else f" near {_fmt((p.x, p.y))} m"


def _check_simple(rings, names, clearance: float) -> list:
    """Test 4: each loop a simple ring around some area. Returns the loops' polygons."""
    import shapely
    from shapely.validation import explain_validity

    polygons = []
    for ring, what in zip(rings, names):
        poly = shapely.Polygon(ring)
        if not ring.is_simple or not poly.is_valid:
            reason = explain_validity(poly) if not poly.is_valid else "Self-intersection"
            match = re.fullmatch(r"(.*)\[(\S+) (\S+)\]", reason)
            if match:
                reason = f"{match[1].lower()} at ({float(match[2]):.9g}, {float(match[3]):.9g}) m"
            raise InvalidShapeError(f"{what} intersects itself: {reason} (a loop must not cross "
                                    "or touch itself, like a bow tie)")
        if poly.area <= clearance * clearance:
            raise InvalidShapeError(f"{what} encloses no area ({poly.area:.3g} m^2)")
        polygons.append(poly)
    return polygons


def _check_holes(rings, polygons, names, clearance: float) -> None:
    """Tests 5 and 6: holes strictly inside the outside loop and apart from each other."""
    import shapely

    outside, outside_ring = polygons[0], rings[0]
    shapely.prepare(outside_ring)  # an index for the distance tests below
    for i in range(1, len(polygons)):
        hole, what = polygons[i], names[i]
        if not outside.intersects(hole):
            raise InvalidShapeError(f"{what} lies outside the {names[0]} "
                                    f"(at {_fmt(hole.centroid.coords[0])} m)")
        if hole.contains(outside):
            raise InvalidShapeError(f"{what} encloses the {names[0]}")
        if not outside.contains(hole):
            raise InvalidShapeError(f"{what} crosses the edge of the {names[0]}"
                                    f"{_where(outside_ring.intersection(rings[i]))}")
        if shapely.dwithin(outside_ring, rings[i], clearance):
            near = shapely.shortest_line(outside_ring, rings[i])
            raise InvalidShapeError(f"{what} touches the edge of the {names[0]}{_where(near)} "
                                    f"(closer than {clearance:.3g} m)")
    holes = polygons[1:]
    if len(holes) < 2:
        return
    tree = shapely.STRtree(holes)
    pairs = tree.query(holes, predicate="dwithin", distance=clearance)
    for a, b in sorted({(min(a, b), max(a, b)) for a, b in zip(*pairs) if a != b}):
        i, j = a + 1, b + 1
        pa, pb = polygons[i], polygons[j]
        if pa.contains(pb) or pb.contains(pa):
            inner, outer = (j, i) if pa.contains(pb) else (i, j)
            raise InvalidShapeError(f"{names[inner]} lies inside {names[outer]}")
        if pa.intersects(pb) and pa.intersection(pb).area > 0:
            raise InvalidShapeError(f"{names[i]} and {names[j]} overlap{_where(pa.intersection(pb))}")
        near = shapely.shortest_line(rings[i], rings[j])
        raise InvalidShapeError(f"{names[i]} and {names[j]} touch{_where(near)} "
                                f"(closer than {clearance:.3g} m)")


def validate_loops(outside: Sequence, holes: Sequence[Sequence] = (), name: str = "shape",
                   loop_names: Optional[Sequence[str]] = None) -> None:
    """Raise :class:`InvalidShapeError` unless the loops form a valid part (module docstring).

    ``outside`` and each of ``holes`` is a sequence of Line/Arc primitives in
    metres, in either direction. ``loop_names`` (outside first) replaces the
    default ``"outside loop"``, ``"hole k"`` in the messages, which all start
    with ``shape 'name'``.
    """
    import shapely

    loops = [tuple(outside)] + [tuple(h) for h in holes]
    names = list(loop_names) if loop_names is not None else [loop_name(i) for i in range(len(loops))]
    try:
        _check_primitives(loops, names)
        size = shape_size(loops)
        if not size > 0:
            raise InvalidShapeError(f"has zero size (every point at {_fmt(loops[0][0].start)})")
        _check_lengths_and_closure(loops, names, size)
        chord, clearance = POLYGON_CHORD_FRACTION * size, CLEARANCE_FRACTION * size
        rings = []
        for loop, what in zip(loops, names):
            vertices = _polyline(loop, chord)
            if len(vertices) < 3:
                raise InvalidShapeError(f"{what} encloses no area (only {len(vertices)} vertices)")
            rings.append(shapely.LinearRing(vertices))
        polygons = _check_simple(rings, names, clearance)
        _check_holes(rings, polygons, names, clearance)
    except InvalidShapeError as err:
        raise InvalidShapeError(f"shape {name!r}: {err}") from None
