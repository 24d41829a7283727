"""The fast, vectorized and reference planners agree exactly; results behave as the method says."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given

from core_support import SMALL_EXAMPLES, assert_same, example_model, random_parts, three_holes
from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.planning import plan
from drakegrasp.planning.planner import prepare

MM = 1e-3
#: The array planners, each checked against the reference ("fast" is compiled where it was built).
ARRAY_PLANNERS = ("fast", "fast-numpy", "vectorized")


@pytest.mark.parametrize("name", SMALL_EXAMPLES)
def test_fast_and_vectorized_equal_reference_on_examples(name, example_plans):
    model, params, reference = example_plans[name]
    for planner in ARRAY_PLANNERS:
        assert_same(plan(model, params, planner=planner), reference)


def test_counts_add_up_and_n_potential_is_the_product_rule(example_plans):
    model, params, result = example_plans["square-1"]
    assert result.n_trials == sum(result.rejected.values()) + result.n_immobilizing
    # one notch (13 points) with every pair of the five sides (4, 4, 19, 19, 19 points)
    sides = [4, 4, 19, 19, 19]
    pairs = sum(a * b for i, a in enumerate(sides) for b in sides[i + 1:])
    assert result.n_potential == 13 * pairs == 20215


def test_negative_controls_have_no_immobilizing_grasp_and_say_why(example_plans):
    for name in ("square-plain", "disc"):
        result = example_plans[name][2]
        assert result.n_immobilizing == 0 and result.best is None
        assert "No immobilizing grasp" in result.message
    assert "step 1" in example_plans["square-plain"][2].message
    assert example_plans["disc"][2].n_potential == 0  # one segment cannot take three fingers


def test_notched_squares_and_triangle_have_immobilizing_grasps(example_plans):
    for name in ("square-1", "square-2", "square-3", "triangle", "plate-holes"):
        result = example_plans[name][2]
        assert result.n_immobilizing > 0, name
        assert 0 < result.best.quality <= 1
        found, threshold = result.immobilizing, result.robust_choice["threshold"]
        better = found.quality > result.best.quality
        if result.robust_choice["passed"]:  # every better grasp was tried and failed the threshold
            assert result.best.robustness >= threshold
            assert np.all(found.robustness[better] < threshold), name
        else:  # none passed: the paper's optimum
            assert not better.any()


def test_four_fingers_and_all_segments_mode_agree():
    ex, _, params = example_model("square-2")
    model = edge_model_from_shape(ex.shape, 2 * MM)  # coarser edges keep the reference quick
    for p in (replace(params, n_fingers=4), replace(params, segment_mode="all")):
        ref = plan(model, p, planner="reference")
        assert ref.n_potential > 0
        for planner in ARRAY_PLANNERS:
            assert_same(plan(model, p, planner=planner), ref)


def test_inside_out_grasps_in_holes():
    model, params = three_holes()
    ref = plan(model, params, planner="reference")
    assert ref.n_trials == 2 * ref.n_potential  # every contact on a hole: both types tried
    assert ref.immobilizing.inside_out.any()
    for planner in ARRAY_PLANNERS:
        assert_same(plan(model, params, planner=planner), ref)
    no_io = plan(model, replace(params, inside_out=False), planner="fast")
    assert not no_io.immobilizing.inside_out.any()


@pytest.mark.parametrize("k", [2.0, 0.5, 3.0])
def test_scale_invariance(k, example_plans):
    for name in ("square-1", "triangle", "plate-holes"):
        base = example_plans[name][2]
        _, model, params = example_model(name, scale=k)
        # the robust choice's error model is in metres (a drawing's tolerance): scaled with the part
        position, normal = base.robust_choice["position_error"], base.robust_choice["normal_error"]
        scaled = plan(model, replace(params, contact_position_error=position * k, contact_normal_error=normal))
        assert (scaled.n_potential, scaled.n_immobilizing) == (base.n_potential, base.n_immobilizing), name
        assert scaled.best.lambda_mean == pytest.approx(base.best.lambda_mean, rel=1e-9)
        assert scaled.best.area == pytest.approx(base.best.area * k * k, rel=1e-9)


def test_deterministic():
    _, model, params = example_model("square-2")
    a, b = plan(model, params).to_dict(), plan(model, params).to_dict()
    a.pop("timings_s"), b.pop("timings_s")
    assert a == b


@given(random_parts())
def test_fast_equals_reference_on_random_parts(part):
    shape, s, params = part
    model = edge_model_from_shape(shape, s)
    assume(prepare(model, params).n_potential() <= 20000)
    ref = plan(model, params, planner="reference")
    for planner in ARRAY_PLANNERS:
        assert_same(plan(model, params, planner=planner), ref)


@pytest.mark.parametrize("name", ["square-1", "triangle"])
def test_friction_equilibrium_agrees_with_a_linear_program_and_grows_with_mu(name):
    _, model, params = example_model(name)
    counts = []
    for mu in (0.05, 0.2, 0.5):
        p = replace(params, equilibrium_test="friction", friction_coefficient=mu)
        ref = plan(model, p, planner="reference")  # scipy's HiGHS linear program
        for planner in ("fast", "fast-numpy"):
            assert_same(plan(model, p, planner=planner), ref)  # basic solutions, vectorized
        counts.append(ref.n_immobilizing)
    assert counts == sorted(counts) and counts[0] < counts[-1]


def test_a_ceva_margin_chooses_the_best_grasp_clear_of_the_tolerance(example_plans):
    """Ranking with a margin picks the best grasp whose Ceva residual is at most tau - margin;
    the immobilizing set is unchanged, and the three planners still agree."""
    model, params, _ = example_plans["square-1"]
    params = replace(params, equilibrium_test="ceva", robust_samples=0)
    plain = plan(model, params)
    residual = plain.immobilizing.ceva_residual
    assert np.all((residual >= 0) & (residual <= params.ceva_tolerance))
    assert plain.best.ceva_residual == pytest.approx(residual[np.argmax(plain.immobilizing.quality)])
    margin = params.ceva_tolerance - 0.5 * plain.best.ceva_residual  # excludes the plain optimum
    with_margin = replace(params, ceva_margin=margin)
    result = plan(model, with_margin, planner="reference")
    assert result.n_immobilizing == plain.n_immobilizing
    assert result.best.ceva_residual <= params.ceva_tolerance - margin
    eligible = residual <= params.ceva_tolerance - margin
    assert result.best.quality == pytest.approx(plain.immobilizing.quality[eligible].max())
    assert result.best.quality < plain.best.quality
    for planner in ARRAY_PLANNERS:
        assert_same(plan(model, with_margin, planner=planner), result)


def test_a_tangent_error_chooses_the_best_grasp_that_passes_ceva_with_turned_tangents(example_plans):
    """With every finger's tangent turned by the tangent error either way, the chosen grasp's
    residual stays within tau; it is the best such grasp, the immobilizing set is unchanged,
    and the three planners agree."""
    from drakegrasp.planning.vectorized import ceva_worst_residual

    model, params, _ = example_plans["square-1"]
    params = replace(params, equilibrium_test="ceva", robust_samples=0)
    plain = plan(model, params)
    ctx = prepare(model, params)
    found = plain.immobilizing
    no_turn = ceva_worst_residual(ctx.points, found.points, 0.0)
    np.testing.assert_allclose(no_turn, found.ceva_residual, rtol=0, atol=0)
    angle = math.radians(0.5)
    worst = ceva_worst_residual(ctx.points, found.points, angle)
    assert np.all(worst >= found.ceva_residual)
    eligible = worst <= params.ceva_tolerance
    assert 0 < eligible.sum() < len(found) and not eligible[np.argmax(found.quality)]
    robust = replace(params, ceva_tangent_error=angle)
    result = plan(model, robust, planner="reference")
    assert result.n_immobilizing == plain.n_immobilizing
    assert result.best.ceva_worst_residual <= params.ceva_tolerance
    assert result.best.quality == pytest.approx(found.quality[eligible].max())
    assert result.best.quality < plain.best.quality
    assert plain.best.ceva_worst_residual is None
    for planner in ARRAY_PLANNERS:
        assert_same(plan(model, robust, planner=planner), result)


def test_tangent_error_must_be_a_small_angle():
    from drakegrasp.errors import InvalidParameterError

    for bad in (-0.01, 1.0, float("nan")):
        with pytest.raises(InvalidParameterError, match="ceva_tangent_error"):
            PlannerParams(ceva_tangent_error=bad)


def test_ceva_margin_must_lie_below_the_tolerance():
    from drakegrasp.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="ceva_margin"):
        PlannerParams(ceva_margin=0.2)
    with pytest.raises(InvalidParameterError, match="ceva_margin"):
        PlannerParams(ceva_margin=-0.01)
