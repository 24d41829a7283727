"""The benchmarks that need Drake: the palm camera images they render, the pipeline command on
its rendered image, the planar check's timing."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.sim

DATA = Path(__file__).resolve().parents[1] / "data" / "vision"
#: Fraction of pixels of a rendered grey image that may differ from the stored one, and by how many
#: grey levels: the station renders one sample per pixel outside its supersampling window now,
#: which moves a few edge samples (part1-a: 115 of 1.2 M pixels, by at most 7 levels).
MAX_DIFFERING_PIXELS = 1e-3
MAX_LEVEL_DIFFERENCE = 15
#: Fraction of the depth image that may differ (the part's outline, where a pixel sees the part
#: or the table; part1-a: 0.3 %).
MAX_DIFFERING_DEPTH = 0.01
#: Largest distance between the edge points of the rendered and the stored image's edge models,
#: in pixels' footprints on the part's top (part1-a: 0.009).
MAX_POINT_OFFSET_PX = 0.05


@pytest.mark.parametrize("name", ["part1-a", "square-1"])
def test_the_rendered_images_are_the_stored_ones(name):
    """What the benchmarks render is what tests/data/vision/make_images.py stored: the same
    metadata and command line flags, the same image up to a few edge pixels, the same edge model."""
    from drakegrasp.benchmarks.images import palm_image
    from drakegrasp.benchmarks.vision import compare_models, vision_inputs
    from drakegrasp.vision import edge_model_from_image

    rendered, stored = palm_image(name), palm_image(name, DATA)
    assert set(stored) - set(rendered) == {"image", "depth"}  # the stored files' names
    assert {k: v for k, v in rendered.items() if k not in ("grey", "depth_image")} == \
        {k: v for k, v in stored.items() if k not in ("grey", "depth_image", "image", "depth")}
    levels = np.abs(rendered["grey"].astype(int) - stored["grey"])
    assert np.count_nonzero(levels) <= MAX_DIFFERING_PIXELS * levels.size and levels.max() <= MAX_LEVEL_DIFFERENCE
    assert ("depth_image" in rendered) == ("depth_image" in stored) == name.startswith("part")
    if "depth_image" in stored:
        differ = rendered["depth_image"] != stored["depth_image"]
        assert np.count_nonzero(differ) <= MAX_DIFFERING_DEPTH * differ.size
    models = compare_models(edge_model_from_image(*vision_inputs(rendered)),
                            edge_model_from_image(*vision_inputs(stored)))
    footprint = rendered["camera_height_above_top"] / rendered["intrinsics"]["fx"]
    assert models["same_structure"] and models["max_difference"]["points_m"] <= MAX_POINT_OFFSET_PX * footprint


def test_the_pipeline_command_plans_what_a_plain_plan_plans_on_its_rendered_image(capsys):
    from drakegrasp.cli import main

    code = main(["bench", "--pipeline", "--json", "--repeats", "1"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0
    assert report["name"] == "part1-a" and report["same_plan"] is True and report["executable"] is True
    assert report["n_potential"] > 1e7 and report["n_immobilizing"] > 0  # part1: about 2.9e7 candidates
    assert set(report["stages_s"]) == {"vision", "planning", "grasps", "execution_planning"}
    assert report["total_s"] >= sum(report["stages_s"].values()) * (1 - 1e-9)


def test_the_planar_check_timing_checks_the_best_grasps_of_the_shape():
    """square-1's best grasp: the verdict a check of it gives, a wall time within the call's."""
    from drakegrasp.benchmarks.planar_check import summary_lines, time_planar_check

    t = time.perf_counter()
    report = time_planar_check(("square-1",), n_grasps=1)
    wall = time.perf_counter() - t
    (r,) = report.values()
    assert list(report) == ["square-1"] and len(r["check_s"]) == len(r["verdicts"]) == 1
    assert r["verdicts"] == ["immobilized"]  # the planner's best grasp of square-1 holds
    assert 0 < r["build_s"] + r["median_s"] < wall and r["median_s"] == r["check_s"][0]
    assert 0 < r["time_step_s"] < r["sim_time_s"]  # a check is many steps of the plant
    assert summary_lines(report)[0].startswith("square-1 ")
