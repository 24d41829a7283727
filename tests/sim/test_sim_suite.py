"""A suite end to end: local processes and a local Dask cluster give the same rows; the report adds
up; a failed run is a row; --resume does no work (media included); the page renders with its
plots; the worst runs' media are in the page: the palm camera's image, the plan plot and a
recording of the planar check that holds the part's geometry."""

from __future__ import annotations

import base64
import html
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

pytestmark = pytest.mark.sim

SUITE = """
name: small
seed: 11
verification: planar
cases:
  - example: square-3
  - example: triangle
  - shapes: {generator: random-notched, count: 5}
  - image: dark.png
    pixel_size: 1.0e-4
"""


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory):
    import cv2

    folder = tmp_path_factory.mktemp("suite")
    cv2.imwrite(str(folder / "dark.png"), np.zeros((40, 40), np.uint8))  # an image, of no part: the run fails
    path = folder / "small.yaml"
    path.write_text(SUITE)
    return path


@pytest.fixture(scope="module")
def pool_run(suite_file):
    from drakegrasp.cli import main

    out = suite_file.parent / "pool"
    assert main(["suite", str(suite_file), "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    return out


def rows(out) -> list[str]:
    return sorted((out / "results.jsonl").read_text().splitlines())


def test_the_pool_and_a_local_dask_cluster_give_the_same_rows(suite_file, pool_run):
    from drakegrasp.cli import main

    out = suite_file.parent / "dask"
    assert main(["suite", str(suite_file), "--out", str(out), "--workers", "2", "--dask-local", "--no-progress",
                 "--no-media"]) == 0
    assert rows(out) == rows(pool_run) and len(rows(out)) == 8
    assert not (out / "media").exists() and "srcdoc" not in (out / "report.html").read_text()


def test_the_report_adds_up_and_a_failed_run_is_a_row(pool_run):
    report = json.loads((pool_run / "report.json").read_text())
    lines = [json.loads(line) for line in rows(pool_run)]
    c = report["counts"]
    assert c["runs"] == len(lines) == 8
    assert c["failed"] + c["no_grasp"] + c["held"] + c["escaped"] + c["not_checked"] == c["runs"]
    assert sum(case["runs"] for case in report["cases"]) == c["runs"]
    failed = [r for r in lines if r["error"]]
    assert len(failed) == 1 and failed[0]["kind"] == "image" and "single grey level" in failed[0]["error"]
    m = report["agreement"]
    judged = m["immobilizing_held"] + m["immobilizing_escaped"] + m["rejected_held"] + m["rejected_escaped"]
    assert judged == c["held"] + c["escaped"] - sum(r.get("planner_on_true_outline") is None and r.get("simulation")
                                                   is not None for r in lines)
    assert report["cases"][0]["success_rate"] == 1.0  # square-3's best grasp holds
    assert {"drakegrasp", "python", "numpy"} <= set(report["versions"])


def test_resume_does_no_work_and_only_repeats_one_run(suite_file, pool_run, capsys):
    from drakegrasp.cli import main

    before = (pool_run / "results.jsonl").read_text()
    manifests = {p: p.read_text() for p in (pool_run / "media").glob("*/media.json")}
    assert len(manifests) == 3
    assert main(["suite", str(suite_file), "--out", str(pool_run), "--resume", "--no-progress"]) == 0
    said = capsys.readouterr().out
    assert "0 runs done, 8 already there" in said and "media of 0 runs made" in said and "3 already there" in said
    assert (pool_run / "results.jsonl").read_text() == before
    assert {p: p.read_text() for p in (pool_run / "media").glob("*/media.json")} == manifests


def test_the_page_renders_with_its_plots(pool_run, tmp_path):
    import cv2

    page = (pool_run / "report.html").read_text()
    assert page.count("<img class='plot'") == 3 and "<script" not in page  # no camera run: no error plot
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("no chromium on this machine (make system-deps installs it)")
    shot = tmp_path / "page.png"
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--window-size=1000,2400",
                    f"--screenshot={shot}", (pool_run / "report.html").as_uri()], check=True, timeout=120,
                   capture_output=True)
    image = cv2.imread(str(shot))
    green = (image[..., 1] > 120) & (image[..., 0] < 90) & (image[..., 2] < 90)  # the success bars
    assert green.sum() > 500


MEDIA_SUITE = """
name: media
seed: 4
media: 1
cases:
  - part: part1
    poses: 1
    camera_noise: {pixel_sigma: 3.0, height_error: 0.004, yaw_error: 0.01}
"""


@pytest.fixture(scope="module")
def media_run(tmp_path_factory):
    from drakegrasp.cli import main

    folder = tmp_path_factory.mktemp("media")
    (folder / "media.yaml").write_text(MEDIA_SUITE)
    out = folder / "out"
    assert main(["suite", str(folder / "media.yaml"), "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    return out


def test_the_worst_run_has_its_camera_image_plan_and_recording_in_the_page(media_run):
    import cv2

    from drakegrasp.catalog import get_example
    from drakegrasp.cell.scenario import CAMERA_HEIGHT, CAMERA_WIDTH

    report = json.loads((media_run / "report.json").read_text())
    worst = report["worst_runs"][0]
    assert worst["id"] == "000-0000" and worst["media"]["reproduced"] is True
    page = (media_run / "report.html").read_text()
    section = page[page.index("<section id='media-000-0000'>"):]
    images = re.findall(r"<img class='media' alt='([^']*)' src='data:image/png;base64,([^']+)'", section)
    assert [alt for alt, _ in images] == ["image the planner got of 000-0000", "plan of 000-0000"]
    camera = cv2.imdecode(np.frombuffer(base64.b64decode(images[0][1]), np.uint8), cv2.IMREAD_UNCHANGED)
    assert camera.shape == (CAMERA_HEIGHT, CAMERA_WIDTH)  # the grey image the vision got
    assert 40 < float(camera.std())  # a bright part on the black table, not an empty frame
    plan = cv2.imdecode(np.frombuffer(base64.b64decode(images[1][1]), np.uint8), cv2.IMREAD_COLOR)
    assert plan.shape[0] > 200 and plan.shape[1] > 400
    recording = html.unescape(re.search(r'srcdoc="([^"]*)"', section).group(1))
    assert recording == (media_run / "media" / "000-0000" / "recording.html").read_text()
    part = [c for c in meshcat_commands(recording) if c.get("type") == "set_object"
            and c["path"].endswith("/part1/part/part1/collision")]
    assert len(part) == 1
    position = part[0]["object"]["geometries"][0]["data"]["attributes"]["position"]
    vertices = np.frombuffer(position["array"].data, np.float32).reshape(-1, 3)
    x0, y0, x1, y1 = get_example("part1").shape.polygon(1e-3).bounds
    assert np.allclose(vertices[:, :2].min(axis=0), [x0, y0], atol=1e-4)
    assert np.allclose(vertices[:, :2].max(axis=0), [x1, y1], atol=1e-4)
    animated = [c for c in meshcat_commands(recording) if c.get("type") == "set_animation"]
    assert any(a["path"].endswith("/part1/part") for a in animated[0]["animations"])
    from test_sim_meshcat import camera_of

    _, target = camera_of(meshcat_commands(recording))  # the recording opens on the grasp, over the part
    assert x0 <= target[0] <= x1 and y0 <= target[1] <= y1
    assert set(report["success_by_error"]) == {"pixel_sigma", "height_error", "yaw_error"}
    assert all(e["bins"][0]["error_free"] for e in report["success_by_error"].values())  # the baseline first
    assert page.count("<img class='plot'") == 4


def meshcat_commands(page: str) -> list[dict]:
    """The commands a Meshcat static page replays (msgpack, base64 in data URIs)."""
    import msgpack

    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', page)
    return [msgpack.unpackb(base64.b64decode(b), strict_map_key=False) for b in blobs]


def test_a_planar_check_with_a_meshcat_gives_the_same_verdict():
    from pydrake.geometry import Meshcat

    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import plan
    from drakegrasp.sim.planar_check import PlanarCheck, part_body
    from drakegrasp.verification.ranking import ranked

    inp = load_planning_input(example="triangle")
    geometry, _ = ranked(plan(inp.model, inp.planner_params), 1)[0]
    body = part_body(inp.model, inp.example)
    radius, n = inp.planner_params.finger_radius, inp.planner_params.n_fingers
    plain = PlanarCheck(body, radius, n).check(geometry).to_dict()
    meshcat = Meshcat()
    seen = PlanarCheck(body, radius, n, meshcat=meshcat).check(geometry).to_dict()
    for key in ("wall_time_s", "cpu_time_s"):
        plain.pop(key), seen.pop(key)
    assert seen == plain
    frames = [c for c in meshcat_commands(meshcat.StaticHtml()) if c.get("type") == "set_animation"]
    assert len(frames) == 1 and len(frames[0]["animations"]) == n + 1  # the fingertips and the part


def test_a_full_run_executes_the_grasp_in_the_cell(tmp_path):
    """``verification: full``: a part at its drawn pose, planned through a camera whose believed
    pose is off by the drawn errors, executed, lifted, loaded and shaken; the row records the
    execution and the full check."""
    from drakegrasp.sim.suite_run import run_one
    from drakegrasp.suites.spec import load_suite

    path = tmp_path / "full.yaml"
    path.write_text("name: full\nseed: 5\nverification: full\ncases:\n"
                    "  - part: square-2\n    camera_noise: {xy_error: 0.0005, yaw_error: 0.002}\n")
    spec = load_suite(str(path)).runs[0]
    row = run_one(spec)
    assert row["error"] is None, row
    assert row["execution"]["executable"] and row["camera_errors"]["x_error"] != 0.0
    touch = row["execution"]["touch"]  # 4.5 g, touched at a fifth of its weight, and not pushed away
    assert touch["correction_applied"] == "yes" and touch["part_shift"] < 2e-5, touch
    sim = row["simulation"]
    assert sim["verdict"] == "immobilized" and sim["lift"]["lifted"] is True, sim.get("reasons")
    assert {d["kind"] for d in sim["phases"]} == {"force", "torque", "vertical force", "tilt", "shake"}
    assert "wall_time_s" not in sim and row["timings_s"]["simulation_wall_time_s"] > 0
