"""Touch localisation in the cell and in the camera runs' planar model."""

import numpy as np
import pytest
import shapely
import shapely.affinity

pytestmark = pytest.mark.sim

#: The camera suite's high level of errors (standard deviations), as in docs/limits.md.
HIGH = {"pixel_sigma": 3.0, "blur_sigma": 1.0, "xy_error": 0.002, "yaw_error": 0.01, "height_error": 0.005,
        "focal_error": 0.005}


def camera_run(seed: int, touch: bool) -> dict:
    from drakegrasp.sim.suite_run import run_one
    from drakegrasp.suites.spec import RunSpec

    return run_one(RunSpec(id="t", case=0, kind="part", target="part1", seed=seed, settings={"touch": touch},
                           camera_noise=HIGH, verification="planar"))


@pytest.mark.parametrize("seed", [60601, 60602])
def test_a_camera_run_that_fails_without_the_touches_holds_with_them(seed):
    """part1's in-hole fingertips under the high level of camera error: without the touches a
    fingertip comes down beside its hole; with them the grasp is where the planner put it."""
    without, with_touch = camera_run(seed, False), camera_run(seed, True)
    assert without["error"] is None and with_touch["error"] is None
    assert without["camera_errors"] == with_touch["camera_errors"]  # the same draws
    assert "touch" not in without and without["simulation"]["verdict"] == "mobile"
    localisation = with_touch["touch"]
    assert localisation["model"] == "shift, turn and scale" and localisation["correction"]["observed"] == 4
    assert with_touch["simulation"]["verdict"] == "immobilized"
    assert not any(with_touch["fingers_lowered_onto_part"])


#: Executions at poses no other test uses, planned on an image whose camera is believed off by
#: (x, y, yaw): part2 (touched at 0.3 N) and square-2, 4.5 g, touched at a fifth of its weight (8.8 mN).
TOUCHED = {"part2": (70707, 1.5e-3, -1e-3, 0.006), "square-2": (80808, -1.2e-3, 0.9e-3, -0.005)}


@pytest.fixture(scope="module", params=sorted(TOUCHED))
def touched_execution(request):
    from dataclasses import replace

    from drakegrasp.cell.scenario import Scenario
    from drakegrasp.sim.execute import execute

    seed, dx, dy, yaw = TOUCHED[request.param]

    def perceive(view):
        X_TC = view.image.X_TC.copy()
        c, s = np.cos(yaw), np.sin(yaw)
        X_TC[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ X_TC[:3, :3]
        X_TC[:2, 3] += (dx, dy)
        return replace(view, image=replace(view.image, X_TC=X_TC))

    scenario = Scenario(part=request.param, seed=seed)
    return scenario, execute(scenario, perceive=perceive)


def test_the_cell_touches_the_edge_and_finds_the_camera_pose_error(touched_execution):
    from drakegrasp.catalog import get_example
    from drakegrasp.cell.station import make_station
    from drakegrasp.execution.touch import corrected_geometry

    scenario, result = touched_execution
    touching = result.touching
    assert result.correction_applied == "yes" and result.lifted, result.message
    assert touching.part_shift < 2e-5 and touching.part_turn < 2e-4  # the light touches left it where it lay
    cell = make_station(scenario).cell
    X = cell.X_TP.GetAsMatrix4()
    true_T = shapely.affinity.affine_transform(get_example(scenario.part).shape.polygon(1e-4),
                                               [X[0, 0], X[0, 1], X[1, 0], X[1, 1], X[0, 3], X[1, 3]])
    believed = result.camera_plan.material_T()

    def mean_gap(outline):  # m: the area between the outlines over the true perimeter
        return outline.symmetric_difference(true_T).area / true_T.length

    before = mean_gap(believed)
    after = mean_gap(corrected_geometry(believed, touching.localisation.correction))
    assert before > 5e-4 and after < 1e-4, (before, after)  # the exact camera's own outline: 60 um
    assert not result.touches_before_grasp
    row = result.to_dict()["touching"]
    assert row["correction_applied"] == "yes" and len(row["localisation"]["travels"]) == 4
    weight = cell.part_body.default_mass() * 9.81
    assert result.plan.touches.force == pytest.approx(min(0.3, 0.2 * weight))


def test_a_camera_believed_too_low_does_not_make_the_first_probes_strike_the_part():
    """Every depth height 9 mm under the part's top: the first probes start far enough above the
    estimates, and the later ones from the offset those found."""
    from dataclasses import replace

    from drakegrasp.cell.scenario import Scenario
    from drakegrasp.sim.execute import execute

    def perceive(view):
        X_TC = view.image.X_TC.copy()
        X_TC[2, 3] -= 9e-3
        return replace(view, image=replace(view.image, X_TC=X_TC))

    result = execute(Scenario(part="part1", seed=70708), perceive=perceive)
    touching = result.touching
    assert touching.depth_offset == pytest.approx(9e-3, abs=3e-4)
    probes = touching.probes + result.probes
    assert all(abs(p.probed_height - p.true_height) < 1e-4 and p.max_force < 20.0 for p in probes)
    assert result.lifted, result.message
