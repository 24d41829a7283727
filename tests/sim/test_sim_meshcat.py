"""Meshcat: the cell, the edge model and the best grasp, exported as one static HTML file and rendered headless."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from drakegrasp.cell.scenario import PlanarPose, Scenario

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
    from drakegrasp.geometry.edges import edge_model_from_shape
    from drakegrasp.catalog import get_example
    from drakegrasp.planning import plan
    from drakegrasp.cell.station import make_station
    from drakegrasp.viz.meshcat import (draw_edge_model, draw_grasp, look_at_part, publish_default_state,
                                        start_meshcat, write_static_html)

    meshcat = start_meshcat()
    scene = make_station(Scenario(part="square-1", pose=PlanarPose(0.01, 0.0, 0.3)), meshcat=meshcat)
    publish_default_state(scene)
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


def meshcat_commands(text: str) -> list[dict]:
    """The Meshcat commands embedded in a static HTML page (base64 msgpack blobs), decoded."""
    import base64
    import re

    import msgpack

    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", text)
    return [msgpack.unpackb(base64.b64decode(b), ext_hook=lambda code, data: (code, data), strict_map_key=False)
            for b in blobs]


def transforms(commands: list[dict]) -> dict[str, np.ndarray]:
    """Path -> the last 4 x 4 transform set on it."""
    return {c["path"]: np.array(c["matrix"], float).reshape(4, 4).T for c in commands
            if c.get("type") == "set_transform"}


def test_static_html_is_self_contained(html_file):
    text = html_file.read_text()
    assert "<html" in text and "handle_command_bytearray" in text
    assert "<script src=" not in text.replace(" ", ""), "scripts are embedded, not fetched"


def test_the_page_holds_the_part_where_it_lies_and_the_grasp_where_it_was_planned(tmp_path):
    """Decode the page's commands: the part's visual at X_TP, one fingertip disc at each grasp point."""
    from drakegrasp.viz.meshcat import EDGES_PATH, GRASP_PATH, show_scenario

    html = tmp_path / "show.html"
    scenario = Scenario(part="square-2", pose=PlanarPose(0.0, 0.01, -0.2))
    _, plan = show_scenario(scenario, html=html)
    commands = meshcat_commands(html.read_text())
    objects = {c["path"] for c in commands if c.get("type") == "set_object"}
    poses = transforms(commands)
    assert any(p.startswith("/drake/illustration/square-2/part/") for p in objects), "the part is not drawn"
    np.testing.assert_allclose(poses["/drake/illustration/square-2/part"], plan.view.X_TP, atol=1e-9)
    best = plan.camera.best
    assert best is not None and f"{GRASP_PATH}/polygon" in objects
    for i, finger in enumerate(best.fingers):
        assert f"{GRASP_PATH}/fingertip{i}" in objects
        np.testing.assert_allclose(poses[f"{GRASP_PATH}/fingertip{i}"][:2, 3], finger.grasp_point, atol=1e-9)
    assert f"{GRASP_PATH}/fingertip{len(best.fingers)}" not in objects
    # every line on the page is under a path whose name says what it draws; no grid or axes
    lines = {c["path"] for c in commands if c.get("type") == "set_object"
             and c["object"].get("object", {}).get("type") in ("Line", "LineSegments")}
    assert any(p.startswith(EDGES_PATH + "/") for p in lines) and f"{GRASP_PATH}/polygon" in lines
    assert all(p.startswith((EDGES_PATH + "/", GRASP_PATH + "/")) for p in lines), sorted(lines)
    visible = properties(commands, "visible")
    assert visible.get("/Grid") is False and visible.get("/Axes") is False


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


def camera_of(commands: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(position, target) of Meshcat's camera in the world frame, as a page sets it. Meshcat holds
    both in three.js's y-up frame, (x, z, -y) of the world's."""
    position = [c["value"] for c in commands if c.get("type") == "set_property"
                and c["path"] == "/Cameras/default/rotated/<object>" and c["property"] == "position"]
    target = [c["value"] for c in commands if c.get("type") == "set_target"]
    assert position and target, "the page does not set the camera"
    to_world = lambda v: np.array([v[0], -v[2], v[1]], float)  # noqa: E731
    return to_world(position[-1]), to_world(target[-1])


def properties(commands: list[dict], name: str) -> dict:
    """Path -> the last value of property ``name`` set on it (outside the animation)."""
    return {c["path"]: c["value"] for c in commands if c.get("type") == "set_property" and c["property"] == name}


def screenshot(html, tmp_path, name: str):
    import cv2

    browser = _browser()
    if browser is None:
        pytest.skip("no chromium on this machine (make system-deps installs it)")
    shot = tmp_path / f"{name}.png"
    subprocess.run([browser, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                    f"--window-size={SCREENSHOT_SIZE[0]},{SCREENSHOT_SIZE[1]}",
                    f"--virtual-time-budget={PAGE_TIME_BUDGET_MS}", f"--screenshot={shot}", html.as_uri()],
                   check=True, timeout=BROWSER_TIMEOUT, capture_output=True)
    return cv2.imread(str(shot))[40:, :, ::-1].astype(int)  # RGB, below Meshcat's control bar


#: Least number of screenshot pixels of the (light) part in a framed view of square-1 (20 mm);
#: Meshcat's own default camera, about 3 m off, shows it (and the sky between the table's legs) on far fewer.
MIN_FRAMED_PART_PIXELS = 3000
#: How many times more of the part a framed view shows than Meshcat's default one.
MIN_FRAMING_GAIN = 5
#: A palm pose over square-1 as execution plans it (m): the palm's flange 0.1 m over the table.
PALM_HEIGHT = 0.1


def test_a_recording_of_the_cell_opens_framed_on_the_part_and_keeps_it_in_the_page(tmp_path):
    from drakegrasp.cell.station import make_station
    from drakegrasp.sim.recording import CONTACT_FORCES_PATH, frame_cell, part_bounds_T
    from drakegrasp.viz.meshcat import publish_default_state, start_meshcat, write_static_html

    pages = {}
    for framed in (False, True):
        meshcat = start_meshcat()
        station = make_station(Scenario(part="square-1", pose=PlanarPose(0.01, -0.005, 0.3)), meshcat=meshcat)
        publish_default_state(station)
        meshcat.StartRecording()
        X_TH = np.eye(4)
        X_TH[:3, 3] = [0.01, -0.005, PALM_HEIGHT]
        if framed:
            frame_cell(meshcat, station.cell, X_TH, recording=True)
        meshcat.StopRecording()
        meshcat.PublishRecording()
        pages[framed] = write_static_html(meshcat, tmp_path / f"framed-{framed}.html")
    commands = meshcat_commands(pages[True].read_text())
    eye, target = camera_of(commands)
    x0, y0, x1, y1 = part_bounds_T(station.cell)
    assert x0 <= target[0] <= x1 and y0 <= target[1] <= y1 and 0.0 <= target[2] <= PALM_HEIGHT
    assert 0.05 < np.linalg.norm(eye - target) < 1.0
    assert eye[0] > target[0], "the camera is on the pedestal's side (the arm's mount is at -x)"
    visible = properties(commands, "visible")
    assert visible.get("/Grid") is False and visible.get("/Axes") is False
    animation = next(c for c in commands if c.get("type") == "set_animation")
    hidden = [track["keys"] for clip in animation["animations"] if clip["path"] == CONTACT_FORCES_PATH
              for track in clip["clip"]["tracks"] if track["name"] == ".visible"]
    assert hidden and [k["value"] for k in hidden[0]] == [False], "the contact force arrows are not hidden"
    part_pixels = {framed: light_islands(screenshot(page, tmp_path, f"framed-{framed}"))
                   for framed, page in pages.items()}
    assert part_pixels[True] >= MIN_FRAMED_PART_PIXELS, part_pixels
    assert part_pixels[True] >= MIN_FRAMING_GAIN * part_pixels[False], part_pixels


def light_islands(image) -> int:
    """Pixels of the light grey regions that do not touch the screenshot's border: the part on the
    dark table (Meshcat's light background reaches the border)."""
    import cv2

    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    light = ((r > 150) & (np.abs(r - g) < 20) & (np.abs(g - b) < 20)).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(light, connectivity=8)
    h, w = light.shape
    total = 0
    for k in range(1, count):
        x, y, dx, dy, area = stats[k]
        if x > 0 and y > 0 and x + dx < w and y + dy < h:
            total += int(area)
    return total
