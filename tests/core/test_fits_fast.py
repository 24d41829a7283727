"""The finger-fit test from nearby boundary segments gives GEOS's answers (the readable version)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drakegrasp.planning.grasp_points import GrownObject, point_segment_distance, segment_grasp_points


def _cases():
    from drakegrasp.inputs import load_planning_input

    for name in ("square-1", "plate-holes", "part2", "triangle"):
        inp = load_planning_input(example=name)
        yield name, inp.model, inp.planner_params
    from drakegrasp.benchmarks.pipeline import load_case, pipeline_inputs
    from drakegrasp.vision import edge_model_from_image

    inputs = pipeline_inputs(load_case(folder=Path(__file__).resolve().parents[1] / "data" / "vision"))
    model = edge_model_from_image(inputs["grey"], inputs["scale"], inputs["vision_params"], frame="T",
                                  depth_ratio=inputs["depth_ratio"])
    yield "part1-a image", model, inputs["planner_params"]


@pytest.mark.parametrize("name, model, params", list(_cases()), ids=lambda v: v if isinstance(v, str) else "")
def test_fits_gives_the_exact_answers_at_grasp_points_and_around_them(name, model, params):
    grown = GrownObject(model, params)
    g = np.vstack([segment_grasp_points(model, s, params)[0] for s in model.segments])
    rng = np.random.default_rng(7)
    points = np.vstack([g, g + rng.normal(0.0, 0.3 * params.finger_radius, g.shape),
                        g + rng.normal(0.0, 3.0 * params.finger_radius, g.shape)])
    exact = grown.fits_exact(points)
    assert 0 < exact.sum() < len(points)  # both answers occur
    np.testing.assert_array_equal(grown.fits(points), exact)
    np.testing.assert_array_equal(grown.fits(points[:0]), exact[:0])


def test_the_boundary_distance_is_geos_distance_below_the_cutoff():
    import shapely

    from drakegrasp.inputs import load_planning_input

    inp = load_planning_input(example="plate-holes")
    grown = GrownObject(inp.model, inp.planner_params)
    points = np.random.default_rng(3).uniform(-0.03, 0.08, (4000, 2))
    outside = ~shapely.contains_xy(inp.model.material, points[:, 0], points[:, 1])
    exact = shapely.distance(inp.model.material.boundary, shapely.points(points))
    cutoff = 0.004
    mine = grown.boundary.distance(points, cutoff)
    near = exact < cutoff
    assert near.sum() > 100 and (~near).sum() > 100
    np.testing.assert_allclose(mine[near], exact[near], rtol=0, atol=1e-15)
    assert np.all(np.isinf(mine[~near]))
    assert np.all(outside[near] | (exact[near] >= 0))


def test_point_segment_distance_ends_middles_and_a_degenerate_segment():
    p = np.array([[0.0, 1.0], [-1.0, 0.0], [3.0, 4.0], [1.0, 1.0]])
    a = np.array([[-1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    b = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    np.testing.assert_allclose(point_segment_distance(p, a, b), [1.0, 1.0, np.hypot(2.0, 4.0), 1.0])


def test_points_near_the_threshold_go_to_the_exact_test(monkeypatch):
    """With a wide band most points are decided by GEOS, and the answers stay the same; a wrong
    distance from the grid would show in the points outside the band."""
    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import grasp_points

    inp = load_planning_input(example="square-2")
    grown = GrownObject(inp.model, inp.planner_params)
    points = np.random.default_rng(5).uniform(-0.01, 0.06, (3000, 2))
    calls = []
    exact = grown.fits_exact(points)
    original = GrownObject.fits_exact
    monkeypatch.setattr(GrownObject, "fits_exact", lambda self, c: calls.append(len(c)) or original(self, c))
    monkeypatch.setattr(grasp_points, "FITS_EXACT_BAND", 0.3 * inp.planner_params.finger_radius)
    np.testing.assert_array_equal(grown.fits(points), exact)
    assert calls and 0 < calls[0] < len(points)


def test_the_compiled_boundary_distance_is_numpys_to_the_bit():
    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import kernel

    if not kernel.available():
        pytest.skip("the compiled kernel was not built")
    inp = load_planning_input(example="part3")
    grown = GrownObject(inp.model, inp.planner_params)
    points = np.random.default_rng(9).uniform(-0.12, 0.12, (5000, 2))
    cutoff = inp.planner_params.finger_radius
    compiled = grown.boundary.distance(points, cutoff, compiled=True)
    numpy = grown.boundary.distance(points, cutoff, compiled=False)
    assert np.isfinite(compiled).sum() > 100
    np.testing.assert_array_equal(compiled, numpy)
