"""Meshcat: the cell, the edge model and the best grasp, exported as one static HTML file and rendered headless."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from drakegrasp.scene.scenario import PlanarPose, Scenario

pytestmark = pytest.mark.sim

#: Browser run limits: seconds of wall time, milliseconds of page time.
BROWSER_TIMEOUT = 120
PAGE_TIME_BUDGET_MS = 10000
SCREENSHOT_SIZE = (800, 600)
#: Least number of screenshot pixels of each drawn colour (the plan is small on screen).
MIN_PART_PIXELS = 2000
MIN_PLAN_PIXELS = 20


def _browser():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@pytest.fixture(scope="module")
def html_file(tmp_path_factory):
    from drakegrasp.config import PlannerParams
    from drakegrasp.edges import edge_model_from_shape
    from drakegrasp.examples import get_example
    from drakegrasp.planning import plan
    from drakegrasp.scene.cell import make_scene
    from drakegrasp.scene.meshcat_view import (draw_edge_model, draw_grasp, look_at_part, start_meshcat,
                                               write_static_html)

    meshcat = start_meshcat()
    scene = make_scene(Scenario(part="square-1", pose=PlanarPose(0.01, 0.0, 0.3)), meshcat=meshcat)
    example = get_example("square-1")
    model = edge_model_from_shape(example.shape, example.spacing)
    result = plan(model, PlannerParams(finger_radius=example.finger_radius,
                                       path_displacement=example.path_displacement))
    assert result.best is not None
    z = scene.cell.part_height
    draw_edge_model(meshcat, model, z=z, X_TF=scene.cell.X_TP)
    draw_grasp(meshcat, result.best, example.finger_radius, z=z, X_TF=scene.cell.X_TP)
    look_at_part(meshcat, scene.cell)
    return write_static_html(meshcat, tmp_path_factory.mktemp("meshcat") / "cell.html")


def test_static_html_is_self_contained(html_file):
    text = html_file.read_text()
    assert "<html" in text and "handle_command_bytearray" in text
    assert "<script src=" not in text.replace(" ", ""), "scripts are embedded, not fetched"


def test_headless_browser_draws_the_part_edges_and_grasp(html_file, tmp_path):
    import cv2

    browser = _browser()
    if browser is None:
        pytest.skip("no chromium on this machine (make system-deps installs it)")
    shot = tmp_path / "shot.png"
    subprocess.run([browser, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                    f"--window-size={SCREENSHOT_SIZE[0]},{SCREENSHOT_SIZE[1]}",
                    f"--virtual-time-budget={PAGE_TIME_BUDGET_MS}", f"--screenshot={shot}", html_file.as_uri()],
                   check=True, timeout=BROWSER_TIMEOUT, capture_output=True)
    image = cv2.imread(str(shot))[:, :, ::-1].astype(int)  # RGB
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    light_part = (r > 150) & (np.abs(r - g) < 20) & (np.abs(g - b) < 20)
    red = (r > 150) & (g < 90) & (b < 90)
    blue = (b > 150) & (r < 90)
    orange = (r > 180) & (g > 100) & (g < 200) & (b < 80)
    assert light_part.sum() >= MIN_PART_PIXELS
    for name, pixels in (("concave edge", red), ("non-concave edge", blue), ("fingertip", orange)):
        assert pixels.sum() >= MIN_PLAN_PIXELS, f"no {name} drawn"


def test_show_scenario_writes_html_with_the_camera_plan(tmp_path):
    from drakegrasp.scene.meshcat_view import show_scenario

    html = tmp_path / "show.html"
    _, plan = show_scenario(Scenario(part="square-2", pose=PlanarPose(0.0, 0.01, -0.2)), html=html)
    assert plan.camera.best is not None and html.stat().st_size > 100_000
