"""Planning through the palm camera: the plan's contacts land on the part's outline in T."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drakegrasp.cell.scenario import PlanarPose, Scenario

pytestmark = pytest.mark.sim

#: A contact planned on the camera image lies this close to the true outline
#: (pixel footprints at the part's top), once moved from T into P with X_TP.
CONTACT_ON_OUTLINE_PIXELS = 1.5


@pytest.mark.parametrize("name", ["square-1", "square-2"])
def test_camera_plan_sees_the_outline_segments_and_its_contacts_lie_on_the_outline(name):
    import shapely

    from drakegrasp.catalog import get_example
    from drakegrasp.cell.camera_planning import plan_through_camera

    result = plan_through_camera(Scenario(part=name, pose=PlanarPose(0.01, -0.005, 0.4)))
    assert result.camera.frame == "T" and result.outline.frame == "T"
    segments = result.comparison["segments"]
    assert segments["camera"] == segments["outline"]
    # measured 1.000 for both in this pose (0.96 and 0.94 with every edge on the plane of the
    # part's top: the notches' lit walls, seen from close by, moved a notch end by a point)
    assert 0.99 < result.comparison["n_potential_ratio"] < 1.01
    assert result.camera.best is not None and result.outline.best is not None
    X_PT = np.linalg.inv(result.view.X_TP)
    for grasp in (result.camera.best, result.outline.best):
        c_T = np.array([f.contact for f in grasp.fingers])
        c_P = c_T @ X_PT[:2, :2].T + X_PT[:2, 3]
        outline = get_example(name).shape.polygon()
        distance = shapely.distance(outline.boundary, shapely.points(c_P[:, 0], c_P[:, 1]))
        assert distance.max() < CONTACT_ON_OUTLINE_PIXELS * result.comparison["pixel_footprint"]
    assert result.to_dict()["camera"]["frame"] == "T"


@pytest.mark.parametrize("name, min_potential_ratio, best_holds", [
    # measured (seed 1): every side and arc between two corners carries the outline's count
    # (ratio 1.000); plate-holes 0.958, its holes seen a little smaller through the camera (the
    # far wall of a hole hides its rim's foot). The camera's best grasp, carried onto the
    # outline, is immobilizing there for every example (Q_g 0.967 to 1.006 of the outline's
    # best), its contacts carried 0.21 to 0.76 px.
    ("square-1", 0.99, True), ("square-2", 0.99, True), ("square-3", 0.99, True), ("triangle", 0.99, True),
    ("plate-holes", 0.94, True)])
def test_example_through_the_camera_has_the_outline_edge_points(name, min_potential_ratio, best_holds):
    from drakegrasp.cell.camera_planning import plan_through_camera

    c = plan_through_camera(Scenario(part=name, seed=1)).comparison
    assert c["segments"]["camera"] == c["segments"]["outline"]
    assert c["segments_used"]["camera"] == c["segments_used"]["outline"]
    assert min_potential_ratio < c["n_potential_ratio"] < 1.01
    on_outline = c["camera_best_on_outline"]
    assert on_outline["contact_offset_pixels"] < 1.0
    if best_holds:
        assert on_outline["immobilizing"] and on_outline["quality_ratio"] > 0.95


@pytest.mark.parametrize("name, min_potential_ratio, max_unmatched_non_concave", [
    # measured (seed 1, edges at their levels' depths): n_potential 0.994, 1.004, 0.961 of the
    # outline's; part3's rest is parallax (its lit walls facing the optical axis are seen out
    # of place), which also makes a bay end a short non-concave run the outline does not have.
    ("part1", 0.98, 0), ("part2", 0.99, 0), ("part3", 0.93, 1)])
def test_real_part_through_the_camera_plans_like_its_outline(name, min_potential_ratio,
                                                              max_unmatched_non_concave):
    """The camera sees each bay and hole of the outline as one concave segment, in its place,
    and the best grasp's metrics within 3 % (measured: 2.1 % at most), its contacts within a
    pixel of the true outline (measured 0.47, 0.27 and 0.25 px). The paper's optimum is compared
    (no robust choice): the robust figure's error model is the camera's pixel on one side and a
    drawing tolerance on the other, so the two robust choices may be different grasps."""
    from drakegrasp.cell.camera_planning import plan_through_camera
    from drakegrasp.config import PlannerParams

    result = plan_through_camera(Scenario(part=name, seed=1), PlannerParams(robust_samples=0))
    c = result.comparison
    used = c["segments_used"]
    assert used["camera"]["concave"] == used["outline"]["concave"]
    concave, non_concave = c["segment_match"]["concave"], c["segment_match"]["non-concave"]
    assert concave["outline"] == used["outline"]["concave"] and concave["camera"] == used["camera"]["concave"]
    assert concave["outline_matched"] == concave["outline"]
    assert concave["outline_split"] == 0 and concave["camera_unmatched"] == 0
    assert non_concave["outline_matched"] == non_concave["outline"] and non_concave["outline_split"] == 0
    assert non_concave["camera_unmatched"] <= max_unmatched_non_concave
    assert min_potential_ratio < c["n_potential_ratio"] < 1.05
    assert c["best"] is not None
    assert abs(c["best"]["lambda_mean"]["relative_difference"]) < 0.03
    assert abs(c["best"]["area"]["relative_difference"]) < 0.03
    assert c["camera_best_on_outline"]["contact_offset_pixels"] < 1.0


def test_segment_matching_finds_a_split_bay_and_a_concave_run_on_a_side():
    """Position matching counts what segment counts hide: here the camera has as many concave
    segments as the outline, but splits the bay and has a concave run on the straight side."""
    from drakegrasp.geometry.edges import CONCAVE, NON_CONCAVE
    from drakegrasp.cell.camera_planning import match_segments

    x = np.arange(40) * 1e-3
    points = np.column_stack([x, np.zeros_like(x)])
    # outline: a straight side (points 0-19), then a bay (20-39)
    outline = (points, np.repeat([0, 1], 20), [NON_CONCAVE, CONCAVE])
    # camera: side with a concave run in it (5-7), bay split in two (20-29, 30-39)
    segment = np.array([0] * 5 + [1] * 3 + [2] * 12 + [3] * 10 + [4] * 10)
    camera = (points + [0.0, 2e-4], segment, [NON_CONCAVE, CONCAVE, NON_CONCAVE, CONCAVE, CONCAVE])
    m = match_segments(camera, outline, tolerance=1e-3)
    assert m["concave"] == {"outline": 1, "outline_matched": 1, "outline_split": 1, "camera": 3,
                            "camera_unmatched": 1}
    assert m["non-concave"]["outline_split"] == 1 and m["camera_unmatched_segments"] == [1]
    # too far apart: nothing matches
    far = match_segments((points + [0.0, 5e-3], *camera[1:]), outline, tolerance=1e-3)
    assert far["concave"]["outline_matched"] == 0 and far["outline_unmatched_segments"] == [0, 1]


@pytest.mark.parametrize("name", ["part3"])
def test_a_ceva_margin_makes_the_camera_choice_hold_on_the_outline(name):
    """With the paper's step 4 (Ceva, no robust choice) the camera's optimum for part3 is a grasp
    at Ceva's limit (residual 0.163) that fails the test on the true outline (0.217); ranking with
    a 0.05 margin picks one that holds there, within 1 % of the outline's best Q_g (measured
    0.999). The defaults (settled step 4, robust choice) choose one that holds there as it is."""
    from drakegrasp.config import PlannerParams
    from drakegrasp.cell.camera_planning import plan_through_camera

    paper = PlannerParams(equilibrium_test="ceva", robust_samples=0)
    plain = plan_through_camera(Scenario(part=name, seed=1), paper).comparison["camera_best_on_outline"]
    assert not plain["immobilizing"]
    default = plan_through_camera(Scenario(part=name, seed=1)).comparison["camera_best_on_outline"]
    assert default["immobilizing"]
    robust = plan_through_camera(Scenario(part=name, seed=1), replace(paper, ceva_margin=0.05))
    on_outline = robust.comparison["camera_best_on_outline"]
    assert on_outline["immobilizing"] and on_outline["quality_ratio"] > 0.99
    assert robust.camera.best.ceva_residual <= 0.15


@pytest.mark.parametrize("name, degrees", [("part3", 0.25), ("part2", 0.5)])
def test_a_tangent_error_makes_the_camera_choice_hold_on_the_outline(name, degrees):
    """The parts' optima through the camera are ill-conditioned for Ceva's relative residual:
    part2's is 0.163 through the camera and 1.7 on the true outline, with its contacts within
    0.3 px of the part's edge. Chosen among the grasps that pass with every tangent turned by
    a fraction of a degree, the choice holds there (measured Q_g 0.999 and 1.003 of the
    outline's best)."""
    import math

    from drakegrasp.config import PlannerParams
    from drakegrasp.cell.camera_planning import plan_through_camera

    paper = PlannerParams(equilibrium_test="ceva", robust_samples=0)
    plain = plan_through_camera(Scenario(part=name, seed=1), paper).comparison["camera_best_on_outline"]
    assert not plain["immobilizing"] and plain["failed_step"] == "step4"
    robust = plan_through_camera(Scenario(part=name, seed=1), replace(paper, ceva_tangent_error=math.radians(degrees)))
    on_outline = robust.comparison["camera_best_on_outline"]
    assert on_outline["immobilizing"] and on_outline["quality_ratio"] > 0.98
    assert robust.camera.best.ceva_worst_residual <= 0.2


@pytest.mark.parametrize("name, plane_offset_px", [("part1", 2.0), ("part2", 3.0)])
def test_edges_at_depth_remove_the_parallax_of_a_stepped_parts_lower_levels(name, plane_offset_px):
    """The stamped sheets (three levels): with each edge at its level's depth (the default)
    the camera's contacts come within a pixel of the outline's points (measured 0.71 and
    0.33 px; 2.3 and 5.0 px on one plane) and n_potential within 1 % of the outline's (0.994
    and 1.004; 0.981 and 0.957 on one plane), and every outline concave segment is matched,
    none split (the depth factor's steps spread along the border keep part2's bay whole
    where two levels meet in it)."""
    from drakegrasp.cell.camera_planning import plan_through_camera

    plane = plan_through_camera(Scenario(part=name, seed=1), edges_at_depth=False).comparison
    at_depth = plan_through_camera(Scenario(part=name, seed=1)).comparison
    assert plane["camera_best_on_outline"]["contact_offset_pixels"] > plane_offset_px
    assert at_depth["camera_best_on_outline"]["contact_offset_pixels"] < 1.0
    assert abs(at_depth["n_potential_ratio"] - 1.0) < 0.01
    concave = at_depth["segment_match"]["concave"]
    assert concave["outline_matched"] == concave["outline"] and concave["camera_unmatched"] == 0
    assert concave["outline_split"] == 0


def test_a_believed_camera_yaw_turns_the_camera_plan_about_the_camera():
    """The image's axes are the camera's: a believed pose off by a yaw turns the plan in T about
    the camera's axis by that yaw (before, the yaw was dropped and only the position used)."""
    from drakegrasp.cell.camera import first_view
    from drakegrasp.cell.camera_planning import camera_yaw, plan_camera_image, planner_params_for

    view = first_view(Scenario(part="square-2", pose=PlanarPose(0.004, 0.002, 0.3)))
    params, spacing = planner_params_for(view)
    params = replace(params, robust_samples=0)
    yaw = 0.01
    c, s = np.cos(yaw), np.sin(yaw)
    X_TC = view.image.X_TC.copy()
    X_TC[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ X_TC[:3, :3]
    believed = replace(view, image=replace(view.image, X_TC=X_TC))
    assert abs(camera_yaw(view.image.X_TC)) < 1e-12 and camera_yaw(X_TC) == pytest.approx(yaw)
    (base, _), (turned, _) = plan_camera_image(view, params, spacing), plan_camera_image(believed, params, spacing)
    p = X_TC[:2, 3]
    expected = (np.array([f.contact for f in base.best.fingers]) - p) @ np.array([[c, -s], [s, c]]).T + p
    assert np.allclose([f.contact for f in turned.best.fingers], expected, atol=1e-9)
