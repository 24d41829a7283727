"""Executing a grasp in the simulated cell: probed heights, no touch before the grasp, lift and slip.

The issue's targets: every probed height within 0.1 mm of the true top; lifted; slip within
0.5 mm; no fingertip touches the part or another fingertip before Grasp. One execution per part,
shared with the full check's tests (conftest's ``full_checked``: a sheet part is executed with
frictionless fingertips there, held by its grooves, and lifted the check's 10 mm clear of the
table; tutorial 03 executes part1's grasp with the full 80 mm lift).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

pytestmark = pytest.mark.sim

PROBE_TOLERANCE = 0.1e-3
#: The least rise of ``execute``'s own 80 mm lift.
MIN_LIFT = 0.070
MAX_SLIP = 0.5e-3
#: Parts of these tests: a solid part held by friction, a sheet part held by its groove.
CASES = ("part3", "part1")


def _check_lift() -> float:
    """The least rise of the full check's lift, which these shared executions made."""
    from drakegrasp.sim.execute import LIFTED_FRACTION
    from drakegrasp.verification.full import FullCheckParams

    return LIFTED_FRACTION * FullCheckParams().lift_height


@pytest.fixture(scope="module", params=CASES)
def executed(request, full_checked):
    return request.param, full_checked(request.param).execution


def test_the_grasp_is_executed_probed_and_lifted_without_slipping(executed):
    name, result = executed
    assert result.plan.executable, result.message
    assert [p.finger for p in result.probes] == [1, 2, 3]
    for probe in result.probes:
        assert probe.probed_height is not None
        assert abs(probe.probed_height - probe.true_height) <= PROBE_TOLERANCE, probe
    assert result.lifted and result.lift_height_m >= _check_lift(), result.message
    assert result.probing == "together"  # the parts' fingers at the tests' poses keep apart while probing
    assert result.slip_m <= MAX_SLIP
    assert result.touches_before_grasp == []


def test_the_probed_heights_set_the_grasp_heights(executed):
    name, result = executed
    from drakegrasp.catalog import PARTS
    from drakegrasp.hardware import hand

    for finger, probe in zip(result.plan.fingers, result.probes):
        assert finger.probed_height == probe.probed_height and finger.contact[2] == probe.probed_height
        if PARTS[name].kind == "sheet":
            expected = probe.probed_height - 0.5 * PARTS[name].thickness - hand.GROOVE_CENTER_HEIGHT
        else:
            expected = 0.5 * probe.probed_height - 0.5 * hand.FINGERTIP_LENGTH
        assert finger.grasp[2] == pytest.approx(expected)


def test_the_json_has_the_documented_fields(executed):
    name, result = executed
    d = json.loads(json.dumps(result.to_dict()))
    assert len(d["execution"]["palm"]["X_TH"]) == 4
    for finger in d["execution"]["fingers"]:
        assert set(finger["positions"]) == {"probe", "contact", "retract", "drop", "approach", "grasp"}
        assert finger["probed_height"] is not None and finger["true_height"] is not None
        assert finger["grasp_force"] > 0
    assert d["outcome"]["lifted"] is True and d["outcome"]["lift_height_m"] >= _check_lift()
    for key in ("execution_planning", "simulation", "simulated_s"):
        assert d["timings_s"][key] > 0


def test_execute_writes_a_recording_in_which_the_part_rises(capsys, tmp_path):
    """``drakegrasp execute --html``: the page holds an animation whose part track rises by the lift."""
    from test_sim_meshcat import meshcat_commands

    from drakegrasp.cli import main

    html = tmp_path / "run.html"
    code = main(["execute", "--scene", "square-1", "--pose", "-0.004", "0.003", "2.2", "--json", "--html", str(html)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["outcome"]["lifted"] is True
    animations = [c for c in meshcat_commands(html.read_text()) if c.get("type") == "set_animation"]
    assert len(animations) == 1
    tracks = {clip["path"]: clip for clip in animations[0]["animations"]}
    part = next(v for k, v in tracks.items() if k.endswith("/square-1/part"))
    keys = [track for track in part["clip"]["tracks"] if track["name"] == ".position"][0]["keys"]
    z = np.array([key["value"][2] for key in keys])
    assert z.max() - z[0] >= MIN_LIFT
    # it opens framed on the part (camera target over it), the contact force arrows hidden
    from test_sim_meshcat import camera_of

    from drakegrasp.sim.recording import CONTACT_FORCES_PATH

    _, target = camera_of(meshcat_commands(html.read_text()))
    assert np.linalg.norm(target[:2] - np.array([-0.004, 0.003])) < 0.02
    assert CONTACT_FORCES_PATH in tracks
    # the page itself: a headless browser draws the (dark) cell on Meshcat's light background
    import shutil
    import subprocess

    import cv2

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("no chromium on this machine (make system-deps installs it)")
    shot = tmp_path / "run.png"
    subprocess.run([browser, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                    "--window-size=800,600", "--virtual-time-budget=8000", f"--screenshot={shot}", html.as_uri()],
                   check=True, timeout=120, capture_output=True)
    image = cv2.imread(str(shot)).astype(int)[40:]  # below Meshcat's control bar
    dark = image.max(axis=2) < 60
    assert dark.sum() > 2000, "the page shows no cell"


def test_execute_refuses_bad_input_in_one_line(capsys, tmp_path):
    from drakegrasp.cli import main

    for argv, needle in ((["execute"], "--scene"), (["execute", "--scene", "nope"], "'nope'"),
                         (["execute", "--scene", "part1", "--html", str(tmp_path / "no" / "x.html")], "x.html")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err


def test_execution_plans_the_part_as_plan_scene_does(executed, executed_scenario):
    """One owner of a part's settings: the camera plan that ``execute`` acts on is the plan of
    ``plan --scene`` at the same pose (same R_f, the fingertip's contact radius, and the same best
    grasp), and a sheet in the grooved tip is planned at the groove's contact radius."""
    from drakegrasp import plan_scene
    from drakegrasp.catalog import PARTS
    from drakegrasp.hardware.fingertips import FINGERTIP_RADIUS

    part, execution = executed
    planned = plan_scene(executed_scenario(part)).camera.to_dict()
    acted_on = execution.camera_plan.camera.to_dict()
    assert acted_on["params"]["finger_radius"] == planned["params"]["finger_radius"]
    assert acted_on["best"]["fingers"] == planned["best"]["fingers"]
    spec = PARTS[part]
    tip = FINGERTIP_RADIUS[spec.fingertip]
    expected = tip - 1e-3 + spec.thickness / 2 if spec.kind == "sheet" and spec.fingertip == "grooved" else tip
    assert planned["params"]["finger_radius"] == pytest.approx(expected, abs=1e-12)


def test_execute_with_verification_runs_the_first_executable_grasp_that_holds():
    """``execute --verify planar``: grasps the cell cannot execute and grasps the planar check
    does not hold are passed over with their reason; the grasp executed is the chosen one."""
    from drakegrasp import Scenario, execute

    result = execute(Scenario(part="square-2", seed=7), verify_top=3)
    loop = result.verification
    chosen = loop["chosen"]
    assert chosen is not None and chosen["verdict"] == "immobilized", loop["message"]
    assert [c["rank"] for c in loop["passed_over"]] == list(range(1, chosen["rank"]))
    assert all(c["verdict"] in ("not executable", "mobile") and c["reasons"] for c in loop["passed_over"])
    assert result.plan.grasp_rank == chosen["rank"] - 1
    from drakegrasp.execution.touch import corrected_points

    # the chosen grasp, carried by the touches' correction (square-2 is touched at a fifth of its weight)
    chosen_T = np.asarray(chosen["grasp"]["contacts"]) + result.camera_plan.X_T_camera_model[:2, 3]
    assert result.correction_applied == "yes", result.correction_applied
    chosen_T = corrected_points(chosen_T, result.touching.localisation.correction)
    executed = np.array(sorted(tuple(f.contact_T[:2]) for f in result.plan.fingers))
    np.testing.assert_allclose(executed, np.array(sorted(map(tuple, chosen_T))), atol=1e-9)
    assert result.lifted, result.message
    assert json.loads(json.dumps(result.to_dict()))["verification"]["message"] == loop["message"]
