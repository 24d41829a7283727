"""The fast planner's compiled kernel gives bit for bit the results of its numpy code."""

import os
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given

from core_support import SMALL_EXAMPLES, example_model, random_parts, three_holes
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.planning import kernel
from drakegrasp.planning.fast import evaluate_fast
from drakegrasp.planning.planner import prepare

needs_kernel = pytest.mark.skipif(not kernel.available(), reason="the compiled kernel was not built here")


def test_the_kernel_is_built_where_the_build_requires_it():
    """DRAKEGRASP_REQUIRE_KERNEL=1 (continuous integration) makes a failed build an error
    rather than a silent fall-back to numpy."""
    if os.environ.get("DRAKEGRASP_REQUIRE_KERNEL") != "1":
        pytest.skip("DRAKEGRASP_REQUIRE_KERNEL is not set")
    assert kernel.available()


def assert_identical(a, b):
    """Same counts and the same immobilizing set, every float equal to the bit."""
    assert (a.n_potential, a.n_trials, a.rejected) == (b.n_potential, b.n_trials, b.rejected)
    fa, fb = a.found, b.found
    for name in ("key", "points", "inside_out", "lambda_mean", "area", "ceva_residual"):
        x, y = getattr(fa, name), getattr(fb, name)
        assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name


def compiled_and_numpy(model, params):
    ctx = prepare(model, params)
    return evaluate_fast(ctx, compiled=True), evaluate_fast(ctx, compiled=False)


@needs_kernel
@pytest.mark.parametrize("name", SMALL_EXAMPLES)
def test_compiled_equals_numpy_on_the_examples(name):
    _, model, params = example_model(name)
    compiled, numpy_only = compiled_and_numpy(model, params)
    assert_identical(compiled, numpy_only)


@needs_kernel
def test_compiled_equals_numpy_with_inside_out_grasps_and_other_equilibrium_tests():
    model, params = three_holes()
    for p in (params, replace(params, equilibrium_test="none"),
              replace(params, equilibrium_test="friction", friction_coefficient=0.3)):
        compiled, numpy_only = compiled_and_numpy(model, p)
        assert compiled.found.inside_out.any(), p.equilibrium_test
        assert_identical(compiled, numpy_only)


@needs_kernel
def test_compiled_equals_numpy_on_bench_1m_in_several_unit_chunks(monkeypatch):
    """Chunks of steps 1 and 2 and of the survivors small enough that bench-1m takes many."""
    import drakegrasp.planning.fast as fast

    _, model, params = example_model("bench-1m")
    ctx = prepare(model, params)
    whole = evaluate_fast(ctx, compiled=True)
    monkeypatch.setattr(fast, "UNIT_CHUNK", 1000)
    monkeypatch.setattr(fast, "SURVIVOR_CHUNK", 100)
    chunked = evaluate_fast(ctx, compiled=True)
    assert_identical(chunked, whole)
    assert_identical(chunked, evaluate_fast(ctx, compiled=False))


@needs_kernel
@given(random_parts())
def test_compiled_equals_numpy_on_random_parts(part):
    shape, s, params = part
    model = edge_model_from_shape(shape, s)
    assume(prepare(model, params).n_potential() <= 200_000)
    compiled, numpy_only = compiled_and_numpy(model, params)
    assert_identical(compiled, numpy_only)


@needs_kernel
def test_the_kernel_names_a_buffer_that_is_too_small():
    comb = np.zeros((1, len(kernel.COMBINATION_FIELDS)), dtype=np.int64)
    tables = np.zeros((9, 4), dtype=bool)
    packed = np.zeros((9, 1), dtype=np.uint64)
    out = [np.zeros(2, dtype=np.int64) for _ in range(4)]
    with pytest.raises(ValueError, match="out_bits"):
        kernel._kernel.steps_1_2(0, 2, comb, 1, tables, 4, packed, 1, 1, *out, np.zeros(1, dtype=np.uint64))


def test_asking_for_the_kernel_where_it_was_not_built_is_an_error(monkeypatch):
    monkeypatch.setattr(kernel, "_kernel", None)
    _, model, params = example_model("triangle")
    ctx = prepare(model, params)
    with pytest.raises(RuntimeError, match="not built"):
        evaluate_fast(ctx, compiled=True)
    assert evaluate_fast(ctx).n_potential == ctx.n_potential()  # numpy, without asking
