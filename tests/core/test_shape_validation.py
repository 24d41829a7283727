"""Every Shape is validated at construction (drakegrasp.geometry.validate).

Before validation, the bow tie, the hole outside the part and the overlapping
holes planned silently, the hole crossing the outside edge even returned a
best grasp, and the self-intersecting pentagon raised AttributeError in the
planner: each of them is a test here.
"""

import math

import pytest

from drakegrasp.catalog import example_names, get_example
from drakegrasp.errors import DrakeGraspError, InvalidParameterError, InvalidShapeError
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop, polygon_loop
from drakegrasp.geometry.validate import CLEARANCE_FRACTION, CLOSURE_TOLERANCE, shape_size, validate_loops

MM = 1e-3
PLATE = polygon_loop([(0, 0), (40 * MM, 0), (40 * MM, 30 * MM), (0, 30 * MM)])


def test_every_built_in_shape_is_valid():
    for name in example_names():
        shape = get_example(name).shape
        validate_loops(shape.outside, shape.holes, name)
        assert shape.polygon().is_valid, name


def test_the_error_is_an_invalid_parameter_error():
    assert issubclass(InvalidShapeError, InvalidParameterError)
    assert issubclass(InvalidShapeError, DrakeGraspError)


@pytest.mark.parametrize("vertices, where", [
    ([(0, 0), (20, 20), (20, 0), (0, 20)], "(0.01, 0.01)"),           # bow tie: used to plan silently
    ([(0, 0), (30, 0), (30, 20), (10, -10), (0, 20)], "(0.0166666667, 0)"),  # used to raise AttributeError
    ([(0, 0), (10, 0), (5, 0), (5, 5)], ""),                             # a side doubling back on itself
])
def test_self_intersecting_loop(vertices, where):
    with pytest.raises(InvalidShapeError, match=r"'x': outside loop intersects itself") as err:
        Shape("x", polygon_loop([(x * MM, y * MM) for x, y in vertices]))
    assert where in str(err.value)


def test_self_intersecting_hole_is_named():
    bow = polygon_loop([(5 * MM, 5 * MM), (15 * MM, 15 * MM), (15 * MM, 5 * MM), (5 * MM, 15 * MM)])
    with pytest.raises(InvalidShapeError, match="hole 2 intersects itself"):
        Shape("x", PLATE, (circle_loop((30 * MM, 15 * MM), 3 * MM), bow))


@pytest.mark.parametrize("holes, message", [
    ([((60, 10), 5)], "hole 1 lies outside the outside loop (at (0.06, 0.01) m)"),  # planned silently
    ([((38, 15), 5)], "hole 1 crosses the edge of the outside loop near"),       # returned a best grasp
    ([((35, 15), 5)], "hole 1 touches the edge of the outside loop near (0.04, 0.015) m"),
    ([((20, 15), 40)], "hole 1 encloses the outside loop"),
    ([((10, 15), 5), ((30, 15), 5), ((15, 15), 5)], "hole 1 and hole 3 overlap near"),  # planned silently
    ([((15, 15), 5), ((25, 15), 5)], "hole 1 and hole 2 touch near (0.02, 0.015) m"),    # tangent circles
    ([((15, 15), 2), ((15, 15), 6)], "hole 1 lies inside hole 2"),
])
def test_bad_holes(holes, message):
    with pytest.raises(InvalidShapeError) as err:
        Shape("plate", PLATE, tuple(circle_loop((x * MM, y * MM), r * MM) for (x, y), r in holes))
    assert str(err.value).startswith("shape 'plate': ") and message in str(err.value), str(err.value)


def test_holes_just_apart_are_valid():
    size = shape_size([PLATE])
    gap = 3 * CLEARANCE_FRACTION * size
    r = 5 * MM
    Shape("ok", PLATE, (circle_loop((15 * MM, 15 * MM), r), circle_loop((25 * MM + gap, 15 * MM), r)))
    Shape("ok", PLATE, (circle_loop((35 * MM - gap, 15 * MM), r),))


@pytest.mark.parametrize("make, message", [
    (lambda: Shape("x", polygon_loop([(0, 0), (1, math.nan), (0, 1)])), "primitive 0 (Line): end y is nan"),
    (lambda: Shape("x", polygon_loop([(0, 0), (math.inf, 0), (0, 1)])), "primitive 0 (Line): end x is inf"),
    (lambda: Shape("x", PLATE, ((Arc((math.inf, 0.01), 1 * MM, 0.0, 2 * math.pi),),)),
     "hole 1, primitive 0 (Arc): centre x is inf"),
    (lambda: Shape("x", PLATE, ((Arc((0.01, 0.01), 1 * MM, math.nan, 2 * math.pi),),)),
     "hole 1, primitive 0 (Arc): start angle is nan"),
    (lambda: Arc((0, 0), math.inf, 0.0, 1.0), "radius must be positive and finite, got inf"),
    (lambda: Arc((0, 0), math.nan, 0.0, 1.0), "radius must be positive and finite, got nan"),
    (lambda: Arc((0, 0), 1.0, 0.0, math.nan), "sweep must be in"),
])
def test_non_finite_numbers(make, message):
    with pytest.raises(InvalidShapeError, match=message.replace("(", r"\(").replace(")", r"\)")):
        make()


def test_open_loop_names_the_gap():
    loop = (Line((0, 0), (10 * MM, 0)), Line((10 * MM, 0), (10 * MM, 10 * MM)),
            Line((10 * MM, 10 * MM), (0, 9 * MM)))
    with pytest.raises(InvalidShapeError, match=r"outside loop is not closed: primitive 2 ends at \(0, 0.009\) "
                                                r"but primitive 0 starts at \(0, 0\), 0.009 m apart"):
        Shape("open", loop)


def test_closure_tolerance_is_relative_to_the_size():
    for k in (1e-3, 1.0, 1e3):
        size = shape_size([PLATE]) * k
        for factor, ok in ((0.5, True), (2.0, False)):
            gap = factor * CLOSURE_TOLERANCE * size
            loop = tuple(p.scaled(k) for p in PLATE[:-1]) + (Line((0, 30 * MM * k), (0, gap)),)
            if ok:
                Shape("x", loop)
            else:
                with pytest.raises(InvalidShapeError, match="not closed"):
                    Shape("x", loop)


def test_zero_length_side_and_arc():
    with pytest.raises(InvalidShapeError,
                       match=r"primitive 1 \(Line from \(0.01, 0\) to \(0.01, 0\)\) has zero length"):
        Shape("x", polygon_loop([(0, 0), (10 * MM, 0), (10 * MM, 0), (0, 10 * MM)]))
    tiny = Arc((10 * MM, 5 * MM), 5 * MM, -math.pi / 2, 1e-14)
    loop = (Line((0, 0), tiny.start), tiny, Line(tiny.end, (10 * MM, 10 * MM)),
            Line((10 * MM, 10 * MM), (0, 0)))
    with pytest.raises(InvalidShapeError, match=r"primitive 1 \(Arc .*\) has zero length"):
        Shape("x", loop)


def test_empty_loop_and_zero_size():
    with pytest.raises(InvalidShapeError, match="outside loop has no sides"):
        Shape("x", ())
    with pytest.raises(InvalidShapeError, match="hole 1 has no sides"):
        Shape("x", PLATE, ((),))


def test_not_a_primitive():
    with pytest.raises(InvalidShapeError, match="primitive 1: tuple .* is not a Line or an Arc"):
        Shape("x", (Line((0, 0), (1, 0)), ((1, 0), (0, 1)), Line((0, 1), (0, 0))))


def test_loop_names_can_be_replaced():
    with pytest.raises(InvalidShapeError, match=r"'part': hole 1 \(CIRCLE #2A\) lies outside the outside loop"):
        validate_loops(PLATE, [circle_loop((1, 1), 0.1)], "part",
                       loop_names=["outside loop (LWPOLYLINE #1F)", "hole 1 (CIRCLE #2A)"])


def test_valid_shapes_still_orient_and_scale():
    clockwise = tuple(reversed([p.reversed() for p in PLATE]))
    shape = Shape("a", clockwise, (circle_loop((10 * MM, 10 * MM), 3 * MM),))
    assert shape.polygon().exterior.is_ccw and shape.holes[0][0].sweep < 0
    assert shape.scaled(1e-3).polygon().area == pytest.approx(1e-6 * shape.polygon().area)
