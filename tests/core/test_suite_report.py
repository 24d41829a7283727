"""The suite report's pure parts on synthetic rows: outcomes, the worst runs, success against each
camera error, and the media step (with a stand-in for the Drake run) and its embedding."""

from __future__ import annotations

import base64
import html
import json
import re

import pytest

from drakegrasp.suites.folder import MEDIA, MEDIA_MANIFEST as MANIFEST, SuiteFolder, identity
from drakegrasp.suites.media import make_media
from drakegrasp.suites.report import build_report, outcome, row_digest, success_by_error, worst_runs
from drakegrasp.suites.spec import load_suite


def row(i, verdict="immobilized", peak=1e-4, best=True, error=None, errors=None, noise=None, case=0):
    sim = None if verdict is None else {"verdict": verdict, "disturbances": [{"peak_displacement": peak}],
                                        "settle": {"displacement": 0.0}, "escaped_during": None}
    out = {"id": f"{case:03d}-{i:04d}", "case": case, "kind": "part", "target": "part1", "error": error,
           "plan": None if error else {"best": {"quality": 0.9} if best else None},
           "simulation": sim if best and not error else None, "camera_noise": noise or {}}
    if errors is not None:
        out["camera_errors"] = errors
    return out


def test_outcomes_and_the_worst_runs_come_in_their_order():
    rows = [row(0, peak=1e-3), row(1, "mobile", peak=5e-3), row(2, best=False), row(3, error="ImageError: x"),
            row(4, peak=2e-3), row(5, "mobile", peak=9e-3), row(6, verdict=None), row(7, "not simulated")]
    assert [outcome(r) for r in rows] == ["held", "escaped", "no_grasp", "failed", "held", "escaped", "not_checked",
                                          "not_simulated"]
    assert [r["id"][-1] for r in worst_runs(rows, 10)] == ["5", "1", "2", "3", "7", "6", "4", "0"]
    assert [r["id"][-1] for r in worst_runs(rows, 2)] == ["5", "1"]
    assert worst_runs(rows, 0) == []


def test_success_falls_with_an_error_binned_over_the_runs_that_drew_it():
    noise = {"height_error": 0.005, "pixel_sigma": 2.0}
    drawn = [0.0001, -0.0019, 0.0021, -0.0035, 0.004, 0.0011, -0.0002, 0.0039]
    held = [True, True, True, False, False, False, True, False]
    rows = [row(i, "immobilized" if h else "mobile",
                errors={"height_error": v, "pixel_sigma": 2.0, "yaw_error": 0.0, "exposure": 0.0},
                noise=noise) for i, (v, h) in enumerate(zip(drawn, held))]
    rows.append(row(8, error="RuntimeError: late", errors={"height_error": 0.0031, "pixel_sigma": 2.0}, noise=noise))
    rows.append(row(9, noise=noise))  # failed before drawing: no errors recorded, not counted
    rows.append(row(10, errors={"height_error": 0.0, "pixel_sigma": 0.0}, noise={}))  # drew nothing: the baseline
    rows.append(row(11, "mobile", errors={"height_error": 0.0, "pixel_sigma": 0.0}, noise={"yaw_error": 0.0}))
    out = success_by_error(rows, bins=4)
    assert set(out) == {"height_error", "pixel_sigma"}  # yaw and exposure: no run had a sigma for them
    baseline, *bins = out["height_error"]["bins"]
    assert out["height_error"]["unit"] == "m"
    assert baseline == {"bin_low": 0.0, "bin_high": 0.0, "n": 2, "held": 1, "rate": 0.5, "error_free": True}
    assert [b["n"] for b in bins] == [2, 2, 1, 4]  # |v| in [0, 1), [1, 2), [2, 3), [3, 4] mm
    assert sum(b["n"] for b in bins) == 9  # every run that drew it, the late failure too
    assert [b["held"] for b in bins] == [2, 1, 1, 0]
    assert [b["rate"] for b in bins] == [1.0, 0.5, 1.0, 0.0]
    assert not any(b["error_free"] for b in bins)
    assert bins[0]["bin_low"] == 0.0 and bins[-1]["bin_high"] == pytest.approx(0.004)
    assert all(a["bin_high"] == pytest.approx(b["bin_low"]) for a, b in zip(bins, bins[1:]))
    fixed_baseline, *fixed = out["pixel_sigma"]["bins"]
    assert fixed_baseline == baseline  # the same runs, whichever error
    assert sum(b["n"] for b in fixed) == 9 and fixed[-1]["n"] == 9 and fixed[-1]["rate"] == pytest.approx(4 / 9)
    assert [b["rate"] for b in fixed[:-1]] == [None] * 3


def test_without_error_free_runs_the_baseline_bin_is_there_and_empty():
    rows = [row(i, errors={"xy_error": 0.001 * i, "x_error": 0.001 * i}, noise={"xy_error": 0.002}) for i in range(3)]
    baseline = success_by_error(rows)["x_error"]["bins"][0]
    assert baseline["error_free"] and (baseline["n"], baseline["held"], baseline["rate"]) == (0, 0, None)


def test_the_error_plot_draws_the_baseline_first():
    from drakegrasp.suites.report import _error_figure

    rows = [row(i, errors={"yaw_error": 0.002 * i}, noise={"yaw_error": 0.004} if i else {}) for i in range(4)]
    by_error = success_by_error(rows, bins=2)
    ax = _error_figure(by_error).axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["none", "0-3", "3-6"]  # mrad
    assert ax.get_xlabel() == "|yaw_error| (mrad)"
    bars = ax.patches
    assert len(bars) == 3 and bars[0].get_x() < bars[1].get_x() and bars[0].get_height() == 1.0


def test_cases_are_described_in_words_and_units_people_read():
    from drakegrasp.suites.report import describe_case

    assert describe_case({"part": "part1", "poses": 4, "camera_noise": {
        "pixel_sigma": 2.0, "blur_sigma": 0.5, "exposure": 0.1, "height_error": 0.005, "xy_error": 0.0005,
        "yaw_error": 0.002, "focal_error": 0.002}}) == (
        "part part1, 4 poses; camera errors (sigma): pixel 2 grey levels, blur 0.5 px, exposure 10 %, "
        "height 5 mm, xy 0.5 mm, yaw 2 mrad, focal 0.2 %")
    assert describe_case({"part": "part2"}) == "part part2, 1 pose; no camera error"
    assert describe_case({"example": "square-2", "settings": {"spacing": 0.0008, "fingers": 4}}) == \
        "example square-2; spacing 0.8 mm, fingers 4"
    assert describe_case({"image": "parts/bracket.png", "pixel_size": 0.00025}) == \
        "image parts/bracket.png, pixel 0.25 mm"
    assert describe_case({"outline": "parts/bracket.dxf", "units": "mm"}) == "outline parts/bracket.dxf in mm"
    assert describe_case({"shapes": {"generator": "random-notched", "count": 50}}) == "shapes random-notched x 50"


SUITE = """
name: fake
seed: 1
media: 2
cases:
  - part: part1
    poses: 3
    camera_noise: {height_error: 0.005}
"""
PNG = base64.b64decode("iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg==")


@pytest.fixture
def suite(tmp_path):
    path = tmp_path / "fake.yaml"
    path.write_text(SUITE)
    spec = load_suite(str(path))
    folder = SuiteFolder(str(tmp_path / "out"), identity(spec))
    folder.claim("fresh", overwrite=False)
    rows = [row(0, peak=1e-4, errors={"height_error": 0.001}, noise={"height_error": 0.005}),
            row(1, "mobile", peak=3e-3, errors={"height_error": 0.004}, noise={"height_error": 0.005}),
            row(2, peak=2e-3, errors={"height_error": 0.002}, noise={"height_error": 0.005})]
    write_rows(folder, rows)
    yield spec, folder, {r["id"]: r for r in rows}
    folder.release()


def write_rows(folder, rows):
    """The rows as the runner writes them, afresh."""
    writer = folder.writer(fresh=True)
    for r in rows:
        writer.write(r, {"run": 0.5})
    writer.close()


def capturer(rows, calls):
    def capture(run):
        calls.append(run.id)
        return {"row": rows[run.id], "seconds": 0.25,
                "files": {"input.png": PNG, "plan.png": PNG,
                          "recording.html": f"<html><script>var run = '{run.id}' && 1;</script></html>"}}
    return capture


def test_media_of_the_worst_runs_are_made_once_and_embedded(suite):
    spec, folder, rows = suite
    out = folder.path
    calls = []
    first = make_media(spec, folder, capturer(rows, calls))
    assert calls == ["000-0001", "000-0002"] and first["captured"] == 2 and first["kept"] == 0
    manifest = json.loads((out / MEDIA / "000-0001" / MANIFEST).read_text())
    assert manifest["row_digest"] == row_digest(rows["000-0001"]) and manifest["reproduced"] is True
    again = make_media(spec, folder, capturer(rows, calls))  # a resumed suite: nothing to do
    assert calls == ["000-0001", "000-0002"] and again["captured"] == 0 and again["kept"] == 2
    report = build_report(spec, folder)
    media = {w["id"]: w["media"] for w in report["worst_runs"]}
    assert media["000-0000"] is None and media["000-0001"]["files"]["plan.png"] == "media/000-0001/plan.png"
    assert report["timings_s"]["media_runs"] == 2 and report["timings_s"]["total_media"] == 0.5
    page = (out / "report.html").read_text()
    assert "<script" not in page  # the recordings are inside srcdoc attributes, escaped
    images = re.findall(r"<img class='media'[^>]*src='data:image/png;base64,([^']+)'", page)
    assert len(images) == 4 and all(base64.b64decode(i) == PNG for i in images)
    frames = [html.unescape(f) for f in re.findall(r'srcdoc="([^"]*)"', page)]
    assert frames == [f"<html><script>var run = '{i}' && 1;</script></html>" for i in ("000-0001", "000-0002")]
    assert "data:image/png;base64," in page and page.count("<img class='plot'") == 4
    assert "<td>part part1, 3 poses; camera errors (sigma): height 5 mm</td>" in page
    assert "{&quot;" not in page  # no case as a raw dict
    assert report["cases"][0]["description"] == "part part1, 3 poses; camera errors (sigma): height 5 mm"
    assert report["success_by_error"]["height_error"]["bins"][0]["error_free"]
    off = build_report(spec, folder, media=False)
    assert all(w["media"] is None for w in off["worst_runs"]) and "srcdoc" not in (out / "report.html").read_text()


def test_media_follow_the_rows_and_fewer_worst_runs_remove_the_rest(suite, tmp_path):
    spec, folder, rows = suite
    out = folder.path
    calls = []
    make_media(spec, folder, capturer(rows, calls))
    changed = dict(rows["000-0002"], plan={"best": {"quality": 0.5}})
    rows["000-0002"] = changed
    write_rows(folder, rows.values())
    make_media(spec, folder, capturer(rows, calls))
    assert calls == ["000-0001", "000-0002", "000-0002"]  # only the changed row is repeated
    make_media(spec, folder, capturer(rows, calls), count=1)
    assert sorted(p.name for p in (out / MEDIA).iterdir()) == ["000-0001"]
    lying = dict(rows)
    lying["000-0001"] = dict(rows["000-0001"], error="RuntimeError: not the same")
    (out / MEDIA / "000-0001" / MANIFEST).unlink()
    make_media(spec, folder, capturer(lying, calls), count=1)
    report = build_report(spec, folder)
    assert report["worst_runs"][0]["media"]["reproduced"] is False
    assert "did not give the same row" in (out / "report.html").read_text()


def test_a_part_that_escaped_at_once_is_the_worst_and_valid_json(suite):
    spec, folder, rows = suite
    out = folder.path
    gone = dict(rows["000-0000"], simulation={"verdict": "mobile", "disturbances": [], "settle": {},
                                              "escaped_during": "settling"})
    write_rows(folder, [gone, rows["000-0001"]])
    report = build_report(spec, folder, media=False)
    assert [(w["id"], w["largest_displacement"]) for w in report["worst_runs"]] == [("000-0000", None),
                                                                                 ("000-0001", 3e-3)]
    json.loads((out / "report.json").read_text(), parse_constant=lambda c: pytest.fail(f"{c} in report.json"))
    assert "(escaped at once)" in (out / "report.html").read_text()


def test_runs_that_could_not_be_simulated_are_counted_apart(suite):
    spec, folder, rows = suite
    judged = {k: dict(r, planner_on_true_outline="immobilizing") for k, r in rows.items()}
    unsimulated = dict(judged["000-0002"], simulation={"verdict": "not simulated",
                                                       "reason": "the contact simulation did not converge"})
    write_rows(folder, [judged["000-0000"], judged["000-0001"], unsimulated])
    report = build_report(spec, folder, media=False)
    c = report["counts"]
    assert (c["held"], c["escaped"], c["not_simulated"], c["failed"], c["not_checked"]) == (1, 1, 1, 0, 0)
    assert report["cases"][0]["not_simulated"] == 1 and report["cases"][0]["success_rate"] == pytest.approx(1 / 3)
    m = report["agreement"]  # the unsimulated run is no evidence for or against the planner
    assert (m["immobilizing_held"], m["immobilizing_escaped"], m["rate"]) == (1, 1, 0.5)


def test_the_suite_names_how_many_runs_get_media(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("cases: [{example: disc}]")
    assert load_suite(str(path)).media == 3
    path.write_text("media: 0\ncases: [{example: disc}]")
    assert load_suite(str(path)).media == 0
    for bad in ("-1", "1.5", "lots"):
        path.write_text(f"media: {bad}\ncases: [{{example: disc}}]")
        with pytest.raises(Exception, match="media") as caught:
            load_suite(str(path))
        assert "\n" not in str(caught.value)


def test_the_media_step_draws_the_plan_plot_from_the_run_s_data(suite):
    """A capture returns the plan plot's data (the Drake layer draws no figure); the media step
    draws it into plan.png on the worker, and adds the drawing's time to the media's."""
    import cv2
    import numpy as np

    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import plan
    from drakegrasp.suites.media import draw_plots

    spec, folder, rows = suite
    inp = load_planning_input(example="square-2")
    result = plan(inp.model, inp.planner_params)
    assert result.best is not None

    def capture(run):
        return {"row": rows[run.id], "seconds": 0.25, "files": {"input.png": PNG},
                "plots": {"plan.png": {"kind": "plan", "model": inp.model, "result": result, "title": run.id}}}

    drawn = draw_plots(capture(spec.runs[0]))
    assert "plots" not in drawn and drawn["seconds"] > 0.25 and drawn["files"]["input.png"] == PNG
    image = cv2.imdecode(np.frombuffer(drawn["files"]["plan.png"], np.uint8), cv2.IMREAD_COLOR)
    assert image.shape[0] > 200 and image.shape[1] > 400 and image.std() > 10  # a figure, not a blank
    summary = make_media(spec, folder, capture)
    assert summary["captured"] == 2
    for run_id in ("000-0001", "000-0002"):
        assert (folder.path / MEDIA / run_id / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert json.loads((folder.path / MEDIA / run_id / MANIFEST).read_text())["files"] == ["input.png", "plan.png"]
    outline = draw_plots({"row": {}, "files": {}, "seconds": 0.0,
                          "plots": {"input.png": {"kind": "outline", "model": inp.model, "title": "square-2"}}})
    image = cv2.imdecode(np.frombuffer(outline["files"]["input.png"], np.uint8), cv2.IMREAD_COLOR)
    assert image.shape[0] > 200 and image.std() > 10 and "plots" not in outline
    with pytest.raises(ValueError, match="unknown kind"):
        draw_plots({"row": {}, "files": {}, "seconds": 0.0, "plots": {"x.png": {"kind": "pie"}}})
