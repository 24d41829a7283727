"""SVG outline drawings: :func:`read_svg` and :func:`write_svg`.

``<path>`` (M L H V A Z, C S Q T), ``<line>``, ``<polyline>``, ``<polygon>``,
``<rect>``, ``<circle>`` and round ``<ellipse>``, with the ``transform``
attributes that keep circles round, become chains of the drawing model of
:mod:`drakegrasp.geometry.outline_dxf` in the root's user units; Bezier
curves become circular arcs (biarcs) within ``BEZIER_TOLERANCE``. SVG's y axis
points down: the map to metres flips it (y_m = -k y). Every number must be
finite (``1e400`` in a transform is an error naming it, not an overflow), the
root's ``width`` and ``height`` positive (a negative one would mirror the
drawing), and a Bezier's control points within ``MAX_COORDINATE`` metres of
the origin, checked before the curve is fitted.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Optional, Union
from xml.sax.saxutils import escape

from drakegrasp.config import MAX_LENGTH
from drakegrasp.errors import InvalidShapeError, OutlineFileError
from drakegrasp.geometry.outline_dxf import (IDENTITY, UNITS, Chain, Drawing, Matrix, bulge_chain, compose,
                                             fmt_point, is_full_circle, map_primitive, metres_per_unit,
                                             number_text)
from drakegrasp.geometry.shapes import Arc, Line, Shape, arc_through, circle_loop, cubic_to_primitives

#: Largest distance (m, after units) between an SVG Bezier curve (C, S, Q, T)
#: and the circular arcs that replace it.
BEZIER_TOLERANCE = 1e-5

#: SVG arcs, dimensionless: an arc whose chord is within this fraction of its
#: diameter is read as an exact half circle (its centre, the chord's middle,
#: is otherwise ill-conditioned: rounding of the end points by 1e-16 moves it
#: by 1e-8 of the radius).
SVG_SEMICIRCLE_SNAP = 1e-12

#: Deepest nesting of groups (``<g>``, ``<a>``, ``<switch>``) read.
MAX_SVG_DEPTH = 100

#: Largest distance from the origin (m, after units and transforms) of a Bezier's control
#: point: the outline's own bound on coordinates, checked before the curve is fitted (whose
#: arithmetic would otherwise overflow).
MAX_COORDINATE = MAX_LENGTH

#: Metres per SVG/CSS length unit (a user unit without a viewBox is one px).
SVG_LENGTH_UNITS = {"px": 0.0254 / 96, "in": 0.0254, "cm": 1e-2, "mm": 1e-3, "pt": 0.0254 / 72,
                    "pc": 0.0254 / 6, "q": 0.25e-3}


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_LENGTH = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z%]*)\s*$")
_TRANSFORM = re.compile(r"\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)\s*,?\s*")
#: Elements whose content is not drawn where it stands.
_SVG_NOT_DRAWN = {"defs", "clipPath", "mask", "marker", "pattern", "symbol", "metadata", "title", "desc",
                  "style", "script", "text", "linearGradient", "radialGradient", "filter", "foreignObject"}
_SVG_SHAPES = {"path", "line", "polyline", "polygon", "rect", "circle", "ellipse"}


def _finite(token: str, label: str) -> float:
    """The number ``token`` reads as; one beyond a float's range (1e400) is an error naming it."""
    value = float(token)
    if not math.isfinite(value):
        shown = token if len(token) <= 40 else f"{token[:30]}... ({len(token)} characters)"
        raise OutlineFileError(f"{label}: the number {shown!r} is not a finite number (beyond a float's range)")
    return value


def _numbers(text: Optional[str], label: str) -> list[float]:
    text = text or ""
    if _NUMBER.sub(" ", text).replace(",", " ").strip():
        raise OutlineFileError(f"{label}: cannot read the numbers {text[:60]!r}")
    return [_finite(x, label) for x in _NUMBER.findall(text)]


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
        raise OutlineFileError(f"{label}: {name}={text[:60]!r} is not a length in px, in, cm, mm, pt or pc")
    return _finite(match[1], f"{label} {name}") * (SVG_LENGTH_UNITS[unit] / SVG_LENGTH_UNITS["px"] if unit else 1.0)


def _transform(text: str, label: str) -> Matrix:
    """An SVG ``transform`` attribute as one matrix."""
    m, pos, text = IDENTITY, 0, text.strip()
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
        m = compose(m, n)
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
        return _finite(match[0], self.label)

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
        raise OutlineFileError(f"{label}: elliptical arc (rx = {rx:g}, ry = {ry:g}) ending at {fmt_point(p1)} "
                               "is not supported: only circular arcs (rx = ry)")
    ratio = math.dist(p0, p1) / (2 * rx)
    half = 0.5 * math.pi if ratio >= 1 - SVG_SEMICIRCLE_SNAP else math.asin(ratio)
    if large:
        half = math.pi - half
    return [arc_through(p0, p1, 2 * half if positive else -2 * half)]


def _bezier(ctrl, tol: float, label: str, limit: float) -> list:
    """A Bezier's arcs within ``tol``; its control points within ``limit`` (user units) first."""
    far = max(max(abs(x), abs(y)) for x, y in ctrl)
    if not far <= limit:
        raise OutlineFileError(f"{label}: the Bezier curve ending at {fmt_point(ctrl[3])} has a control point at "
                               f"{far:.6g} user units, beyond {MAX_COORDINATE:g} m (wrong units? give --units)")
    try:
        return cubic_to_primitives(ctrl, tol)
    except InvalidShapeError as err:
        raise OutlineFileError(f"{label}: {err}") from None


def _reflect(p, about):
    return (2 * about[0] - p[0], 2 * about[1] - p[1])


def _path_chains(d: str, label: str, tol: float, limit: float) -> list[Chain]:
    """The subpaths of a path's ``d`` (user units), each a chain; ``tol`` bounds Bezier fits and
    ``limit`` their control points."""
    scan, chains, prims = _PathScanner(d, label), [], []
    cur = start = (0.0, 0.0)
    last, ctrl = "", cur  # previous command and its last control point (for S and T)

    def point() -> tuple[float, float]:  # the next x, y (relative to cur for a lower-case command)
        x, y = scan.number(), scan.number()
        return (cur[0] + x, cur[1] + y) if rel else (x, y)

    def finish(closed: bool) -> None:
        if prims:
            chains.append(Chain(list(prims), f"{label} subpath {len(chains) + 1}", closed))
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
                new, ctrl = _bezier((cur, c1, c2, p), tol, label, limit), c2
            elif op in "QT":
                q = point() if op == "Q" else _reflect(ctrl, cur) if last in ("Q", "T") else cur
                p = point()
                c1 = (cur[0] + 2 / 3 * (q[0] - cur[0]), cur[1] + 2 / 3 * (q[1] - cur[1]))
                c2 = (p[0] + 2 / 3 * (q[0] - p[0]), p[1] + 2 / 3 * (q[1] - p[1]))
                new, ctrl = _bezier((cur, c1, c2, p), tol, label, limit), q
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


def _svg_element_chains(el, tag: str, label: str, metres: float) -> list[Chain]:
    """The chains of one drawing element, in its own user units (``metres`` per user unit)."""
    def length(name: str, default: Optional[float] = None) -> float:
        return _length(el, name, label, default)

    if tag == "path":
        return _path_chains(el.get("d", ""), label, BEZIER_TOLERANCE / metres, MAX_COORDINATE / metres)
    if tag == "line":
        p0, p1 = (length("x1", 0.0), length("y1", 0.0)), (length("x2", 0.0), length("y2", 0.0))
        return [Chain([Line(p0, p1)], label)] if p0 != p1 else []
    if tag in ("polyline", "polygon"):
        v = _numbers(el.get("points"), label)
        points = [(v[i], v[i + 1]) for i in range(0, len(v) - 1, 2)]
        return [bulge_chain([(x, y, 0.0) for x, y in points], tag == "polygon", IDENTITY, label)]
    if tag in ("circle", "ellipse"):
        rx = length("r") if tag == "circle" else length("rx")
        ry = rx if tag == "circle" else length("ry")
        if not rx > 0 or not math.isclose(rx, ry, rel_tol=1e-9):
            raise OutlineFileError(f"{label}: radius {rx:g}" + (f" x {ry:g}" if ry != rx else "")
                                   + " is not that of a circle")
        return [Chain(list(circle_loop((length("cx", 0.0), length("cy", 0.0)), rx)), label, True)]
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
    return [Chain(prims, label, True)]


def _svg_scale(root, units: Optional[str]) -> tuple[float, str]:
    """Metres per user unit of the root, and the unit's name for messages."""
    if units is not None:
        return UNITS[units], units
    for name in ("width", "height"):  # without a viewBox they scale nothing, but a bad one is refused all the same
        text = root.get(name)
        if text is not None and not text.strip().endswith("%"):
            match = _LENGTH.match(text)
            if match is not None and not _finite(match[1], f"<svg> {name}") > 0:
                raise OutlineFileError(f"<svg> {name}={text!r} must be positive (a negative one would mirror "
                                       "the drawing)")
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
                raise OutlineFileError(f"<svg> {name}={text[:60]!r} is not a length in px, in, cm, mm, pt or pc")
            value = _finite(match[1], f"<svg> {name}")
            if not value > 0:
                raise OutlineFileError(f"<svg> {name}={text!r} must be positive (a negative one would mirror "
                                       "the drawing)")
            scales.append(SVG_LENGTH_UNITS[unit] * (value / size))
    if len(scales) == 2 and not math.isclose(*scales, rel_tol=1e-6):
        raise OutlineFileError(f"<svg> width, height and viewBox scale x and y differently "
                               f"({scales[0]:.6g} and {scales[1]:.6g} m per user unit)")
    return (scales[0], "user units") if scales else (SVG_LENGTH_UNITS["px"], "px")


def _svg_walk(el, m: Matrix, found: list, depth: int = 0) -> None:
    """Append (element, tag, label, transform to the root's user units) of every drawn shape
    element below ``el`` to ``found``, in document order (at most ``MAX_SVG_DEPTH`` groups deep)."""
    if depth > MAX_SVG_DEPTH:
        raise OutlineFileError(f"the drawing nests its groups more than {MAX_SVG_DEPTH} deep")
    for child in el:
        tag = child.tag.rsplit("}", 1)[-1] if isinstance(child.tag, str) else ""
        if tag in _SVG_NOT_DRAWN or not tag:
            continue
        label = f"<{tag} id={child.get('id')!r}>" if child.get("id") else f"<{tag}> (element {len(found) + 1})"
        mm = compose(m, _transform(child.get("transform"), label)) if child.get("transform") else m
        if tag in _SVG_SHAPES:
            found.append((child, tag, label, mm))
        elif tag in ("g", "a", "switch"):
            _svg_walk(child, mm, found, depth + 1)
        elif tag in ("svg", "use", "image"):
            raise OutlineFileError(f"{label}: nested <svg>, <use> and <image> are not read; "
                                   "ungroup or convert them to paths")


def read_svg(path: Path, units: Optional[str]) -> Drawing:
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
    _svg_walk(root, IDENTITY, found)
    chains = []
    for el, tag, label, m in found:
        scale = math.sqrt(abs(m[0] * m[3] - m[1] * m[2]))
        if not (scale > 0 and math.isfinite(scale) and k * scale > 0):
            raise OutlineFileError(f"{label}: its transform collapses it to a line or point, or scales it beyond "
                                   "a float's range")
        for chain in _svg_element_chains(el, tag, label, k * scale):
            chains.append(Chain([map_primitive(p, m, label) for p in chain.prims], chain.label, chain.closed))
    return Drawing(chains, (k, 0.0, 0.0, -k, 0.0, 0.0), unit)



def write_svg(shape: Shape, path: Union[str, Path], units: str = "mm") -> None:
    """Write ``shape`` as one ``<path>`` (M, L, A, Z) per loop, or a ``<circle>`` for a full
    circle, outside first; one user unit is one ``units``, y pointing down as SVG wants
    (the reader flips it back), width and height set so that viewers show true size."""
    k = metres_per_unit(units)
    x0, y0, x1, y1 = shape.bounds()
    pad = 0.05 * max(x1 - x0, y1 - y0)
    box = ((x0 - pad) / k, -(y1 + pad) / k, (x1 - x0 + 2 * pad) / k, (y1 - y0 + 2 * pad) / k)
    size_unit, per = (units, 1.0) if units in SVG_LENGTH_UNITS else ("mm", k / 1e-3)
    elements = []
    for i, loop in enumerate(shape.loops):
        name = "outside" if i == 0 else f"hole-{i}"
        if len(loop) == 1 and is_full_circle(loop[0]):
            c = loop[0]
            elements.append(f'<circle id="{name}" cx="{number_text(c.center[0] / k)}" '
                            f'cy="{number_text(-c.center[1] / k)}" r="{number_text(c.radius / k)}"/>')
            continue
        d = [f"M {number_text(loop[0].start[0] / k)} {number_text(-loop[0].start[1] / k)}"]
        for prim in loop:
            end = f"{number_text(prim.end[0] / k)} {number_text(-prim.end[1] / k)}"
            if isinstance(prim, Line):
                d.append(f"L {end}")
            else:  # y flipped: a counter-clockwise arc has SVG's sweep flag 0
                r = number_text(prim.radius / k)
                d.append(f"A {r} {r} 0 {int(abs(prim.sweep) > math.pi)} {int(prim.sweep < 0)} {end}")
        elements.append(f'<path id="{name}" d="{" ".join(d)} Z"/>')
    text = (f'<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{number_text(box[2] * per)}{size_unit}" '
            f'height="{number_text(box[3] * per)}{size_unit}" viewBox="{" ".join(number_text(v) for v in box)}">\n'
            f'<title>{escape(shape.name)}</title>\n'
            f'<g fill="none" stroke="black" stroke-width="{number_text(pad / k / 20)}">\n'
            + "\n".join(elements) + "\n</g>\n</svg>\n")
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as err:
        raise OutlineFileError(f"{path}: cannot write: {err}") from None
