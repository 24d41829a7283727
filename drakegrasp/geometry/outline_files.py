"""Outline files: a part's outline read from, or written to, a DXF or SVG drawing.

:func:`load_outline` turns a drawing into a :class:`~drakegrasp.geometry.shapes.Shape`
whose straight sides and circular arcs are the drawing's own, as exact
:class:`~drakegrasp.geometry.shapes.Line` and :class:`~drakegrasp.geometry.shapes.Arc`
primitives (never a polygonized copy), so a part planned from its drawing
plans exactly as the analytic shape does. :func:`write_dxf` and
:func:`write_svg` write a Shape out so that :func:`load_outline` gives the
same primitives back.

Reading, in four steps:

1. entities become *chains* of primitives in the drawing's coordinates
   (DXF: world coordinates; SVG: the root's user coordinates, after the
   elements' ``transform`` attributes);
2. chains that are not closed by themselves are joined end to end within
   ``CHAIN_TOLERANCE`` of the drawing's size; an end that nothing continues,
   or a point where three ends meet, is an error naming the entity and the
   point (in drawing units). Tiny gaps are closed by moving the end of a
   straight side (an arc keeps its circle unless the gap is above the
   shape's closure tolerance);
3. the drawing's units give metres (and SVG's y axis, which points down, is
   flipped: y_m = -k y, so that the part is seen in a right-handed x-y frame,
   as on screen);
4. the loop enclosing the largest area is the outside, every other loop a
   hole; a loop inside a hole is an error. The Shape is validated
   (:mod:`drakegrasp.geometry.validate`) with the entities named in messages.

Every error is an :class:`~drakegrasp.errors.OutlineFileError` (or an
:class:`~drakegrasp.errors.InvalidShapeError` for bad geometry) whose message
starts with the file's path; never an ezdxf or XML traceback.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence, Union
from xml.sax.saxutils import escape

import numpy as np

from drakegrasp.errors import InvalidParameterError, InvalidShapeError, OutlineFileError
from drakegrasp.geometry import validate
from drakegrasp.geometry.shapes import (Arc, Line, Primitive, Shape, arc_through, circle_loop,
                                        cubic_to_primitives)

#: Metres per drawing unit, by the names ``load_outline(units=...)`` and the writers accept.
UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}

#: DXF header $INSUNITS codes that are read: 0 (unitless) is taken as millimetres.
DXF_INSUNITS = {0: "mm", 1: "in", 4: "mm", 5: "cm", 6: "m"}

#: Chain tolerance, dimensionless (fraction of the drawing's size, the diagonal
#: of the box around all its entities): two entity ends this close are one
#: vertex, and an entity shorter than this is dropped (for a 300 mm drawing: 0.3 um).
CHAIN_TOLERANCE = 1e-6

#: Largest distance (m, after units) between an SVG Bezier curve (C, S, Q, T)
#: and the circular arcs that replace it.
BEZIER_TOLERANCE = 1e-5

#: SVG arcs, dimensionless: an arc whose chord is within this fraction of its
#: diameter is read as an exact half circle (its centre, the chord's middle,
#: is otherwise ill-conditioned: rounding of the end points by 1e-16 moves it
#: by 1e-8 of the radius).
SVG_SEMICIRCLE_SNAP = 1e-12

#: Metres per SVG/CSS length unit (a user unit without a viewBox is one px).
SVG_LENGTH_UNITS = {"px": 0.0254 / 96, "in": 0.0254, "cm": 1e-2, "mm": 1e-3, "pt": 0.0254 / 72,
                    "pc": 0.0254 / 6, "q": 0.25e-3}

_Matrix = tuple  # (a, b, c, d, e, f): x' = a x + c y + e, y' = b x + d y + f, as SVG's matrix()
_IDENTITY: _Matrix = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)


@dataclass
class _Chain:
    """Consecutive primitives read from one entity (in drawing units), and its name."""

    prims: list
    label: str
    closed: bool = False


@dataclass
class _Drawing:
    """What a reader found: chains in drawing units and the map to metres."""

    chains: list
    to_metres: _Matrix
    unit: str


# --- primitives in drawing coordinates -------------------------------------------------


def _fmt_point(p: Sequence[float]) -> str:
    return f"({p[0]:.9g}, {p[1]:.9g})"


def _reverse(prims: Sequence[Primitive]) -> list:
    return [p.reversed() for p in reversed(prims)]


def _is_full_circle(prim) -> bool:
    return isinstance(prim, Arc) and abs(abs(prim.sweep) - 2 * math.pi) < 1e-12


def _map_primitive(prim: Primitive, m: _Matrix, label: str) -> Primitive:
    """``prim`` under the affine map ``m``; arcs need a similarity (rotation, uniform
    scale, mirror). A full circle comes out as :func:`circle_loop` makes it (from angle 0)."""
    a, b, c, d, e, f = m

    def apply(p):
        return (a * p[0] + c * p[1] + e, b * p[0] + d * p[1] + f)

    if isinstance(prim, Line):
        return Line(apply(prim.start), apply(prim.end))
    det = a * d - b * c
    scale = math.sqrt(abs(det))
    mirror = det < 0
    if not (scale > 0 and math.isclose(a, -d if mirror else d, abs_tol=1e-9 * scale)
            and math.isclose(b, c if mirror else -c, abs_tol=1e-9 * scale)):
        raise OutlineFileError(f"{label}: an arc under the transform matrix({', '.join(f'{v:g}' for v in m)})"
                               " would be an ellipse; only moves, rotations, uniform scales and mirrors "
                               "are read")
    center, radius = apply(prim.center), prim.radius * scale
    if _is_full_circle(prim):
        return circle_loop(center, radius)[0]
    turn = math.atan2(b, a)
    if mirror:
        return Arc(center, radius, turn - prim.start_angle, -prim.sweep)
    return Arc(center, radius, turn + prim.start_angle, prim.sweep)


def _compose(m: _Matrix, n: _Matrix) -> _Matrix:
    """The map ``m`` after ``n``."""
    a, b, c, d, e, f = m
    p, q, r, s, t, u = n
    return (a * p + c * q, b * p + d * q, a * r + c * s, b * r + d * s, a * t + c * u + e, b * t + d * u + f)


# --- chaining ------------------------------------------------------------------------


def _close_gaps(prims: list, arc_gap: float) -> list:
    """Make each primitive start exactly where the previous one ends (lines move, arcs stay
    on their circle unless the gap exceeds ``arc_gap``)."""
    n = len(prims)
    for i in range(n):
        j = (i + 1) % n
        a, b = prims[i], prims[j]
        if isinstance(b, Line):
            prims[j] = Line(a.end, b.end)
        elif isinstance(a, Line):
            prims[i] = Line(a.start, b.start)
        elif math.dist(a.end, b.start) > arc_gap and not _is_full_circle(b):
            prims[j] = arc_through(a.end, b.end, b.sweep)
    return prims


def _chain_loops(chains: Sequence[_Chain], unit: str) -> list[_Chain]:
    """Closed loops (each a _Chain) from the chains, joined end to end within the chain tolerance."""
    from scipy.spatial import cKDTree

    size = validate.shape_size([c.prims for c in chains])
    tol = CHAIN_TOLERANCE * size
    arc_gap = 0.25 * validate.CLOSURE_TOLERANCE * size
    kept = []
    for c in chains:
        prims = [p for p in c.prims if p.length > tol]
        if prims:
            kept.append(_Chain(prims, c.label, c.closed))
    loops = [_Chain(_close_gaps(c.prims, arc_gap), c.label, True) for c in kept if c.closed]
    open_chains = [c for c in kept if not c.closed]
    if not open_chains:
        return loops
    ends = np.array([[c.prims[0].start, c.prims[-1].end] for c in open_chains], float).reshape(-1, 2)
    partners: list[list[int]] = [[] for _ in ends]
    for i, j in cKDTree(ends).query_pairs(tol):
        partners[i].append(j)
        partners[j].append(i)
    for k, found in enumerate(partners):
        where = f"{_fmt_point(ends[k])} {unit}"
        if not found:
            raise OutlineFileError(f"the outline is not closed: {open_chains[k // 2].label} "
                                   f"{'starts' if k % 2 == 0 else 'ends'} at {where} and no other entity "
                                   f"continues it (within {tol:.3g} {unit})")
        if len(found) > 1:
            names = ", ".join(sorted({open_chains[q // 2].label for q in [k] + found}))
            raise OutlineFileError(f"the outline branches at {where}: {len(found) + 1} entity ends meet "
                                   f"there ({names})")
    used = [False] * len(open_chains)
    for first in range(len(open_chains)):
        if used[first]:
            continue
        prims, labels, k = [], [], 2 * first
        while True:
            chain = open_chains[k // 2]
            used[k // 2] = True
            forward = k % 2 == 0
            prims += chain.prims if forward else _reverse(chain.prims)
            labels.append(chain.label)
            k = partners[k + 1 if forward else k - 1][0]
            if k == 2 * first:
                break
        label = labels[0] if len(labels) == 1 else f"{labels[0]} and {len(labels) - 1} more entities"
        loops.append(_Chain(_close_gaps(prims, arc_gap), label, True))
    return loops


def _polygon(prims: Sequence[Primitive]):
    """A coarse shapely polygon of a loop (arcs to 1e-4 of their radius), to compare loops."""
    import shapely

    return shapely.Polygon(np.concatenate([p.polyline(1e-4 * getattr(p, "radius", 1.0)) for p in prims]))


def _shape_from_drawing(drawing: _Drawing, name: str) -> Shape:
    """The Shape of a drawing: its loops in metres, the largest the outside, the others holes."""
    import shapely

    if not drawing.chains:
        raise OutlineFileError("the drawing holds no lines, arcs or circles")
    loops = _chain_loops(drawing.chains, drawing.unit)
    if not loops:
        raise OutlineFileError("the drawing holds no closed loop")
    metric = [[_map_primitive(p, drawing.to_metres, loop.label) for p in loop.prims] for loop in loops]
    polygons = [_polygon(loop) for loop in metric]
    first = int(np.argmax([poly.area for poly in polygons]))
    order = [first] + [i for i in range(len(loops)) if i != first]
    labels = [loops[i].label for i in order]
    outside, holes = metric[first], [metric[i] for i in order[1:]]
    names = [f"outside loop ({labels[0]})"] + [f"hole {i} ({lab})" for i, lab in enumerate(labels[1:], 1)]
    holes_polygons = [polygons[i] for i in order[1:]]
    if len(holes) > 1 and all(poly.is_valid for poly in holes_polygons):  # else validate_loops says why
        inner, outer = shapely.STRtree(holes_polygons).query(holes_polygons, predicate="within")
        for i, j in zip(inner, outer):
            if i != j:
                raise OutlineFileError(f"{labels[i + 1]} lies inside {labels[j + 1]}, itself a hole in "
                                       f"{labels[0]}: nesting deeper than one level (an island in a "
                                       "hole) is not supported")
    validate.validate_loops(outside, holes, name, loop_names=names)
    return Shape(name, tuple(outside), tuple(tuple(h) for h in holes))


# --- DXF -----------------------------------------------------------------------------

#: DXF curves that are not lines or circular arcs: refused (other entities, text,
#: dimensions, hatches, points, are not outline and are ignored).
DXF_REFUSED = {"SPLINE", "ELLIPSE", "HELIX", "MLINE", "XLINE", "RAY", "3DSOLID", "REGION", "BODY"}
_DXF_UNIT_CODES = {"in": 1, "mm": 4, "cm": 5, "m": 6}


def _dxf_label(entity, parent: Optional[str]) -> str:
    handle = entity.dxf.get("handle")
    name = f"{entity.dxftype()} #{handle}" if handle else entity.dxftype()
    return f"{name} in {parent}" if parent else name


def _ocs_matrix(entity, label: str) -> _Matrix:
    """The entity's object coordinate system on the x-y plane: as is, or mirrored in x."""
    ex, ey, ez = entity.dxf.get("extrusion", (0.0, 0.0, 1.0))
    if abs(ex) > 1e-9 or abs(ey) > 1e-9 or ez == 0:
        raise OutlineFileError(f"{label} is not drawn in the x-y plane (extrusion ({ex:g}, {ey:g}, {ez:g}))")
    return _IDENTITY if ez > 0 else (-1.0, 0.0, 0.0, 1.0, 0.0, 0.0)


def _bulge_chain(points: Sequence[tuple], closed: bool, m: _Matrix, label: str) -> _Chain:
    """A polyline's (x, y, bulge) vertices as lines and arcs (bulge = tan(sweep / 4))."""
    prims = []
    n = len(points)
    for i in range(n if closed else n - 1):
        (x0, y0, bulge), (x1, y1, _) = points[i], points[(i + 1) % n]
        if (x0, y0) == (x1, y1):
            continue
        prim = Line((x0, y0), (x1, y1)) if bulge == 0 else arc_through((x0, y0), (x1, y1), 4 * math.atan(bulge))
        prims.append(_map_primitive(prim, m, label))
    return _Chain(prims, label, closed)


def _dxf_chains(entities, parent: Optional[str], chains: list) -> None:
    for e in entities:
        kind, label = e.dxftype(), _dxf_label(e, parent)
        if kind == "LINE":
            s, t = e.dxf.start, e.dxf.end
            chains.append(_Chain([Line((s.x, s.y), (t.x, t.y))], label))
        elif kind in ("ARC", "CIRCLE"):
            c, r = e.dxf.center, e.dxf.radius
            if not (r > 0 and math.isfinite(r)):
                raise OutlineFileError(f"{label} has radius {r!r}")
            sweep_deg = 360.0 if kind == "CIRCLE" else (e.dxf.end_angle - e.dxf.start_angle) % 360.0
            start = 0.0 if kind == "CIRCLE" else math.radians(e.dxf.start_angle)
            arc = Arc((c.x, c.y), r, start, math.radians(sweep_deg or 360.0))
            arc = _map_primitive(arc, _ocs_matrix(e, label), label)
            chains.append(_Chain([arc], label, _is_full_circle(arc)))
        elif kind == "LWPOLYLINE":
            points = [(float(x), float(y), float(b)) for x, y, b in e.get_points("xyb")]
            chains.append(_bulge_chain(points, e.closed, _ocs_matrix(e, label), label))
        elif kind == "POLYLINE":
            if not e.is_2d_polyline:
                raise OutlineFileError(f"{label} is a 3D polyline or mesh, not a 2D outline")
            points = [(v.dxf.location.x, v.dxf.location.y, v.dxf.get("bulge", 0.0)) for v in e.vertices]
            chains.append(_bulge_chain(points, e.is_closed, _ocs_matrix(e, label), label))
        elif kind == "INSERT":
            _dxf_chains(e.virtual_entities(), label, chains)
        elif kind in DXF_REFUSED:
            raise OutlineFileError(f"{label}: a {kind} is not made of lines and circular arcs; "
                                   "convert it to arcs (or a polyline) in the CAD program")


def _read_dxf(path: Path, units: Optional[str]) -> _Drawing:
    """The chains of a DXF file's model space and its unit (module docstring)."""
    import ezdxf

    try:
        doc = ezdxf.readfile(str(path))
    except Exception as err:  # ezdxf raises OSError, DXFStructureError, UnicodeError, ...
        raise OutlineFileError(f"cannot read the DXF file: {type(err).__name__}: {err}") from None
    if units is None:
        code = doc.header.get("$INSUNITS", 0)
        if code not in DXF_INSUNITS:
            raise OutlineFileError(f"drawing units $INSUNITS = {code!r} are not supported (0 unitless = mm, "
                                   "1 in, 4 mm, 5 cm, 6 m); give units=")
        units = DXF_INSUNITS[code]
    chains: list = []
    try:
        _dxf_chains(doc.modelspace(), None, chains)
    except ezdxf.DXFError as err:
        raise OutlineFileError(f"broken DXF entity: {err}") from None
    k = UNITS[units]
    return _Drawing(chains, (k, 0.0, 0.0, k, 0.0, 0.0), units)


# --- SVG -----------------------------------------------------------------------------

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_LENGTH = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z%]*)\s*$")
_TRANSFORM = re.compile(r"\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)\s*,?\s*")
#: Elements whose content is not drawn where it stands.
_SVG_NOT_DRAWN = {"defs", "clipPath", "mask", "marker", "pattern", "symbol", "metadata", "title", "desc",
                  "style", "script", "text", "linearGradient", "radialGradient", "filter", "foreignObject"}
_SVG_SHAPES = {"path", "line", "polyline", "polygon", "rect", "circle", "ellipse"}


def _numbers(text: Optional[str], label: str) -> list[float]:
    text = text or ""
    if _NUMBER.sub(" ", text).replace(",", " ").strip():
        raise OutlineFileError(f"{label}: cannot read the numbers {text!r}")
    return [float(x) for x in _NUMBER.findall(text)]


def _length(el, name: str, label: str, default: Optional[float] = None) -> float:
    """An attribute as a length in user units (CSS units allowed, 1 user unit = 1 px)."""
    text = el.get(name)
    if text is None:
        if default is None:
            raise OutlineFileError(f"{label} has no {name} attribute")
        return default
    match = _LENGTH.match(text)
    unit = match[2].lower() if match else None
    if match is None or (unit and unit not in SVG_LENGTH_UNITS):
        raise OutlineFileError(f"{label}: {name}={text!r} is not a length in px, in, cm, mm, pt or pc")
    return float(match[1]) * (SVG_LENGTH_UNITS[unit] / SVG_LENGTH_UNITS["px"] if unit else 1.0)


def _transform(text: str, label: str) -> _Matrix:
    """An SVG ``transform`` attribute as one matrix."""
    m, pos, text = _IDENTITY, 0, text.strip()
    while pos < len(text):
        match = _TRANSFORM.match(text, pos)
        if match is None:
            raise OutlineFileError(f"{label}: cannot read transform={text!r}")
        kind, v = match[1], _numbers(match[2], label)
        pos = match.end()
        if kind == "matrix" and len(v) == 6:
            n = tuple(v)
        elif kind == "translate" and len(v) in (1, 2):
            n = (1.0, 0.0, 0.0, 1.0, v[0], v[1] if len(v) == 2 else 0.0)
        elif kind == "scale" and len(v) in (1, 2):
            n = (v[0], 0.0, 0.0, v[-1], 0.0, 0.0)
        elif kind == "rotate" and len(v) in (1, 3):
            c, s = math.cos(math.radians(v[0])), math.sin(math.radians(v[0]))
            cx, cy = (v[1], v[2]) if len(v) == 3 else (0.0, 0.0)
            n = (c, s, -s, c, cx - c * cx + s * cy, cy - s * cx - c * cy)
        elif kind in ("skewX", "skewY") and len(v) == 1:
            t = math.tan(math.radians(v[0]))
            n = (1.0, 0.0, t, 1.0, 0.0, 0.0) if kind == "skewX" else (1.0, t, 0.0, 1.0, 0.0, 0.0)
        else:
            raise OutlineFileError(f"{label}: cannot read transform={text!r}")
        m = _compose(m, n)
    return m


class _PathScanner:
    """Reads the numbers, flags and command letters of an SVG path's ``d``."""

    def __init__(self, d: str, label: str):
        self.d, self.i, self.label = d, 0, label

    def _skip(self) -> None:
        while self.i < len(self.d) and self.d[self.i] in " \t\r\n,":
            self.i += 1

    def fail(self, what: str):
        raise OutlineFileError(f"{self.label}: expected {what} at character {self.i} of d={self.d[:60]!r}")

    def command(self) -> Optional[str]:
        self._skip()
        if self.i >= len(self.d):
            return None
        ch = self.d[self.i]
        if ch not in "MmLlHhVvCcSsQqTtAaZz":
            self.fail("a path command")
        self.i += 1
        return ch

    def has_number(self) -> bool:
        self._skip()
        return self.i < len(self.d) and self.d[self.i] in "+-.0123456789"

    def number(self) -> float:
        self._skip()
        match = _NUMBER.match(self.d, self.i)
        if match is None:
            self.fail("a number")
        self.i = match.end()
        return float(match[0])

    def flag(self) -> bool:
        self._skip()
        if self.i < len(self.d) and self.d[self.i] in "01":
            self.i += 1
            return self.d[self.i - 1] == "1"
        self.fail("an arc flag 0 or 1")


def _svg_arc(p0, p1, rx: float, ry: float, large: bool, positive: bool, label: str) -> list:
    """SVG's A command as a circular arc (sweep flag 1 = increasing angle)."""
    if rx == 0 or ry == 0:
        return [Line(p0, p1)]
    if not math.isclose(rx, ry, rel_tol=1e-9):
        raise OutlineFileError(f"{label}: elliptical arc (rx = {rx:g}, ry = {ry:g}) ending at {_fmt_point(p1)} "
                               "is not supported: only circular arcs (rx = ry)")
    ratio = math.dist(p0, p1) / (2 * rx)
    half = 0.5 * math.pi if ratio >= 1 - SVG_SEMICIRCLE_SNAP else math.asin(ratio)
    if large:
        half = math.pi - half
    return [arc_through(p0, p1, 2 * half if positive else -2 * half)]


def _bezier(ctrl, tol: float, label: str) -> list:
    try:
        return cubic_to_primitives(ctrl, tol)
    except InvalidShapeError as err:
        raise OutlineFileError(f"{label}: {err}") from None


def _reflect(p, about):
    return (2 * about[0] - p[0], 2 * about[1] - p[1])


def _path_chains(d: str, label: str, tol: float) -> list[_Chain]:
    """The subpaths of a path's ``d`` (user units), each a chain; ``tol`` bounds Bezier fits."""
    scan, chains, prims = _PathScanner(d, label), [], []
    cur = start = (0.0, 0.0)
    last, ctrl = "", cur  # previous command and its last control point (for S and T)

    def point() -> tuple[float, float]:  # the next x, y (relative to cur for a lower-case command)
        x, y = scan.number(), scan.number()
        return (cur[0] + x, cur[1] + y) if rel else (x, y)

    def finish(closed: bool) -> None:
        if prims:
            chains.append(_Chain(list(prims), f"{label} subpath {len(chains) + 1}", closed))
        prims.clear()

    cmd, rel = scan.command(), False
    if cmd is not None and cmd not in "Mm":
        scan.fail("M at the start")
    while cmd is not None:
        rel, op = cmd.islower(), cmd.upper()
        if op == "Z":
            if cur != start:
                prims.append(Line(cur, start))
            finish(True)
            cur, last, cmd = start, "Z", scan.command()
            continue
        first = True
        while first or scan.has_number():
            new: list = []
            if op == "M":  # the first pair moves; the pairs after it draw lines
                finish(False)
                cur = start = point()
                op, first, last = "L", False, "M"
                continue
            if op == "L":
                p = point()
                new = [Line(cur, p)] if p != cur else []
            elif op in "HV":
                v = scan.number() + ((cur[0] if op == "H" else cur[1]) if rel else 0.0)
                p = (v, cur[1]) if op == "H" else (cur[0], v)
                new = [Line(cur, p)] if p != cur else []
            elif op in "CS":
                c1 = point() if op == "C" else _reflect(ctrl, cur) if last in ("C", "S") else cur
                c2, p = point(), point()
                new, ctrl = _bezier((cur, c1, c2, p), tol, label), c2
            elif op in "QT":
                q = point() if op == "Q" else _reflect(ctrl, cur) if last in ("Q", "T") else cur
                p = point()
                c1 = (cur[0] + 2 / 3 * (q[0] - cur[0]), cur[1] + 2 / 3 * (q[1] - cur[1]))
                c2 = (p[0] + 2 / 3 * (q[0] - p[0]), p[1] + 2 / 3 * (q[1] - p[1]))
                new, ctrl = _bezier((cur, c1, c2, p), tol, label), q
            elif op == "A":
                rx, ry, _ = abs(scan.number()), abs(scan.number()), scan.number()
                large, positive = scan.flag(), scan.flag()
                p = point()
                new = _svg_arc(cur, p, rx, ry, large, positive, label) if p != cur else []
            prims.extend(new)
            cur, last, first = p, op, False
        cmd = scan.command()
    finish(False)
    if len(chains) == 1:
        chains[0].label = label
    return chains


def _svg_element_chains(el, tag: str, label: str, tol: float) -> list[_Chain]:
    """The chains of one drawing element, in its own user units."""
    def length(name: str, default: Optional[float] = None) -> float:
        return _length(el, name, label, default)

    if tag == "path":
        return _path_chains(el.get("d", ""), label, tol)
    if tag == "line":
        p0, p1 = (length("x1", 0.0), length("y1", 0.0)), (length("x2", 0.0), length("y2", 0.0))
        return [_Chain([Line(p0, p1)], label)] if p0 != p1 else []
    if tag in ("polyline", "polygon"):
        v = _numbers(el.get("points"), label)
        points = [(v[i], v[i + 1]) for i in range(0, len(v) - 1, 2)]
        return [_bulge_chain([(x, y, 0.0) for x, y in points], tag == "polygon", _IDENTITY, label)]
    if tag in ("circle", "ellipse"):
        rx = length("r") if tag == "circle" else length("rx")
        ry = rx if tag == "circle" else length("ry")
        if not rx > 0 or not math.isclose(rx, ry, rel_tol=1e-9):
            raise OutlineFileError(f"{label}: radius {rx:g}" + (f" x {ry:g}" if ry != rx else "")
                                   + " is not that of a circle")
        return [_Chain(list(circle_loop((length("cx", 0.0), length("cy", 0.0)), rx)), label, True)]
    x, y, w, h = length("x", 0.0), length("y", 0.0), length("width"), length("height")
    if not (w > 0 and h > 0):
        raise OutlineFileError(f"{label}: width {w:g} and height {h:g} must be positive")
    rx, ry = el.get("rx"), el.get("ry")
    rx = min(length("rx") if rx is not None else length("ry", 0.0), 0.5 * w)
    ry = min(length("ry") if ry is not None else rx, 0.5 * h)
    if not math.isclose(rx, ry, rel_tol=1e-9):
        raise OutlineFileError(f"{label}: elliptical corners (rx = {rx:g}, ry = {ry:g}) are not supported")
    r, hp = rx, 0.5 * math.pi
    centres = [(x + w - r, y + r), (x + w - r, y + h - r), (x + r, y + h - r), (x + r, y + r)]
    prims = []
    for i, c in enumerate(centres):  # a quarter-circle corner from angle (i - 1) pi / 2, then a side
        a, nxt = (i - 1) * hp, centres[(i + 1) % 4]
        if r > 0:
            prims.append(Arc(c, r, a, hp))
        dx, dy = r * math.cos(a + hp), r * math.sin(a + hp)
        prims.append(Line((c[0] + dx, c[1] + dy), (nxt[0] + dx, nxt[1] + dy)))
    return [_Chain(prims, label, True)]


def _svg_scale(root, units: Optional[str]) -> tuple[float, str]:
    """Metres per user unit of the root, and the unit's name for messages."""
    if units is not None:
        return UNITS[units], units
    if root.get("viewBox") is None:
        return SVG_LENGTH_UNITS["px"], "px"
    box = _numbers(root.get("viewBox"), "<svg> viewBox")
    if len(box) != 4 or not (box[2] > 0 and box[3] > 0):
        raise OutlineFileError(f"<svg> viewBox={root.get('viewBox')!r} is not 'x y width height'")
    scales = []
    for name, size in (("width", box[2]), ("height", box[3])):
        text = root.get(name)
        if text is not None and not text.strip().endswith("%"):
            match = _LENGTH.match(text)
            unit = (match[2].lower() or "px") if match else None
            if unit not in SVG_LENGTH_UNITS:
                raise OutlineFileError(f"<svg> {name}={text!r} is not a length in px, in, cm, mm, pt or pc")
            scales.append(SVG_LENGTH_UNITS[unit] * (float(match[1]) / size))
    if len(scales) == 2 and not math.isclose(*scales, rel_tol=1e-6):
        raise OutlineFileError(f"<svg> width, height and viewBox scale x and y differently "
                               f"({scales[0]:.6g} and {scales[1]:.6g} m per user unit)")
    return (scales[0], "user units") if scales else (SVG_LENGTH_UNITS["px"], "px")


def _svg_walk(el, m: _Matrix, found: list) -> None:
    """Append (element, tag, label, transform to the root's user units) of every drawn shape
    element below ``el`` to ``found``, in document order."""
    for child in el:
        tag = child.tag.rsplit("}", 1)[-1] if isinstance(child.tag, str) else ""
        if tag in _SVG_NOT_DRAWN or not tag:
            continue
        label = f"<{tag} id={child.get('id')!r}>" if child.get("id") else f"<{tag}> (element {len(found) + 1})"
        mm = _compose(m, _transform(child.get("transform"), label)) if child.get("transform") else m
        if tag in _SVG_SHAPES:
            found.append((child, tag, label, mm))
        elif tag in ("g", "a", "switch"):
            _svg_walk(child, mm, found)
        elif tag in ("svg", "use", "image"):
            raise OutlineFileError(f"{label}: nested <svg>, <use> and <image> are not read; "
                                   "ungroup or convert them to paths")


def _read_svg(path: Path, units: Optional[str]) -> _Drawing:
    """The chains of an SVG file in its root's user units, and the map to metres (y flipped)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError, UnicodeError) as err:
        raise OutlineFileError(f"cannot read the SVG file: {type(err).__name__}: {err}") from None
    if root.tag.rsplit("}", 1)[-1] != "svg":
        raise OutlineFileError(f"not an SVG drawing: the root element is <{root.tag}>")
    k, unit = _svg_scale(root, units)
    found: list = []
    _svg_walk(root, _IDENTITY, found)
    chains = []
    for el, tag, label, m in found:
        scale = math.sqrt(abs(m[0] * m[3] - m[1] * m[2]))
        if not scale > 0:
            raise OutlineFileError(f"{label}: its transform collapses it to a line or point")
        for chain in _svg_element_chains(el, tag, label, BEZIER_TOLERANCE / (k * scale)):
            chains.append(_Chain([_map_primitive(p, m, label) for p in chain.prims], chain.label, chain.closed))
    return _Drawing(chains, (k, 0.0, 0.0, -k, 0.0, 0.0), unit)


# --- public API ----------------------------------------------------------------------


def _metres_per_unit(units: str) -> float:
    if units not in UNITS:
        raise InvalidParameterError(f"units must be one of {', '.join(UNITS)}, got {units!r}")
    return UNITS[units]


def load_outline(path: Union[str, Path], units: Optional[str] = None) -> Shape:
    """The Shape (metres, named after the file's stem) drawn in a ``.dxf`` or ``.svg`` file.

    DXF: LINE, ARC, CIRCLE, LWPOLYLINE and 2D POLYLINE (bulges are arcs), also
    inside INSERTed blocks, in model space; z is ignored, and an ARC whose end angle
    equals its start angle is a full circle. Units from the header's
    $INSUNITS (mm, cm, m, in; unitless or missing: millimetres). Curves that
    are not lines or circular arcs (SPLINE, ELLIPSE...) are refused; text,
    dimensions and hatches are ignored.

    SVG: ``<path>`` (M L H V A Z, C S Q T, absolute and relative), ``<line>``,
    ``<polyline>``, ``<polygon>``, ``<rect>`` and ``<circle>`` (and
    ``<ellipse>`` when round), with their ``transform`` attributes (those
    that keep circles round). Beziers become circular arcs (biarcs) within
    ``BEZIER_TOLERANCE``, so a concave bay stays concave arcs; an elliptical
    arc (rx != ry) is refused. A user unit is ``width / viewBox width`` (with
    its unit, px if none) when both are given, else one px (1/96 in). SVG's y
    axis points down: the reader flips it (y_m = -k y about the user-space
    origin) so the part is read in a right-handed x-y frame, as it looks.

    ``units`` ("mm", "cm", "m", "in") overrides the file's unit: one drawing
    (DXF) or user (SVG) unit is then that long.

    The drawing must hold the one part only: its largest loop is taken as the
    outside, so a border or title block drawn around the part would be.
    """
    if units is not None:
        _metres_per_unit(units)
    path = Path(path)
    ext = path.suffix.lower()
    try:
        if ext == ".dxf":
            drawing = _read_dxf(path, units)
        elif ext == ".svg":
            drawing = _read_svg(path, units)
        else:
            raise OutlineFileError(f"unknown outline file type {path.suffix!r}: expected .dxf or .svg")
        return _shape_from_drawing(drawing, path.stem)
    except (OutlineFileError, InvalidShapeError) as err:
        raise type(err)(f"{path}: {err}") from None


def _number(v: float) -> str:
    return repr(float(v))


def write_dxf(shape: Shape, path: Union[str, Path], units: str = "mm") -> None:
    """Write ``shape`` as LINE, ARC and CIRCLE entities, loop after loop (outside first), in ``units``.

    Full circles become CIRCLE entities (which start at angle 0 when read back);
    every other arc an ARC entity, counter-clockwise as DXF wants it.
    """
    import ezdxf

    k = _metres_per_unit(units)
    doc = ezdxf.new("R2010", units=_DXF_UNIT_CODES[units])
    msp = doc.modelspace()
    for loop in shape.loops:
        for prim in loop:
            if isinstance(prim, Line):
                msp.add_line((prim.start[0] / k, prim.start[1] / k), (prim.end[0] / k, prim.end[1] / k))
                continue
            center, radius = (prim.center[0] / k, prim.center[1] / k), prim.radius / k
            if _is_full_circle(prim):
                msp.add_circle(center, radius)
            else:
                a0 = prim.start_angle if prim.sweep > 0 else prim.start_angle + prim.sweep
                msp.add_arc(center, radius, math.degrees(a0), math.degrees(a0 + abs(prim.sweep)))
    try:
        doc.saveas(str(path))
    except OSError as err:
        raise OutlineFileError(f"{path}: cannot write: {err}") from None


def write_svg(shape: Shape, path: Union[str, Path], units: str = "mm") -> None:
    """Write ``shape`` as one ``<path>`` (M, L, A, Z) per loop, or a ``<circle>`` for a full
    circle, outside first; one user unit is one ``units``, y pointing down as SVG wants
    (the reader flips it back), width and height set so that viewers show true size."""
    k = _metres_per_unit(units)
    x0, y0, x1, y1 = shape.bounds()
    pad = 0.05 * max(x1 - x0, y1 - y0)
    box = ((x0 - pad) / k, -(y1 + pad) / k, (x1 - x0 + 2 * pad) / k, (y1 - y0 + 2 * pad) / k)
    size_unit, per = (units, 1.0) if units in SVG_LENGTH_UNITS else ("mm", k / 1e-3)
    elements = []
    for i, loop in enumerate(shape.loops):
        name = "outside" if i == 0 else f"hole-{i}"
        if len(loop) == 1 and _is_full_circle(loop[0]):
            c = loop[0]
            elements.append(f'<circle id="{name}" cx="{_number(c.center[0] / k)}" '
                            f'cy="{_number(-c.center[1] / k)}" r="{_number(c.radius / k)}"/>')
            continue
        d = [f"M {_number(loop[0].start[0] / k)} {_number(-loop[0].start[1] / k)}"]
        for prim in loop:
            end = f"{_number(prim.end[0] / k)} {_number(-prim.end[1] / k)}"
            if isinstance(prim, Line):
                d.append(f"L {end}")
            else:  # y flipped: a counter-clockwise arc has SVG's sweep flag 0
                r = _number(prim.radius / k)
                d.append(f"A {r} {r} 0 {int(abs(prim.sweep) > math.pi)} {int(prim.sweep < 0)} {end}")
        elements.append(f'<path id="{name}" d="{" ".join(d)} Z"/>')
    text = (f'<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{_number(box[2] * per)}{size_unit}" '
            f'height="{_number(box[3] * per)}{size_unit}" viewBox="{" ".join(_number(v) for v in box)}">\n'
            f'<title>{escape(shape.name)}</title>\n'
            f'<g fill="none" stroke="black" stroke-width="{_number(pad / k / 20)}">\n'
            + "\n".join(elements) + "\n</g>\n</svg>\n")
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as err:
        raise OutlineFileError(f"{path}: cannot write: {err}") from None
