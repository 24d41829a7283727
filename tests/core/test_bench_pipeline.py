"""The pipeline benchmark plans what a plain plan plans, and the vision's size sweep agrees (no timing
asserted), on the stored palm camera images of tests/data/vision (the command renders its own:
tests/sim/test_sim_bench.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drakegrasp.cli import main

DATA = Path(__file__).resolve().parents[1] / "data" / "vision"


def test_the_pipeline_bench_plans_what_a_plain_plan_plans_and_finds_finger_positions():
    from drakegrasp.benchmarks.pipeline import run_pipeline_bench

    report = run_pipeline_bench(1, folder=DATA)
    assert report["same_plan"] is True and report["executable"] is True
    assert report["n_potential"] > 1e7 and report["n_immobilizing"] > 0  # part1: about 2.9e7 candidates
    assert set(report["stages_s"]) == {"vision", "planning", "grasps", "execution_planning"}
    assert all(v > 0 for v in report["stages_s"].values())
    assert report["total_s"] >= max(report["stages_s"].values())


def test_same_plan_tells_a_different_plan_apart():
    from drakegrasp.benchmarks.pipeline import load_case, pipeline_inputs, run_pipeline, same_plan
    from drakegrasp.planning import plan

    inputs = pipeline_inputs(load_case(folder=DATA))
    run = run_pipeline(inputs)
    assert same_plan(run["plan"], plan(run["model"], inputs["planner_params"]))
    from dataclasses import replace

    other = plan(run["model"], replace(inputs["planner_params"], finger_radius=1.1 * inputs["planner_params"].finger_radius))
    assert not same_plan(run["plan"], other)


def test_the_depth_height_is_what_the_depth_image_sees_there():
    """Against the rule written with numpy arrays: the pixel of (x, y, z) by the pinhole, z from
    its depth, three times from the table; and the part's levels (part1: 1.5, 12 and 24 mm)."""
    from drakegrasp.benchmarks.pipeline import depth_height_at, load_case

    case = load_case(folder=DATA)
    X_TC, X_TP = np.asarray(case["X_TC"]), np.asarray(case["X_TP"])
    k, depth = case["intrinsics"], case["depth_image"].astype(float)
    height_at = depth_height_at(case["depth_image"], k, X_TC)
    p_T = X_TP[:2, 3] + np.random.default_rng(4).uniform(-0.15, 0.15, (300, 2))
    z = np.zeros(len(p_T))
    X_CT = np.linalg.inv(X_TC)
    for _ in range(3):
        p_C = np.column_stack([p_T, z]) @ X_CT[:3, :3].T + X_CT[:3, 3]
        u = np.rint(k["fx"] * p_C[:, 0] / p_C[:, 2] + k["cx"]).astype(int)
        v = np.rint(k["fy"] * p_C[:, 1] / p_C[:, 2] + k["cy"]).astype(int)
        d = depth[v, u]
        q = np.column_stack([(u - k["cx"]) / k["fx"] * d, (v - k["cy"]) / k["fy"] * d, d])
        z = (q @ X_TC[:3, :3].T + X_TC[:3, 3])[:, 2]
    np.testing.assert_allclose([height_at(p) for p in p_T], z, rtol=0, atol=1e-12)
    assert height_at(X_TP[:2, 3] + [0.5, 0.0]) == 0.0  # off the image
    assert set(np.round(z[z > 1e-4] * 2e3) / 2).issubset({1.5, 12.0, 24.0})  # levels, in mm
    assert np.isclose(z.max(), case["part_height"], atol=1e-5)


def test_the_vision_size_sweep_agrees_at_every_size(tmp_path):
    from drakegrasp.benchmarks.images import palm_image
    from drakegrasp.benchmarks.vision import sizes_figure, time_sizes

    meta = palm_image("part1-a", DATA)
    rows = time_sizes(meta, 1, factors=(0.5, 1.0))
    assert [r["image_shape"] for r in rows] == [[480, 640], [960, 1280]]
    assert all(r["same_structure"] for r in rows)
    plot = tmp_path / "sizes.png"
    sizes_figure({"sizes": rows}).savefig(plot)
    assert plot.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("factor", [0.5, 2.0])
def test_resampling_keeps_the_part_where_it_is_on_the_table(factor):
    from drakegrasp.benchmarks.images import palm_image
    from drakegrasp.benchmarks.vision import resampled
    from drakegrasp.config import VisionParams
    from drakegrasp.vision import edge_model_from_image

    meta = palm_image("part1-a", DATA)
    params = VisionParams(spacing=meta["spacing"])
    base = edge_model_from_image(*resampled(meta, 1.0), params)
    other = edge_model_from_image(*resampled(meta, factor), params)
    assert abs(other.material.area / base.material.area - 1) < 0.01
    assert other.material.centroid.distance(base.material.centroid) < 2e-4


def test_supersampling_goes_with_the_scene_bench(capsys):
    assert main(["bench", "--pipeline", "--supersampling", "2"]) == 2
    assert "--supersampling goes with --scene-planning" in capsys.readouterr().err


def test_the_pipeline_bench_needs_no_drake():
    import subprocess
    import sys

    code = ("import sys; from drakegrasp.benchmarks.pipeline import run_pipeline_bench; "
            f"r = run_pipeline_bench(1, folder={str(DATA)!r}); assert r['same_plan']; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('pydrake', 'scipy')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
