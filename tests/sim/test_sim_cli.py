"""The Drake front ends of the CLI: plan --scene and show --html."""

import json

import cv2
import numpy as np
import pytest

from drakegrasp.cli import main

pytestmark = pytest.mark.sim


def test_plan_through_the_scene_camera_reports_contacts_in_T(capsys, tmp_path):
    image = tmp_path / "camera.png"
    code = main(["plan", "--scene", "square-2", "--pose", "0.005", "-0.004", "0.3", "--json",
                 "--save-image", str(image)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["frame"] == "T"
    assert out["best"] is not None and out["outline"]["frame"] == "T"
    assert out["comparison"]["segments"]["camera"] == out["comparison"]["segments"]["outline"]
    assert len(out["scene"]["X_TC"]) == 4
    picture = cv2.imread(str(image))
    assert picture is not None and picture.shape[:2] == (960, 1280)


def test_show_exports_static_html(capsys, tmp_path):
    html = tmp_path / "scene.html"
    assert main(["show", "--scene", "triangle", "--seed", "2", "--html", str(html)]) == 0
    from test_sim_meshcat import meshcat_commands

    paths = {c.get("path") for c in meshcat_commands(html.read_text()) if c.get("type") == "set_object"}
    assert any(p.startswith("/drake/illustration/triangle/part/") for p in paths), "no part in the page"
    from drakegrasp.viz.meshcat import GRASP_PATH

    assert {f"{GRASP_PATH}/fingertip{i}" for i in range(3)} <= paths, "no grasp in the page"
    from test_sim_meshcat import camera_of, transforms

    commands = meshcat_commands(html.read_text())
    eye, target = camera_of(commands)  # the page opens on the part, not Meshcat's default 3 m off
    p_TP = transforms(commands)["/drake/illustration/triangle/part"][:3, 3]
    assert np.linalg.norm(target[:2] - p_TP[:2]) < 0.05 and np.linalg.norm(eye - target) < 1.0
    assert capsys.readouterr().out.strip() == f"scene written to {html}"


def test_scene_errors_are_one_line(capsys, tmp_path):
    for argv, needle in ((["plan", "--scene", "nope"], "'nope'"),
                         (["show", "--scene", "square-1", "--html", str(tmp_path / "no" / "x.html")], "x.html"),
                         (["plan", "--example", "square-1", "--seed", "3"], "--scene")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err
