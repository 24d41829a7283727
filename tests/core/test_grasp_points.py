"""Grasp points on the grown object and contact feasibility (method.md section 2)."""

import math

import numpy as np
import shapely

from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import CONCAVE, edge_model_from_shape
from drakegrasp.catalog import get_example
from drakegrasp.planning.grasp_points import ContainmentRaster, GrownObject, grasp_point_set, segment_grasp_points
from drakegrasp.geometry.shapes import Shape, circle_loop, polygon_loop

MM = 1e-3


def test_grasp_points_lie_one_finger_radius_from_the_material():
    ex = get_example("plate-holes")
    model = edge_model_from_shape(ex.shape, ex.spacing)
    params = PlannerParams(finger_radius=1.5 * MM, path_displacement=1 * MM)
    pts = grasp_point_set(model, params, GrownObject(model, params))
    gap = shapely.distance(model.material, shapely.points(pts.g))
    assert np.allclose(gap, 1.5 * MM, atol=1e-7)  # arcs polygonized to 1e-5 of their radius
    assert np.allclose(np.linalg.norm(pts.g - pts.contacts, axis=1), 1.5 * MM)


def test_moved_grasp_points_stay_on_the_offset_path_at_arc_length_dg():
    ex = get_example("square-1")
    model = edge_model_from_shape(ex.shape, ex.spacing)
    params = PlannerParams(finger_radius=1.5 * MM, path_displacement=1 * MM)
    notch = next(seg for seg in model.segments if seg.kind == CONCAVE)
    g, gp, gm = segment_grasp_points(model, notch, params)
    centre = np.array([10 * MM, 0.0])
    r_g = 4.5 * MM - 1.5 * MM  # a concave arc's offset path is the circle of radius r - R_f
    for p in (g, gp, gm):
        assert np.allclose(np.linalg.norm(p - centre, axis=1), r_g)
    chord = 2 * r_g * math.sin(1 * MM / (2 * r_g))
    assert np.allclose(np.linalg.norm(gp - g, axis=1), chord)
    assert np.allclose(np.linalg.norm(gm - g, axis=1), chord)
    side = model.segments[0]  # straight side: moved along its tangent
    g, gp, gm = segment_grasp_points(model, side, params)
    assert np.allclose(gp - g, 1 * MM * side.tangents) and np.allclose(g - gm, 1 * MM * side.tangents)


def test_holes_smaller_than_the_finger_are_unreachable():
    ex = get_example("plate-holes")
    model = edge_model_from_shape(ex.shape, ex.spacing)
    for radius, expect_hole_points in ((1.5 * MM, 2), (4.5 * MM, 1), (6.5 * MM, 0)):
        params = PlannerParams(finger_radius=radius)
        pts = grasp_point_set(model, params, GrownObject(model, params))
        kept_holes = sum(1 for i in pts.segments if model.segments[i].edge_kind == "hole")
        assert kept_holes == expect_hole_points, radius


def test_finger_that_just_fits_a_hole_is_kept():
    shape = Shape("ring", polygon_loop([(0, 0), (40 * MM, 0), (40 * MM, 40 * MM), (0, 40 * MM)]),
                  (circle_loop((20 * MM, 20 * MM), 3.01 * MM),))
    model = edge_model_from_shape(shape, 1 * MM)
    params = PlannerParams(finger_radius=3.0 * MM)
    pts = grasp_point_set(model, params, GrownObject(model, params))
    assert any(model.segments[i].edge_kind == "hole" for i in pts.segments)


def test_containment_raster_agrees_with_the_exact_polygon_test():
    ex = get_example("bench-1m")
    model = edge_model_from_shape(ex.shape, ex.spacing)
    grown = GrownObject(model, PlannerParams(finger_radius=ex.finger_radius))
    rng = np.random.default_rng(1)
    xmin, ymin, xmax, ymax = grown.grown.bounds
    anywhere = rng.uniform((xmin - 0.01, ymin - 0.01), (xmax + 0.01, ymax + 0.01), (20000, 2))
    boundary = shapely.get_coordinates(grown.grown.boundary)
    near = boundary[rng.integers(0, len(boundary), 20000)] + rng.normal(0, ex.spacing / 4, (20000, 2))
    for points in (anywhere, near):
        assert np.array_equal(grown.contains(points), grown.contains_exact(points))
    state = grown.raster.lookup(anywhere)
    assert (state != ContainmentRaster.UNKNOWN).mean() > 0.8  # the raster settles most points
