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
starts with the file's path; never an ezdxf or XML traceback, nor a warning.
The file must be a regular file of at most ``MAX_OUTLINE_BYTES`` (a pipe or a
device is refused before it is opened, so that nothing waits on it); numbers
that overflow or underflow the arithmetic (a coordinate of 1e300, a radius of
1e-320) are errors naming the entity.
"""

from __future__ import annotations

import math
import os
import stat
import warnings
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

from drakegrasp.config import MAX_LENGTH, MIN_LENGTH
from drakegrasp.errors import DrakeGraspError, InvalidShapeError, OutlineFileError
from drakegrasp.geometry import validate
from drakegrasp.geometry.outline_dxf import (DXF_INSUNITS, DXF_REFUSED, UNITS, Chain, Drawing, map_primitive,
                                             metres_per_unit, read_dxf, write_dxf, fmt_point, is_full_circle)
from drakegrasp.geometry.outline_svg import BEZIER_TOLERANCE, SVG_LENGTH_UNITS, read_svg, write_svg
from drakegrasp.geometry.shapes import Line, Primitive, Shape, arc_through

__all__ = ["load_outline", "write_dxf", "write_svg", "UNITS", "DXF_INSUNITS", "DXF_REFUSED", "CHAIN_TOLERANCE",
           "BEZIER_TOLERANCE", "SVG_LENGTH_UNITS"]

#: Largest coordinate (m, after the drawing's units; absolute value) of an outline: a drawing
#: beyond it is taken for one in the wrong units (its arithmetic would also overflow).
MAX_COORDINATE = MAX_LENGTH
#: Smallest radius of an arc or circle, and smallest size of the whole drawing (m, after the
#: drawing's units): below them the arithmetic underflows (a radius of 1e-320 has no chord).
MIN_FEATURE = MIN_LENGTH
#: Largest outline file read (bytes): a part's drawing is kilobytes; this bounds the parsing.
MAX_OUTLINE_BYTES = 64 * 2 ** 20

#: Chain tolerance, dimensionless (fraction of the drawing's size, the diagonal
#: of the box around all its entities): two entity ends this close are one
#: vertex, and an entity shorter than this is dropped (for a 300 mm drawing: 0.3 um).
CHAIN_TOLERANCE = 1e-6


def _reverse(prims: Sequence[Primitive]) -> list:
    return [p.reversed() for p in reversed(prims)]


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
        elif math.dist(a.end, b.start) > arc_gap and not is_full_circle(b):
            prims[j] = arc_through(a.end, b.end, b.sweep)
    return prims


def _chain_loops(chains: Sequence[Chain], unit: str) -> list[Chain]:
    """Closed loops (each a Chain) from the chains, joined end to end within the chain tolerance."""
    from scipy.spatial import cKDTree

    size = validate.shape_size([c.prims for c in chains])
    tol = CHAIN_TOLERANCE * size
    arc_gap = 0.25 * validate.CLOSURE_TOLERANCE * size
    kept = []
    for c in chains:
        prims = [p for p in c.prims if p.length > tol]
        if prims:
            kept.append(Chain(prims, c.label, c.closed))
    loops = [Chain(_close_gaps(c.prims, arc_gap), c.label, True) for c in kept if c.closed]
    open_chains = [c for c in kept if not c.closed]
    if not open_chains:
        return loops
    ends = np.array([[c.prims[0].start, c.prims[-1].end] for c in open_chains], float).reshape(-1, 2)
    partners: list[list[int]] = [[] for _ in ends]
    for i, j in cKDTree(ends).query_pairs(tol):
        partners[i].append(j)
        partners[j].append(i)
    for k, found in enumerate(partners):
        where = f"{fmt_point(ends[k])} {unit}"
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
        loops.append(Chain(_close_gaps(prims, arc_gap), label, True))
    return loops


def _polygon(prims: Sequence[Primitive]):
    """A coarse shapely polygon of a loop (arcs to 1e-4 of their radius), to compare loops; empty
    for a loop of fewer than three vertices (a side drawn there and back), which validation refuses."""
    import shapely

    vertices = np.concatenate([p.polyline(1e-4 * getattr(p, "radius", 1.0)) for p in prims])
    return shapely.Polygon(vertices) if len(vertices) >= 3 else shapely.Polygon()


def _check_coordinates(drawing: Drawing) -> None:
    """Every number of every entity finite, within ``MAX_COORDINATE`` once in metres, every radius
    and the drawing's size at least ``MIN_FEATURE``."""
    k = math.hypot(drawing.to_metres[0], drawing.to_metres[1])  # metres per drawing unit
    for chain in drawing.chains:
        for prim in chain.prims:
            values = (*prim.start, *prim.end) + ((*prim.center, prim.radius) if not isinstance(prim, Line) else ())
            worst = max(abs(v) for v in values)
            if not math.isfinite(worst):
                raise OutlineFileError(f"{chain.label}: a coordinate is {worst!r}, not a finite number")
            if worst * k > MAX_COORDINATE:
                metres = "" if drawing.unit == "m" else f" ({worst * k:.3g} m)"
                raise OutlineFileError(f"{chain.label}: coordinate {worst:.6g} {drawing.unit}{metres} is beyond "
                                       f"{MAX_COORDINATE:g} m (wrong units? give --units)")
            if not isinstance(prim, Line) and not prim.radius * k >= MIN_FEATURE:
                raise OutlineFileError(f"{chain.label}: radius {prim.radius:.6g} {drawing.unit} is below "
                                       f"{MIN_FEATURE:g} m")
    size = validate.shape_size([c.prims for c in drawing.chains]) * k
    if not size >= MIN_FEATURE:
        raise OutlineFileError(f"the drawing is {size:.3g} m across, below {MIN_FEATURE:g} m (wrong units?)")


def _check_file(path: Path) -> None:
    """``path`` is a regular, readable file of at most ``MAX_OUTLINE_BYTES``: looked at, not opened."""
    what = f"cannot read the {path.suffix[1:].upper()} file"
    try:
        info = os.stat(path)
    except OSError as err:
        raise OutlineFileError(f"{what}: {type(err).__name__}: {err.strerror or err}") from None
    if stat.S_ISDIR(info.st_mode):
        raise OutlineFileError(f"{what}: it is a folder")
    if not stat.S_ISREG(info.st_mode):
        raise OutlineFileError(f"{what}: it is not a regular file (a pipe, socket or device); save the drawing "
                               "to a file")
    if info.st_size > MAX_OUTLINE_BYTES:
        raise OutlineFileError(f"{what}: it has {info.st_size} bytes, more than the {MAX_OUTLINE_BYTES} an outline "
                               "may have")
    if not os.access(path, os.R_OK):
        raise OutlineFileError(f"{what}: permission denied")


def _shape_from_drawing(drawing: Drawing, name: str) -> Shape:
    """The Shape of a drawing: its loops in metres, the largest the outside, the others holes."""
    import shapely

    if not drawing.chains:
        raise OutlineFileError("the drawing holds no lines, arcs or circles")
    _check_coordinates(drawing)
    loops = _chain_loops(drawing.chains, drawing.unit)
    if not loops:
        raise OutlineFileError("the drawing holds no closed loop")
    metric = [[map_primitive(p, drawing.to_metres, loop.label) for p in loop.prims] for loop in loops]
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
        metres_per_unit(units)
    path = Path(path)
    ext = path.suffix.lower()
    try:
        if ext not in (".dxf", ".svg"):
            raise OutlineFileError(f"unknown outline file type {path.suffix!r}: expected .dxf or .svg")
        _check_file(path)
        with np.errstate(over="raise", divide="raise", invalid="raise"), warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            try:
                drawing = read_dxf(path, units) if ext == ".dxf" else read_svg(path, units)
                return _shape_from_drawing(drawing, path.stem)
            except (FloatingPointError, OverflowError, ZeroDivisionError, RuntimeWarning) as err:
                raise OutlineFileError(f"a number of the drawing is beyond what its arithmetic holds "
                                       f"({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''})") \
                    from None
            except ValueError as err:  # math's domain errors (an angle of 1e400 degrees...); ours are not
                if isinstance(err, DrakeGraspError):
                    raise
                raise OutlineFileError(f"a number of the drawing is out of range ({err})") from None
    except (OutlineFileError, InvalidShapeError) as err:
        raise type(err)(f"{path}: {err}") from None
