"""Outline files (DXF, SVG): written and read back, drawn by hand, and broken.

A shape read from a file keeps its exact lines and arcs, so it plans like the
analytic shape: same counts, same best grasp (1e-9).
"""

import math

import ezdxf
import numpy as np
import pytest
import shapely

from drakegrasp.catalog import example_names, get_example
from drakegrasp.config import PlannerParams
from drakegrasp.errors import InvalidParameterError, InvalidShapeError, OutlineFileError
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.geometry.outline_files import BEZIER_TOLERANCE, load_outline, write_dxf, write_svg
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop
from drakegrasp.planning import plan

MM, IN = 1e-3, 0.0254
WRITERS = {"dxf": write_dxf, "svg": write_svg}


def _params(ex) -> PlannerParams:
    return PlannerParams(finger_radius=ex.finger_radius, path_displacement=ex.path_displacement,
                         n_fingers=ex.n_fingers)


def _plan(shape, spacing=1 * MM, params=None):
    return plan(edge_model_from_shape(shape, spacing),
                params or PlannerParams(finger_radius=1.5 * MM, path_displacement=1 * MM))


def assert_same_plan(got, ref, counts=True):
    assert got.n_potential == ref.n_potential
    if counts:
        assert got.n_immobilizing == ref.n_immobilizing
    assert (got.best is None) == (ref.best is None)
    if ref.best is None:
        return
    for key in ("quality", "lambda_mean", "area"):
        assert getattr(got.best, key) == pytest.approx(getattr(ref.best, key), rel=1e-9, abs=0), key
    a = np.array([f.contact for f in got.best.fingers])
    b = np.array([f.contact for f in ref.best.fingers])
    assert len(a) == len(b)
    gap = np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1))
    assert gap.min(axis=0).max() < 1e-9 and gap.min(axis=1).max() < 1e-9, (a, b)


def assert_same_primitives(got, ref, tol=1e-12):
    assert type(got) is type(ref), (got, ref)
    if isinstance(ref, Line):
        assert math.dist(got.start, ref.start) < tol and math.dist(got.end, ref.end) < tol, (got, ref)
    else:
        assert math.dist(got.center, ref.center) < tol and abs(got.radius - ref.radius) < tol, (got, ref)
        assert abs(math.remainder(got.start_angle - ref.start_angle, 2 * math.pi)) < tol, (got, ref)
        assert abs(got.sweep - ref.sweep) < tol, (got, ref)


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory):
    """(example, shape read back, its plan, the analytic plan) by (name, format), computed once."""
    folder, cache, reference = tmp_path_factory.mktemp("outlines"), {}, {}

    def get(name, fmt):
        if (name, fmt) not in cache:
            ex = get_example(name)
            if name not in reference:
                reference[name] = _plan(ex.shape, ex.spacing, _params(ex))
            path = folder / f"{name}.{fmt}"
            WRITERS[fmt](ex.shape, path)
            shape = load_outline(path)
            cache[name, fmt] = (ex, shape, _plan(shape, ex.spacing, _params(ex)), reference[name])
        return cache[name, fmt]
    return get


CASES = [(name, fmt) for name in example_names() for fmt in WRITERS]


@pytest.mark.parametrize("name, fmt", CASES)
def test_written_outline_reads_back_the_same_primitives(round_trip, name, fmt):
    ex, shape, _, _ = round_trip(name, fmt)
    assert shape.name == name
    assert len(shape.loops) == len(ex.shape.loops)
    for got, ref in zip(shape.loops, ex.shape.loops):
        assert len(got) == len(ref)
        for a, b in zip(got, ref):
            assert_same_primitives(a, b)


@pytest.mark.parametrize("name, fmt", CASES)
def test_written_outline_plans_like_the_analytic_shape(round_trip, name, fmt):
    _, _, got, ref = round_trip(name, fmt)
    assert_same_plan(got, ref, counts=False)


@pytest.mark.parametrize("name, fmt", CASES)
def test_written_outline_finds_as_many_immobilizing_grasps(round_trip, name, fmt):
    _, _, got, ref = round_trip(name, fmt)
    assert got.n_immobilizing == ref.n_immobilizing


def test_units_of_the_writers(tmp_path):
    shape = get_example("square-1").shape
    for units, k in (("mm", 1e-3), ("m", 1.0), ("in", IN)):
        for fmt, writer in WRITERS.items():
            writer(shape, tmp_path / f"s.{fmt}", units=units)
            assert load_outline(tmp_path / f"s.{fmt}").bounds() == pytest.approx(shape.bounds(), abs=1e-12)
            big = load_outline(tmp_path / f"s.{fmt}", units="m")
            assert big.bounds() == pytest.approx(np.array(shape.bounds()) / k, rel=1e-12)
    with pytest.raises(InvalidParameterError, match="'ft'"):
        write_dxf(shape, tmp_path / "s.dxf", units="ft")


# --- a DXF drawn by hand --------------------------------------------------------------

def _notched_plate_in_metres() -> Shape:
    """4 x 2 in plate, a half-circle notch (r 0.5 in) in the bottom side, a hole r 0.3 in."""
    outside = (Line((0, 0), (1.5 * IN, 0)), Arc((2 * IN, 0), 0.5 * IN, math.pi, -math.pi),
               Line((2.5 * IN, 0), (4 * IN, 0)), Line((4 * IN, 0), (4 * IN, 2 * IN)),
               Line((4 * IN, 2 * IN), (0, 2 * IN)), Line((0, 2 * IN), (0, 0)))
    return Shape("plate", outside, (circle_loop((3.2 * IN, 1.2 * IN), 0.3 * IN),))


#: The plate's outline as LWPOLYLINE (x, y, bulge) vertices, in inches, counter-clockwise:
#: bulge -1 is a clockwise half circle, cutting the notch into the material.
PLATE_VERTICES = [(0, 0, 0), (1.5, 0, -1), (2.5, 0, 0), (4, 0, 0), (4, 2, 0), (0, 2, 0)]


def _reversed_vertices(vertices, start=0):
    """The same closed polyline listed the other way round, from vertex ``start``: each
    bulge belongs to the segment leaving its vertex, so it moves to the far end, negated."""
    n = len(vertices)
    out = [(vertices[i][0], vertices[i][1], -vertices[(i - 1) % n][2]) for i in range(n)][::-1]
    return out[start:] + out[:start]


def _hand_dxf(path, vertices, insunits=1):
    doc = ezdxf.new("R2010", units=insunits)
    msp = doc.modelspace()
    msp.add_lwpolyline(vertices, format="xyb", close=True)
    msp.add_circle((3.2, 1.2), 0.3)
    doc.saveas(path)
    return path


@pytest.fixture(scope="module")
def plate_plan():
    return _plan(_notched_plate_in_metres())


def test_hand_drawn_dxf_in_inches_plans_like_the_analytic_shape(tmp_path, plate_plan):
    shape = load_outline(_hand_dxf(tmp_path / "plate.dxf", PLATE_VERTICES))
    ref = _notched_plate_in_metres()
    assert shape.bounds() == pytest.approx((0, 0, 4 * IN, 2 * IN), abs=1e-12)
    for got, want in zip(shape.loops, ref.loops):
        for a, b in zip(got, want):
            assert_same_primitives(a, b)
    assert plate_plan.best is not None
    assert_same_plan(_plan(shape), plate_plan)
    assert load_outline(tmp_path / "plate.dxf", units="mm").bounds() == pytest.approx((0, 0, 4e-3, 2e-3))


@pytest.mark.parametrize("start", [0, 2, 5])
def test_a_reversed_loop_from_any_vertex_reads_as_the_same_part(tmp_path, plate_plan, start):
    shape = load_outline(_hand_dxf(tmp_path / "rev.dxf", _reversed_vertices(PLATE_VERTICES, start)))
    assert shape.polygon().exterior.is_ccw
    ref = _notched_plate_in_metres()
    arcs = [p for p in shape.outside if isinstance(p, Arc)]
    assert len(shape.outside) == 6 and len(arcs) == 1 and arcs[0].sweep < 0  # the notch: concave
    assert_same_primitives(arcs[0], ref.outside[1])
    assert_same_plan(_plan(shape), plate_plan)


def test_loose_entities_in_any_order_and_direction_chain_into_the_part(tmp_path, plate_plan):
    """LINE and ARC entities in mm, shuffled, some reversed, one with a 1e-9 mm gap; a CIRCLE hole."""
    doc = ezdxf.new("R2010", units=4)
    msp = doc.modelspace()
    i = 25.4
    msp.add_line((4 * i, 2 * i), (4 * i, 0))                    # reversed
    msp.add_arc((2 * i, 0), 0.5 * i, 0, 180)                    # the notch (ARC is counter-clockwise)
    msp.add_line((0, 0), (1.5 * i, 0))
    msp.add_line((0, 2 * i), (4 * i, 2 * i + 1e-9))             # reversed, with a gap
    msp.add_circle((3.2 * i, 1.2 * i), 0.3 * i)
    msp.add_line((4 * i, 0), (2.5 * i, 0))                      # reversed
    msp.add_line((0, 2 * i), (0, 0))
    doc.saveas(tmp_path / "loose.dxf")
    shape = load_outline(tmp_path / "loose.dxf")
    assert len(shape.outside) == 6 and len(shape.holes) == 1
    assert_same_plan(_plan(shape), plate_plan)


def test_blocks_2d_polylines_and_mirrored_arcs(tmp_path):
    """A POLYLINE outline, holes from an INSERTed block (one rotated and scaled), and a notch
    drawn as an ARC whose extrusion is -z (its object x axis is the world's -x)."""
    doc = ezdxf.new("R2010", units=4)
    msp = doc.modelspace()
    doc.blocks.new("HOLE").add_circle((0, 0), 3)
    msp.add_polyline2d([(0, 0), (40, 0), (40, 30), (24, 30)], format="xy")
    msp.add_arc((-20, 30), 4, 180, 360, dxfattribs={"extrusion": (0, 0, -1)})  # world centre (20, 30)
    msp.add_polyline2d([(16, 30), (0, 30), (0, 0)], format="xy")
    msp.add_blockref("HOLE", (10, 10))
    msp.add_blockref("HOLE", (30, 12), dxfattribs={"rotation": 30, "xscale": 2, "yscale": 2})
    doc.saveas(tmp_path / "blocks.dxf")
    shape = load_outline(tmp_path / "blocks.dxf")
    (notch,) = [p for p in shape.outside if isinstance(p, Arc)]
    assert notch.center == pytest.approx((20 * MM, 30 * MM)) and notch.sweep == pytest.approx(-math.pi)
    holes = sorted((h[0].center, h[0].radius) for h in shape.holes)
    assert [(*c, r) for c, r in holes] == [pytest.approx((10 * MM, 10 * MM, 3 * MM)),
                                           pytest.approx((30 * MM, 12 * MM, 6 * MM))]


def test_a_minsert_gives_each_of_its_copies(tmp_path):
    """A MINSERT (an INSERT of rows x columns) is its grid of copies, not one copy."""
    doc = ezdxf.new("R2010", units=4)
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (60, 0), (60, 30), (0, 30)], close=True)
    doc.blocks.new("HOLE").add_circle((0, 0), 3)
    grid = msp.add_blockref("HOLE", (10, 10))
    grid.dxf.column_count, grid.dxf.row_count, grid.dxf.column_spacing, grid.dxf.row_spacing = 3, 2, 20, 10
    doc.saveas(tmp_path / "grid.dxf")
    shape = load_outline(tmp_path / "grid.dxf")
    centres = sorted(tuple(round(v / MM, 6) for v in h[0].center) for h in shape.holes)
    assert centres == [(x, y) for x in (10, 30, 50) for y in (10, 20)]


# --- an SVG written by hand -----------------------------------------------------------

#: 100 x 50 mm drawing of 200 x 100 user units: 0.5 mm per user unit. The outline, in
#: user units with y down: bottom side (10, 90) -> (190, 90), up the right side, a rounded
#: top-right corner (A, r 30), the top side leftwards with a cubic Bezier bay dipping into
#: the part between x = 130 and 90, back to (10, 10), closed down the left side; a hole.
HAND_SVG = """<?xml version="1.0"?>
<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="50mm" viewBox="0 0 200 100">
  <!-- a comment -->
  <path id="outline" d="M 10 90 h 180 v -50 a 30 30 0 0 0 -30 -30 h -30 c 0 30 -40 30 -40 0 H 10 z"/>
  <circle id="hole" cx="40" cy="60" r="10"/>
</svg>
"""
BAY = np.array([(130, 10), (130, 40), (90, 40), (90, 10)], float)  # user units


def _user_to_metres(points):
    return np.stack([points[:, 0] * 0.5 * MM, -points[:, 1] * 0.5 * MM], axis=1)


def _bezier(ctrl, n):
    t = np.linspace(0, 1, n)[:, None]
    u = 1 - t
    return u ** 3 * ctrl[0] + 3 * u * u * t * ctrl[1] + 3 * u * t * t * ctrl[2] + t ** 3 * ctrl[3]


def _primitive_points(prims, n=200):
    return np.vstack([p.point_at(np.linspace(0, p.length, n))[0] for p in prims])


def test_hand_drawn_svg_units_and_y_flip(tmp_path):
    (tmp_path / "drawing.svg").write_text(HAND_SVG)
    shape = load_outline(tmp_path / "drawing.svg")
    assert shape.name == "drawing"
    # 200 user units are 100 mm; y flipped about the user origin: y_m = -0.5 mm * y_user
    assert shape.bounds() == pytest.approx((5 * MM, -45 * MM, 95 * MM, -5 * MM), abs=1e-12)
    assert shape.polygon().exterior.is_ccw
    corner = [p for p in shape.outside if isinstance(p, Arc) and p.sweep > 0]
    assert len(corner) == 1  # the rounded corner is the one convex arc, at the top right
    assert corner[0].center == pytest.approx((80 * MM, -20 * MM), abs=1e-15)
    assert corner[0].radius == pytest.approx(15 * MM) and corner[0].sweep == pytest.approx(math.pi / 2)
    (hole,) = shape.holes
    assert hole[0].center == pytest.approx((20 * MM, -30 * MM)) and hole[0].radius == pytest.approx(5 * MM)
    bottom = shape.outside[0]  # the path's first side, from (10, 90) to (190, 90) user units
    assert isinstance(bottom, Line)
    assert bottom.start + bottom.end == pytest.approx((5 * MM, -45 * MM, 95 * MM, -45 * MM), abs=1e-15)


def test_a_bezier_bay_becomes_concave_arcs_within_the_tolerance(tmp_path):
    (tmp_path / "drawing.svg").write_text(HAND_SVG)
    shape = load_outline(tmp_path / "drawing.svg")
    bay = [p for p in shape.outside if isinstance(p, Arc) and p.sweep < 0]
    assert 2 <= len(bay) <= 16
    assert len(shape.outside) == 5 + 1 + len(bay)  # 5 sides (the top cut by the bay), the corner, the bay
    assert bay[0].start == pytest.approx((65 * MM, -5 * MM))
    assert bay[-1].end == pytest.approx((45 * MM, -5 * MM))
    for a, b in zip(bay, bay[1:]):  # tangent-continuous (G1)
        assert math.dist(a.end, b.start) < 1e-12
        ta, tb = a.point_at(np.array([a.length]))[1][0], b.point_at(np.array([0.0]))[1][0]
        assert ta[0] * tb[1] - ta[1] * tb[0] == pytest.approx(0, abs=1e-9) and ta @ tb > 0
    curve = _user_to_metres(_bezier(BAY, 2001))
    fit = shapely.LineString(_primitive_points(bay))
    curve_line = shapely.LineString(curve)
    to_fit = shapely.distance(shapely.points(curve[::10]), fit)
    to_curve = shapely.distance(shapely.points(_primitive_points(bay, 50)), curve_line)
    assert max(to_fit.max(), to_curve.max()) <= BEZIER_TOLERANCE * (1 + 1e-3)
    model = edge_model_from_shape(shape, 1 * MM)
    assert model.n_concave >= 2  # bay arcs with points, and the hole
    assert _plan(shape).n_potential > 0


def test_quadratic_and_smooth_beziers_and_transforms(tmp_path):
    """Q/T and S curves; a group transform (translate, scale, a mirror) on a polygon and a circle."""
    (tmp_path / "curves.svg").write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100" width="100mm" height="100mm">'
        '<path d="M0,0 L100,0 L100,50 Q75,80 50,50 T0,50 Z"/>'
        '<path d="m 20 10 c 0 -5.523 4.477 -10 10 -10 s 10 4.477 10 10 s -4.477 10 -10 10 S 20 15.523 20 10 z"'
        ' transform="translate(0 10)"/>'
        '<g transform="translate(60 10) scale(2, -2)"><polygon points="0,0 5,0 5,-5"/></g></svg>')
    shape = load_outline(tmp_path / "curves.svg")
    assert len(shape.holes) == 2
    wave = [p for p in shape.outside if isinstance(p, Arc)]  # the bottom side: Q then T
    assert 2 <= len(wave) <= 24 and len(shape.outside) == 3 + len(wave)
    curve = np.vstack([_bezier(np.array(c, float), 500) for c in (
        [(100, 50), (100 - 50 / 3, 70), (50 + 50 / 3, 70), (50, 50)],
        [(50, 50), (50 - 50 / 3, 30), (50 / 3, 30), (0, 50)])])
    dist = shapely.distance(shapely.points(_user_to_metres(curve) * 2),
                            shapely.LineString(_primitive_points(wave)))
    assert dist.max() <= BEZIER_TOLERANCE * (1 + 1e-3)  # 1 mm per user unit: twice 0.5 mm
    circle = next(h for h in shape.holes if len(h) > 3)  # four cubic Beziers drawing a circle r 10
    assert all(isinstance(p, Arc) and p.sweep < 0 for p in circle) and len(circle) <= 8
    centre = np.array((30 * MM, -20 * MM))
    radii = [math.dist(pt, centre) for pt in _primitive_points(circle, 20)]
    assert max(abs(r - 10 * MM) for r in radii) < 10 * MM * 2.8e-4 + BEZIER_TOLERANCE  # 2.7e-4: cubic circle
    assert all(p.radius == pytest.approx(10 * MM, rel=0.01) for p in circle)
    triangle = next(h for h in shape.holes if len(h) == 3)
    corners = np.array(sorted(p.start for p in triangle))
    assert corners == pytest.approx(np.array([(60 * MM, -10 * MM), (70 * MM, -20 * MM), (70 * MM, -10 * MM)]))


def test_svg_without_viewbox_is_in_px(tmp_path):
    (tmp_path / "px.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="200" height="200">'
                                     '<rect x="0" y="0" width="96" height="48" rx="10"/></svg>')
    shape = load_outline(tmp_path / "px.svg")
    assert shape.bounds() == pytest.approx((0, -0.5 * IN, IN, 0), abs=1e-12)
    assert sum(isinstance(p, Arc) for p in shape.outside) == 4
    assert load_outline(tmp_path / "px.svg", units="mm").bounds() == pytest.approx((0, -48 * MM, 96 * MM, 0))


# --- broken files ---------------------------------------------------------------------

def _dxf(path, build, units=4):
    doc = ezdxf.new("R2010", units=units)
    build(doc.modelspace())
    doc.saveas(path)


def _svg(path, body, attrs='width="100mm" height="100mm" viewBox="0 0 100 100"'):
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" {attrs}>{body}</svg>')


def _square(m):
    return m.add_lwpolyline([(0, 0), (100, 0), (100, 100), (0, 100)], close=True)


BAD = {
    "x.txt": (lambda p: p.write_text("x"), OutlineFileError, "unknown outline file type '.txt'"),
    "missing.dxf": (None, OutlineFileError, "cannot read the DXF file: FileNotFoundError"),
    "missing.svg": (None, OutlineFileError, "cannot read the SVG file: FileNotFoundError"),
    "garbage.dxf": (lambda p: p.write_text("hello\nworld\n"), OutlineFileError, "cannot read the DXF file"),
    "garbage.svg": (lambda p: p.write_text("<svg><path"), OutlineFileError,
                    "cannot read the SVG file: ParseError"),
    "html.svg": (lambda p: p.write_text("<html/>"), OutlineFileError, "the root element is <html>"),
    "empty.dxf": (lambda p: _dxf(p, lambda m: None), OutlineFileError, "holds no lines, arcs or circles"),
    "empty.svg": (lambda p: _svg(p, "<text>hi</text>"), OutlineFileError, "holds no lines, arcs or circles"),
    "open.dxf": (lambda p: _dxf(p, lambda m: [m.add_line((0, 0), (10, 0)), m.add_line((10, 0), (10, 10)),
                                               m.add_line((10, 10), (0, 10))]),
                 OutlineFileError, "not closed: LINE #2F starts at (0, 0) mm and no other entity continues it"),
    "open.svg": (lambda p: _svg(p, '<path id="rim" d="M 0 0 L 10 0 L 10 10"/>'),
                 OutlineFileError, "<path id='rim'> starts at (0, 0) user units"),
    "branch.dxf": (lambda p: _dxf(p, lambda m: [m.add_line((0, 0), (10, 0)), m.add_line((10, 0), (10, 10)),
                                                 m.add_line((10, 10), (0, 0)), m.add_line((10, 0), (20, 0))]),
                   OutlineFileError, "branches at (10, 0) mm: 3 entity ends meet there"),
    "spline.dxf": (lambda p: _dxf(p, lambda m: m.add_spline([(0, 0), (1, 1), (2, 0)])),
                   OutlineFileError, "SPLINE #2F: a SPLINE is not made of lines and circular arcs"),
    "feet.dxf": (lambda p: _dxf(p, lambda m: m.add_circle((0, 0), 1), units=2),
                 OutlineFileError, "$INSUNITS = 2 are not supported"),
    "ellipse-arc.svg": (lambda p: _svg(p, '<path id="bay" d="M 0 0 L 50 0 A 20 10 0 0 1 50 50 Z"/>'),
                        OutlineFileError, "<path id='bay'>: elliptical arc (rx = 20, ry = 10)"),
    "ellipse.svg": (lambda p: _svg(p, '<ellipse id="e" cx="50" cy="50" rx="20" ry="10"/>'),
                    OutlineFileError, "<ellipse id='e'>: radius 20 x 10 is not that of a circle"),
    "syntax.svg": (lambda p: _svg(p, '<path id="p" d="M 0 0 L 10 Q"/>'),
                   OutlineFileError, "<path id='p'>: expected a number at character 11"),
    "skew.svg": (lambda p: _svg(p, '<g transform="skewX(30)"><circle id="c" cx="50" cy="50" r="10"/></g>'),
                 OutlineFileError, "<circle id='c'>: an arc under the transform matrix(1, 0, 0.57735"),
    "stretched.svg": (lambda p: _svg(p, '<circle cx="5" cy="5" r="3"/>',
                                     'width="1in" height="2in" viewBox="0 0 9 9"'),
                      OutlineFileError, "scale x and y differently"),
    "use.svg": (lambda p: _svg(p, '<use href="#a"/>'), OutlineFileError,
                "<use> (element 1): nested <svg>, <use>"),
    "island.dxf": (lambda p: _dxf(p, lambda m: [_square(m), m.add_circle((50, 50), 30),
                                                 m.add_circle((50, 50), 10)]),
                   OutlineFileError, "CIRCLE #31 lies inside CIRCLE #30, itself a hole in LWPOLYLINE #2F: "
                                     "nesting deeper than one level"),
    "apart.dxf": (lambda p: _dxf(p, lambda m: [_square(m), m.add_circle((250, 50), 30)]),
                  InvalidShapeError, "hole 1 (CIRCLE #30) lies outside the outside loop (LWPOLYLINE #2F)"),
    "bowtie.dxf": (lambda p: _dxf(p, lambda m: m.add_lwpolyline([(0, 0), (100, 100), (100, 0), (0, 100)],
                                                                 close=True)),
                   InvalidShapeError, "outside loop (LWPOLYLINE #2F) intersects itself: "
                                      "self-intersection at (0.05, 0.05)"),
    "crossing.svg": (lambda p: _svg(p, '<rect width="50" height="50"/><circle id="h" cx="48" cy="25" r="5"/>'),
                     InvalidShapeError,
                     "hole 1 (<circle id='h'>) crosses the edge of the outside loop (<rect>"),
}


@pytest.mark.parametrize("filename", list(BAD))
def test_bad_files_raise_one_clear_error(tmp_path, filename):
    make, error, message = BAD[filename]
    path = tmp_path / filename
    if make is not None:
        make(path)
    with pytest.raises(error) as err:
        load_outline(path)
    assert type(err.value) is error
    assert str(err.value).startswith(f"{path}: ") and message in str(err.value), str(err.value)


def test_bad_units_argument(tmp_path):
    with pytest.raises(InvalidParameterError, match="units must be one of mm, cm, m, in, got 'ft'"):
        load_outline(tmp_path / "x.dxf", units="ft")
