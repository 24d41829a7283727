"""Fingers closed on the true part along their approach (camera runs of a suite)."""

import numpy as np
import pytest
from shapely.geometry import Point, box

from drakegrasp.verification.closing import close_on_part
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
    g = np.array([-R, 0.02]) + 1e-3 * n  # believed 1 mm out along it
    closed, touched = close_on_part(SQUARE, _believed([g], [n]), R)
    centre = np.array(closed.grasp_points[0])
    assert touched == (True,)
    np.testing.assert_allclose(centre, (-R, 0.02), atol=1e-9)  # 1 mm along -n: where the disc meets the side
    np.testing.assert_allclose(closed.contacts[0], (0.0, 0.02), atol=1e-9)


def test_a_finger_that_passes_the_part_by_ends_its_travel_without_a_contact():
    believed = _believed([(0.05, 0.08)], [(0.0, 1.0)])  # far above the square, approaching downwards
    closed, touched = close_on_part(SQUARE, believed, R)
    assert touched == (False,)
    assert SQUARE.distance(Point(closed.grasp_points[0])) > R


def test_a_finger_believed_in_a_hole_closes_on_the_hole_and_not_across_it():
    ring = box(0.0, 0.0, 0.04, 0.04).difference(Point(0.02, 0.02).buffer(0.008, quad_segs=256))
    # inside-out: the material's outward normal at the hole's edge points to the hole's centre
    believed = _believed([(0.02 - 0.008 + R + 0.5e-3, 0.02)], [(1.0, 0.0)])  # 0.5 mm short of the edge
    closed, touched = close_on_part(ring, believed, R)
    assert touched == (True,)
    # within the polygons' approximation of the round hole
    np.testing.assert_allclose(closed.grasp_points[0], (0.012 + R, 0.02), atol=2e-5)
    np.testing.assert_allclose(closed.contacts[0], (0.012, 0.02), atol=2e-5)
    too_deep = _believed([(0.012 + R - 1e-3, 0.02)], [(1.0, 0.0)])  # 1 mm into the grown part
    closed, touched = close_on_part(ring, too_deep, R)
    assert touched == (True,)
    np.testing.assert_allclose(closed.grasp_points[0], (0.012 + R, 0.02), atol=2e-5)


def test_fingers_lowered_at_their_drop_points_close_from_there_or_come_down_on_the_part():
    """The cell lowers a finger at its Drop point, planned on what the camera saw: in a hole of
    8 mm radius a Drop point 2 mm from the centre is clear of a 3 mm tip, one 5.5 mm off the
    centre (the camera 5.5 mm off) lands on the part; a lowered finger closes from its Drop point."""
    from drakegrasp.verification.closing import lowered_onto_part

    ring = box(0.0, 0.0, 0.04, 0.04).difference(Point(0.02, 0.02).buffer(0.008, quad_segs=256))
    believed = _believed([(0.012 + R, 0.02)], [(1.0, 0.0)])
    assert lowered_onto_part(ring, [(0.018, 0.02)], R) == (False,)
    assert lowered_onto_part(ring, [(0.018, 0.02 - 0.0055)], R) == (True,)
    assert lowered_onto_part(ring, [None], R) == (False,)
    closed, touched = close_on_part(ring, believed, R, starts=[(0.018, 0.02)])
    assert touched == (True,)
    np.testing.assert_allclose(closed.grasp_points[0], (0.012 + R, 0.02), atol=2e-5)
    # a Drop point beside the edge, 1 mm off the believed line: the finger closes along its own line
    closed, touched = close_on_part(ring, believed, R, starts=[(0.018, 0.021)])
    assert touched == (True,) and closed.grasp_points[0][1] == pytest.approx(0.021)
    assert ring.boundary.distance(Point(closed.grasp_points[0])) == pytest.approx(R, abs=2e-5)
