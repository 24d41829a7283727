"""DXF outline drawings, and the drawing model the DXF and SVG readers share.

A reader turns a drawing into a :class:`Drawing`: *chains* of exact
:class:`~drakegrasp.geometry.shapes.Line` and :class:`~drakegrasp.geometry.shapes.Arc`
primitives in the drawing's own coordinates, with the affine map to metres;
:mod:`drakegrasp.geometry.outline_files` joins the chains into loops and makes
the Shape. This module holds that model (chains, affine maps of primitives,
polylines with bulges, the units) and the DXF side: :func:`read_dxf` (LINE,
ARC, CIRCLE, LWPOLYLINE, 2D POLYLINE, INSERTed blocks) and :func:`write_dxf`.
The SVG side (:mod:`drakegrasp.geometry.outline_svg`) builds on the same model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence, Union

from drakegrasp.errors import InvalidParameterError, OutlineFileError
from drakegrasp.geometry.shapes import Arc, Line, Primitive, Shape, arc_through, circle_loop

#: Metres per drawing unit, by the names ``load_outline(units=...)`` and the writers accept.
UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}

#: DXF header $INSUNITS codes that are read: 0 (unitless) is taken as millimetres.
DXF_INSUNITS = {0: "mm", 1: "in", 4: "mm", 5: "cm", 6: "m"}


Matrix = tuple  # (a, b, c, d, e, f): x' = a x + c y + e, y' = b x + d y + f, as SVG's matrix()
IDENTITY: Matrix = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)


@dataclass
class Chain:
    """Consecutive primitives read from one entity (in drawing units), and its name."""

    prims: list
    label: str
    closed: bool = False


@dataclass
class Drawing:
    """What a reader found: chains in drawing units and the map to metres."""

    chains: list
    to_metres: Matrix
    unit: str


# --- primitives in drawing coordinates -------------------------------------------------


def fmt_point(p: Sequence[float]) -> str:
    return f"({p[0]:.9g}, {p[1]:.9g})"


def is_full_circle(prim) -> bool:
    return isinstance(prim, Arc) and abs(abs(prim.sweep) - 2 * math.pi) < 1e-12


def map_primitive(prim: Primitive, m: Matrix, label: str) -> Primitive:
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
    if is_full_circle(prim):
        return circle_loop(center, radius)[0]
    turn = math.atan2(b, a)
    if mirror:
        return Arc(center, radius, turn - prim.start_angle, -prim.sweep)
    return Arc(center, radius, turn + prim.start_angle, prim.sweep)


def compose(m: Matrix, n: Matrix) -> Matrix:
    """The map ``m`` after ``n``."""
    a, b, c, d, e, f = m
    p, q, r, s, t, u = n
    return (a * p + c * q, b * p + d * q, a * r + c * s, b * r + d * s, a * t + c * u + e, b * t + d * u + f)



def bulge_chain(points: Sequence[tuple], closed: bool, m: Matrix, label: str) -> Chain:
    """A polyline's (x, y, bulge) vertices as lines and arcs (bulge = tan(sweep / 4))."""
    prims = []
    n = len(points)
    for i in range(n if closed else n - 1):
        (x0, y0, bulge), (x1, y1, _) = points[i], points[(i + 1) % n]
        if (x0, y0) == (x1, y1):
            continue
        prim = Line((x0, y0), (x1, y1)) if bulge == 0 else arc_through((x0, y0), (x1, y1), 4 * math.atan(bulge))
        prims.append(map_primitive(prim, m, label))
    return Chain(prims, label, closed)


def metres_per_unit(units: str) -> float:
    if units not in UNITS:
        raise InvalidParameterError(f"units must be one of {', '.join(UNITS)}, got {units!r}")
    return UNITS[units]



def number_text(v: float) -> str:
    return repr(float(v))


# --- DXF -----------------------------------------------------------------------------

#: Deepest nesting of INSERTed blocks read.
MAX_BLOCK_DEPTH = 20
#: Most entities a drawing may hold once its INSERTed blocks are expanded (each INSERT counts as
#: its block's entities, nested ones included, times its copies: a MINSERT's rows x columns):
#: counted before any block is expanded, so that a few kilobytes of nested INSERTs (fan-out 10 at
#: depth 9: 1e9 lines) or one MINSERT of 1e5 x 1e5 copies are refused at once. A part's drawing
#: holds hundreds.
MAX_DXF_ENTITIES = 100_000
#: DXF curves that are not lines or circular arcs: refused (other entities, text,
#: dimensions, hatches, points, are not outline and are ignored).
DXF_REFUSED = {"SPLINE", "ELLIPSE", "HELIX", "MLINE", "XLINE", "RAY", "3DSOLID", "REGION", "BODY"}
DXF_UNIT_CODES = {"in": 1, "mm": 4, "cm": 5, "m": 6}


def _dxf_label(entity, parent: Optional[str]) -> str:
    handle = entity.dxf.get("handle")
    name = f"{entity.dxftype()} #{handle}" if handle else entity.dxftype()
    return f"{name} in {parent}" if parent else name


def _ocs_matrix(entity, label: str) -> Matrix:
    """The entity's object coordinate system on the x-y plane: as is, or mirrored in x."""
    ex, ey, ez = entity.dxf.get("extrusion", (0.0, 0.0, 1.0))
    if abs(ex) > 1e-9 or abs(ey) > 1e-9 or ez == 0:
        raise OutlineFileError(f"{label} is not drawn in the x-y plane (extrusion ({ex:g}, {ey:g}, {ez:g}))")
    return IDENTITY if ez > 0 else (-1.0, 0.0, 0.0, 1.0, 0.0, 0.0)


def _dxf_chains(entities, parent: Optional[str], chains: list, depth: int = 0) -> None:
    if depth > MAX_BLOCK_DEPTH:
        raise OutlineFileError(f"{parent}: blocks nest more than {MAX_BLOCK_DEPTH} deep")
    for e in entities:
        kind, label = e.dxftype(), _dxf_label(e, parent)
        if kind == "LINE":
            s, t = e.dxf.start, e.dxf.end
            chains.append(Chain([Line((s.x, s.y), (t.x, t.y))], label))
        elif kind in ("ARC", "CIRCLE"):
            c, r = e.dxf.center, e.dxf.radius
            if not (r > 0 and math.isfinite(r)):
                raise OutlineFileError(f"{label} has radius {r!r}")
            sweep_deg = 360.0 if kind == "CIRCLE" else (e.dxf.end_angle - e.dxf.start_angle) % 360.0
            start = 0.0 if kind == "CIRCLE" else math.radians(e.dxf.start_angle)
            arc = Arc((c.x, c.y), r, start, math.radians(sweep_deg or 360.0))
            arc = map_primitive(arc, _ocs_matrix(e, label), label)
            chains.append(Chain([arc], label, is_full_circle(arc)))
        elif kind == "LWPOLYLINE":
            points = [(float(x), float(y), float(b)) for x, y, b in e.get_points("xyb")]
            chains.append(bulge_chain(points, e.closed, _ocs_matrix(e, label), label))
        elif kind == "POLYLINE":
            if not e.is_2d_polyline:
                raise OutlineFileError(f"{label} is a 3D polyline or mesh, not a 2D outline")
            points = [(v.dxf.location.x, v.dxf.location.y, v.dxf.get("bulge", 0.0)) for v in e.vertices]
            chains.append(bulge_chain(points, e.is_closed, _ocs_matrix(e, label), label))
        elif kind == "INSERT":
            copies = e.multi_insert() if e.mcount > 1 else (e,)  # a MINSERT: its grid of copies
            for copy in copies:
                _dxf_chains(copy.virtual_entities(), label, chains, depth + 1)
        elif kind in DXF_REFUSED:
            raise OutlineFileError(f"{label}: a {kind} is not made of lines and circular arcs; "
                                   "convert it to arcs (or a polyline) in the CAD program")


def _expanded_count(doc) -> int:
    """Entities of the model space with every INSERT replaced by its block's (nested ones too),
    counted per block once; more than ``MAX_DXF_ENTITIES`` (or blocks nested deeper than
    ``MAX_BLOCK_DEPTH``) is an error naming the block."""
    sizes: dict = {}

    def size(entities, where: str, depth: int) -> int:
        if depth > MAX_BLOCK_DEPTH:
            raise OutlineFileError(f"{where}: blocks nest more than {MAX_BLOCK_DEPTH} deep")
        total = 0
        for e in entities:
            total += 1
            if e.dxftype() == "INSERT":
                name = e.dxf.get("name")
                if name not in sizes:
                    block = doc.blocks.get(name)
                    sizes[name] = 0 if block is None else size(block, f"block {name!r}", depth + 1)
                total += max(int(e.mcount), 1) * (sizes[name] + 1) - 1
            if total > MAX_DXF_ENTITIES:
                raise OutlineFileError(f"{where} expands to more than {MAX_DXF_ENTITIES} entities through its "
                                       "INSERTed blocks (at most that many are read)")
        return total

    return size(doc.modelspace(), "the drawing", 0)


def read_dxf(path: Path, units: Optional[str]) -> Drawing:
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
        _expanded_count(doc)
        _dxf_chains(doc.modelspace(), None, chains)
    except ezdxf.DXFError as err:
        raise OutlineFileError(f"broken DXF entity: {err}") from None
    k = UNITS[units]
    return Drawing(chains, (k, 0.0, 0.0, k, 0.0, 0.0), units)



def write_dxf(shape: Shape, path: Union[str, Path], units: str = "mm") -> None:
    """Write ``shape`` as LINE, ARC and CIRCLE entities, loop after loop (outside first), in ``units``.

    Full circles become CIRCLE entities (which start at angle 0 when read back);
    every other arc an ARC entity, counter-clockwise as DXF wants it.
    """
    import ezdxf

    k = metres_per_unit(units)
    doc = ezdxf.new("R2010", units=DXF_UNIT_CODES[units])
    msp = doc.modelspace()
    for loop in shape.loops:
        for prim in loop:
            if isinstance(prim, Line):
                msp.add_line((prim.start[0] / k, prim.start[1] / k), (prim.end[0] / k, prim.end[1] / k))
                continue
            center, radius = (prim.center[0] / k, prim.center[1] / k), prim.radius / k
            if is_full_circle(prim):
                msp.add_circle(center, radius)
            else:
                a0 = prim.start_angle if prim.sweep > 0 else prim.start_angle + prim.sweep
                msp.add_arc(center, radius, math.degrees(a0), math.degrees(a0 + abs(prim.sweep)))
    try:
        doc.saveas(str(path))
    except OSError as err:
        raise OutlineFileError(f"{path}: cannot write: {err}") from None
