"""Analytic shapes and edge models against hand-computed figures (method.md section 1)."""

import math

import numpy as np
import pytest

from drakegrasp.geometry.edges import CONCAVE, NON_CONCAVE, edge_model_from_shape
from drakegrasp.errors import InvalidParameterError, UnknownExampleError
from drakegrasp.catalog import example_names, get_example
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop, points_on_primitive, polygon_loop

MM = 1e-3


@pytest.mark.parametrize("length_mm, expected", [(20.0, 19), (12.0, 11), (23.3, 22), (0.5, 0), (2.0, 1)])
def test_point_count_rule(length_mm, expected):
    s = points_on_primitive(Line((0, 0), (length_mm * MM, 0)), 1 * MM)
    assert len(s) == expected
    if expected:
        assert s[0] == pytest.approx(1 * MM)
        assert length_mm * MM - s[-1] >= 1 * MM - 1e-12  # nothing closer than s to the far vertex


def test_triangle_segments_are_its_three_sides():
    _, model = get_example("triangle"), edge_model_from_shape(get_example("triangle").shape, 1 * MM)
    assert sorted(seg.n_points for seg in model.segments) == [11, 19, 22]
    assert all(seg.kind == NON_CONCAVE for seg in model.segments)


@pytest.mark.parametrize("name, n_concave, n_non_concave", [
    ("square-1", 1, 5), ("square-2", 2, 6), ("square-3", 3, 7), ("square-plain", 0, 4), ("disc", 0, 1),
    ("plate-holes", 4, 5)])
def test_segment_counts(name, n_concave, n_non_concave):
    ex = get_example(name)
    model = edge_model_from_shape(ex.shape, ex.spacing)
    assert (model.n_concave, model.n_non_concave) == (n_concave, n_non_concave)


def test_notch_arc_is_concave_with_13_points_and_positive_curvature():
    ex = get_example("square-1")
    model = edge_model_from_shape(ex.shape, ex.spacing)
    notch = [seg for seg in model.segments if seg.kind == CONCAVE]
    assert len(notch) == 1 and notch[0].n_points == 13  # 4.5 pi mm = 14.1 mm
    assert np.allclose(notch[0].curvature, 1 / (4.5 * MM))


def test_normals_point_out_of_the_material_and_tangents_keep_it_on_the_left():
    import shapely

    for name in ("square-2", "plate-holes", "triangle", "disc"):
        ex = get_example(name)
        model = edge_model_from_shape(ex.shape, ex.spacing)
        for seg in model.segments:
            out = seg.contacts + 1e-5 * seg.normals
            inside = seg.contacts - 1e-5 * seg.normals
            left = seg.contacts + 1e-5 * np.stack([-seg.tangents[:, 1], seg.tangents[:, 0]], axis=1)
            assert not shapely.contains_xy(model.material, out[:, 0], out[:, 1]).any(), name
            assert shapely.contains_xy(model.material, inside[:, 0], inside[:, 1]).all(), name
            assert shapely.contains_xy(model.material, left[:, 0], left[:, 1]).all(), name


def test_hole_edges_are_concave_and_the_perimeter_of_a_disc_convex():
    model = edge_model_from_shape(get_example("plate-holes").shape, 1 * MM)
    holes = [seg for seg in model.segments if seg.edge_kind == "hole"]
    assert len(holes) == 3 and all(seg.kind == CONCAVE and (seg.curvature > 0).all() for seg in holes)
    disc = edge_model_from_shape(get_example("disc").shape, 1 * MM)
    assert (disc.segments[0].curvature < 0).all()


def test_loops_are_oriented_whatever_order_they_are_given_in():
    ccw = Shape("a", polygon_loop([(0, 0), (1, 0), (1, 1), (0, 1)]), (circle_loop((0.5, 0.5), 0.1),))
    cw = Shape("b", polygon_loop([(0, 1), (1, 1), (1, 0), (0, 0)]),
               ((Arc((0.5, 0.5), 0.1, 0.0, -2 * math.pi),),))
    for shape in (ccw, cw):
        assert shape.polygon().exterior.is_ccw
        assert shape.holes[0][0].sweep < 0  # hole traversed clockwise: material on the left


def test_open_loop_and_bad_arc_are_rejected_with_the_value():
    with pytest.raises(InvalidParameterError, match="not closed"):
        Shape("open", (Line((0, 0), (1, 0)), Line((1, 0), (1, 1))))
    with pytest.raises(InvalidParameterError, match="-1"):
        Arc((0, 0), -1, 0, 1)


def test_scaling_scales_lengths():
    ex = get_example("square-1", scale=3.0)
    assert ex.spacing == pytest.approx(3 * MM) and ex.finger_radius == pytest.approx(4.5 * MM)
    assert ex.shape.polygon().area == pytest.approx(9 * get_example("square-1").shape.polygon().area)


def test_every_example_is_a_valid_polygon():
    for name in example_names():
        assert get_example(name).shape.polygon().is_valid, name


def test_unknown_example_names_the_value():
    with pytest.raises(UnknownExampleError, match="'nope'"):
        get_example("nope")
