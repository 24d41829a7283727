"""Fingers closed on the true part along their approach (camera runs of a suite)."""

import numpy as np
import pytest
from shapely.geometry import Point, box

from drakegrasp.verification.closing import START_DISTANCE, close_on_part
from drakegrasp.verification.verdict import GraspGeometry

R = 3e-3
SQUARE = box(0.0, 0.0, 0.04, 0.04)


def _believed(points, normals):
    points, normals = np.asarray(points, float), np.asarray(normals, float)
    return GraspGeometry.of(points - R * normals, points, normals)


def test_a_finger_believed_outside_closes_until_it_touches_and_one_believed_inside_backs_off():
    # left side believed 1 mm too far out, bottom side 1 mm too deep, right side exact
    believed = _believed([(-R - 1e-3, 0.02), (0.02, -R + 1e-3), (0.04 + R, 0.01)], [(-1, 0), (0, -1), (1, 0)])
    closed, touched = close_on_part(SQUARE, believed, R)
    assert touched == (True, True, True)
    g = np.array(closed.grasp_points)
    np.testing.assert_allclose(g, [(-R, 0.02), (0.02, -R), (0.04 + R, 0.01)], atol=1e-9)
    np.testing.assert_allclose(closed.contacts, [(0.0, 0.02), (0.02, 0.0), (0.04, 0.01)], atol=1e-9)
    np.testing.assert_allclose(closed.normals, believed.normals)  # the finger pushes along its approach
    for centre in g:
        assert SQUARE.boundary.distance(Point(centre)) == pytest.approx(R, abs=1e-9)


def test_an_approach_at_an_angle_meets_the_side_where_the_disc_first_touches_it():
    n = np.array([-1.0, -1.0]) / np.sqrt(2)  # believed normal 45 degrees off the left side's
    believed = _believed([(-R, 0.02)], [n])
    closed, touched = close_on_part(SQUARE, believed, R)
    centre = np.array(closed.grasp_points[0])
    assert touched == (True,) and centre[0] == pytest.approx(-R, abs=1e-9)
    # it moved along -n from where it started (START_DISTANCE R_f out along +n)
    start = np.array([-R, 0.02]) + START_DISTANCE * R * n
    along = centre - start
    assert abs(along[0] * n[1] - along[1] * n[0]) < 1e-9 and along @ n < 0


def test_a_finger_that_passes_the_part_by_ends_its_travel_without_a_contact():
    believed = _believed([(0.05, 0.08)], [(0.0, 1.0)])  # far above the square, approaching downwards
    closed, touched = close_on_part(SQUARE, believed, R)
    assert touched == (False,)
    assert SQUARE.distance(Point(closed.grasp_points[0])) > R
