"""A suite end to end: local processes and a local Dask cluster give the same rows; the report adds
up; a failed run is a row; --resume does no work; the page renders with its plots."""

from __future__ import annotations

import json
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
  - image: broken.png
    pixel_size: 1.0e-4
"""


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("suite")
    (folder / "broken.png").write_bytes(b"not a png at all")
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
    assert main(["suite", str(suite_file), "--out", str(out), "--workers", "2", "--dask-local", "--no-progress"]) == 0
    assert rows(out) == rows(pool_run) and len(rows(out)) == 8


def test_the_report_adds_up_and_a_failed_run_is_a_row(pool_run):
    report = json.loads((pool_run / "report.json").read_text())
    lines = [json.loads(line) for line in rows(pool_run)]
    c = report["counts"]
    assert c["runs"] == len(lines) == 8
    assert c["failed"] + c["no_grasp"] + c["held"] + c["escaped"] + c["not_checked"] == c["runs"]
    assert sum(case["runs"] for case in report["cases"]) == c["runs"]
    failed = [r for r in lines if r["error"]]
    assert len(failed) == 1 and failed[0]["kind"] == "image" and "broken.png" in failed[0]["error"]
    m = report["agreement"]
    judged = m["immobilizing_held"] + m["immobilizing_escaped"] + m["rejected_held"] + m["rejected_escaped"]
    assert judged == c["held"] + c["escaped"] - sum(r.get("planner_on_true_outline") is None and r.get("simulation")
                                                   is not None for r in lines)
    assert report["cases"][0]["success_rate"] == 1.0  # square-3's best grasp holds
    assert {"drakegrasp", "python", "numpy"} <= set(report["versions"])


def test_resume_does_no_work_and_only_repeats_one_run(suite_file, pool_run, capsys):
    from drakegrasp.cli import main

    before = (pool_run / "results.jsonl").read_text()
    assert main(["suite", str(suite_file), "--out", str(pool_run), "--resume", "--no-progress"]) == 0
    assert "0 runs done, 8 already there" in capsys.readouterr().out
    assert (pool_run / "results.jsonl").read_text() == before


def test_the_page_renders_with_its_plots(pool_run, tmp_path):
    import cv2

    page = (pool_run / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 3 and "<script" not in page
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
