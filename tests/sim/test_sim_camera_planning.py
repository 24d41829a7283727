"""Planning through the palm camera: the plan's contacts land on the part's outline in T."""

from __future__ import annotations

import numpy as np
import pytest

from drakegrasp.scene.scenario import PlanarPose, Scenario

pytestmark = pytest.mark.sim

#: A contact planned on the camera image lies this close to the true outline
#: (pixel footprints at the part's top), once moved from T into P with X_TP.
CONTACT_ON_OUTLINE_PIXELS = 1.5


@pytest.mark.parametrize("name", ["square-1", "square-2"])
def test_camera_plan_sees_the_outline_segments_and_its_contacts_lie_on_the_outline(name):
    import shapely

    from drakegrasp.examples import get_example
    from drakegrasp.scene.camera_planning import plan_through_camera

    result = plan_through_camera(Scenario(part=name, pose=PlanarPose(0.01, -0.005, 0.4)))
    assert result.camera.frame == "T" and result.outline.frame == "T"
    segments = result.comparison["segments"]
    assert segments["camera"] == segments["outline"]
    assert result.camera.best is not None and result.outline.best is not None
    X_PT = np.linalg.inv(result.view.X_TP)
    for grasp in (result.camera.best, result.outline.best):
        c_T = np.array([f.contact for f in grasp.fingers])
        c_P = c_T @ X_PT[:2, :2].T + X_PT[:2, 3]
        outline = get_example(name).shape.polygon()
        distance = shapely.distance(outline.boundary, shapely.points(c_P[:, 0], c_P[:, 1]))
        assert distance.max() < CONTACT_ON_OUTLINE_PIXELS * result.comparison["pixel_footprint"]
    assert result.to_dict()["camera"]["frame"] == "T"


def test_real_part_through_the_camera_plans_like_its_outline():
    """part3 (solid, 40 mm): what the camera plan already matches, and a guard on what does not yet.

    Measured: best lambda_mean and area within 2.2 % and 0.1 %, n_potential 0.78 of the
    outline's; the camera still splits some bays (25 concave segments against 14).
    """
    from drakegrasp.scene.camera_planning import plan_through_camera

    result = plan_through_camera(Scenario(part="part3", seed=1))
    c = result.comparison
    assert c["best"] is not None
    assert abs(c["best"]["lambda_mean"]["relative_difference"]) < 0.05
    assert abs(c["best"]["area"]["relative_difference"]) < 0.05
    assert 0.7 < c["n_potential_ratio"] < 1.05
    used = c["segments_used"]
    assert used["camera"]["concave"] <= 4 * used["outline"]["concave"]  # was 20x before pixel integration
