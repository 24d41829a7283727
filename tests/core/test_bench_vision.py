"""The vision benchmark (drakegrasp.benchmarks.vision, .images, .processes) on the stored palm
camera images of tests/data/vision (no Drake; the benchmark's own renders are checked in
tests/sim/test_sim_bench.py). No timing asserted beyond what a clock must satisfy."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "vision"
PALM_IMAGES = sorted(p.stem for p in DATA.glob("*.json"))
#: Largest difference (m) of edge points between the two implementations (as test_vision_fast.py).
POSITION_TOLERANCE_M = 1e-12


def test_the_stored_images_are_read_with_their_depth_images():
    from drakegrasp.benchmarks.images import palm_image, palm_images

    images = palm_images(DATA)
    assert [m["name"] for m in images] == PALM_IMAGES
    for meta in images:
        k = meta["intrinsics"]
        assert meta["grey"].shape == (k["height"], k["width"])
        assert (meta.get("depth_image") is not None) == meta["part"].startswith("part")
    part1 = palm_image("part1-a", DATA)
    assert part1["depth_image"].shape == part1["grey"].shape and part1["depth_image"].dtype.name == "float32"


def test_a_missing_stored_image_is_named():
    from drakegrasp.benchmarks.images import palm_image
    from drakegrasp.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="'part9-z'"):
        palm_image("part9-z", DATA)


def test_the_vision_benchmark_reports_both_implementations_agreeing():
    """One round on every stored image, without the process runs."""
    from drakegrasp.benchmarks.vision import run_vision_bench, summary_lines

    report = run_vision_bench(repeats=1, folder=DATA, process_runs=0)
    assert [c["name"] for c in report["cases"]] == PALM_IMAGES
    assert report["processes"] == [] and isinstance(report["all_identical"], bool)
    for case in report["cases"]:
        assert case["same_structure"] and case["fast_s"] > 0 and case["readable_s"] > 0
        assert case["max_difference"]["points_m"] <= POSITION_TOLERANCE_M
    assert len(summary_lines(report)) == len(PALM_IMAGES)


@pytest.mark.slow
def test_the_vision_benchmark_times_plan_as_a_process():
    """The process plans the image with the image's own settings (the count of a plan made here
    from the metadata, not from the command), and its times are wall times of real processes."""
    from drakegrasp.benchmarks.images import palm_image
    from drakegrasp.benchmarks.processes import time_image_process
    from drakegrasp.config import PlannerParams, VisionParams
    from drakegrasp.planning import plan
    from drakegrasp.vision import ImageScale, edge_model_from_image

    meta = palm_image("part3-a", DATA)  # its settings differ from the planner's defaults
    t = time.perf_counter()
    result = time_image_process(meta, runs=1)
    wall = time.perf_counter() - t
    assert "error" not in result, result.get("error")
    k = meta["intrinsics"]
    scale = ImageScale.from_intrinsics(k["fx"], k["fy"], k["cx"], k["cy"], meta["camera_height_above_top"])
    model = edge_model_from_image(meta["grey"], scale, VisionParams(spacing=meta["spacing"]))
    expected = plan(model, PlannerParams(finger_radius=meta["finger_radius"],
                                         path_displacement=meta["path_displacement"]))
    assert result["n_potential"] == expected.n_potential > 0
    # three processes ran (one to fill the bytecode cache, one timed with it, one without):
    # the two timed ones fit in the call's wall time, and each holds the stages it reports
    assert result["process_s"] + result["process_inherited_env_s"] < wall
    stages = sum(v for v in result["timings_s"].values() if isinstance(v, (int, float)))
    assert {"vision", "grasp_points"} <= set(result["timings_s"])
    assert result["process_s"] > stages and result["process_inherited_env_s"] > stages
