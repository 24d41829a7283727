"""The fast planner with four and five fingers equals the reference; its parts equal the readable ones."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from core_support import assert_same, example_model, three_holes
from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.geometry.shapes import Shape, circle_loop, polygon_loop
from drakegrasp.planning import cyclic, fast_fingers, kernel, plan
from drakegrasp.planning.fast import evaluate_fast
from drakegrasp.planning.planner import prepare
from drakegrasp.planning.reference import cyclic_order as reference_cyclic_order
from drakegrasp.planning.vectorized import step1_mask, step2_mask

MM = 1e-3
ARRAY_PLANNERS = ("fast", "fast-numpy", "vectorized")
needs_kernel = pytest.mark.skipif(not kernel.available(), reason="the compiled kernel was not built here")


def star(radii_mm, angles, holes=()):
    """A star-shaped polygon (vertices at the given angles and radii about the origin), with holes."""
    loop = polygon_loop([(r * math.cos(a) * MM, r * math.sin(a) * MM) for r, a in zip(radii_mm, angles)])
    return Shape("star", loop, tuple(circle_loop(c, r) for c, r in holes))


def four_holes():
    """A plate with four round holes: with four fingers every potential grasp is also tried inside out."""
    holes = [((x * MM, y * MM), 3.5 * MM) for x in (12, 38) for y in (10, 30)]
    shape = Shape("four-holes", polygon_loop([(0, 0), (50 * MM, 0), (50 * MM, 40 * MM), (0, 40 * MM)]),
                  tuple(circle_loop(c, r) for c, r in holes))
    return edge_model_from_shape(shape, 3 * MM), PlannerParams(n_fingers=4, finger_radius=1.5 * MM)


@pytest.mark.parametrize("name, spacing, n, test", [("square-2", 2, 4, "friction"), ("square-2", 2, 4, "ceva"),
                                                    ("square-3", 2, 4, "friction"), ("plate-holes", 5, 4, "friction")])
def test_four_fingers_equal_the_reference_on_examples(name, spacing, n, test):
    ex, _, params = example_model(name)
    model = edge_model_from_shape(ex.shape, spacing * MM)
    p = replace(params, n_fingers=n, equilibrium_test=test)  # "ceva" with four fingers: no step 4
    ref = plan(model, p, planner="reference")
    assert ref.n_immobilizing > 0 and ref.rejected["step1"] > 0 and ref.rejected["step2"] > 0
    assert (ref.rejected["step4"] > 0) == (test == "friction")
    for planner in ARRAY_PLANNERS:
        assert_same(plan(model, p, planner=planner), ref)


def test_four_fingers_inside_out_equal_the_reference():
    model, params = four_holes()
    for p in (params, replace(params, equilibrium_test="friction", friction_coefficient=0.5)):
        ref = plan(model, p, planner="reference")
        assert ref.n_trials == 2 * ref.n_potential and ref.immobilizing.inside_out.any()
        assert not ref.immobilizing.inside_out.all()
        for planner in ARRAY_PLANNERS:
            assert_same(plan(model, p, planner=planner), ref)


@st.composite
def star_parts(draw):
    """Star-shaped polygons of 5 to 8 sides, maybe with a hole, planned with four or five fingers."""
    m = draw(st.integers(5, 8))
    gaps = draw(st.lists(st.floats(0.5, 1.5), min_size=m, max_size=m))
    angles = np.cumsum(gaps) * (2 * math.pi / sum(gaps))
    radii = draw(st.lists(st.floats(8, 18), min_size=m, max_size=m))
    holes = [((0.0, 0.0), draw(st.floats(2.0, 3.5)) * MM)] if draw(st.booleans()) else []
    n = draw(st.sampled_from([4, 5]))
    test = draw(st.sampled_from(["ceva", "friction"]))
    params = PlannerParams(n_fingers=n, equilibrium_test=test, friction_coefficient=draw(st.sampled_from([0.1, 0.3, 1.0])),
                           finger_radius=draw(st.floats(0.8, 2.0)) * MM, path_displacement=draw(st.floats(0.5, 1.5)) * MM,
                           segment_mode=draw(st.sampled_from(["concave-first", "all"])))
    spacing = draw(st.sampled_from([2.5, 3.0, 4.0])) * MM
    assume(min(radii) > 6)  # the hole stays well inside
    return star(radii, angles, holes), spacing, params


@settings(max_examples=16)
@given(star_parts())
def test_four_and_five_fingers_equal_the_reference_on_random_parts(part):
    shape, spacing, params = part
    model = edge_model_from_shape(shape, spacing)
    assume(0 < prepare(model, params).n_potential() <= 2500)
    ref = plan(model, params, planner="reference")
    for planner in ARRAY_PLANNERS:
        assert_same(plan(model, params, planner=planner), ref)


def test_cyclic_order_equals_the_references_atan2_order_with_exact_ties():
    """Grasp points on a coarse grid: many fingers lie on one ray from the centroid (exact ties, which
    go by index, and ties that only atan2's rounding makes), on the x axis left of it (atan2 = +pi) or
    at the centroid itself; the numpy and the compiled order both equal the reference's."""
    rng = np.random.default_rng(4)
    for n in (4, 5, 6):
        g = np.concatenate([rng.integers(-3, 4, (400, 2)).astype(float) * 1e-3, rng.normal(size=(400, 2))])
        g[:5] = [[-1e-3, 0.0], [-2e-3, -0.0], [1e-3, -0.0], [0.0, 0.0], [-0.0, -0.0]]
        rows = rng.integers(0, len(g), (3000, n))
        rows[:600] = rng.integers(0, 20, (600, n))  # small grid: ties everywhere
        gx, gy = np.ascontiguousarray(g[:, 0]), np.ascontiguousarray(g[:, 1])
        expected = np.array([reference_cyclic_order([tuple(g[r]) for r in row]) for row in rows])
        assert np.array_equal(cyclic.cyclic_permutation(rows, gx, gy), expected), n
        if kernel.available():
            assert np.array_equal(kernel.cyclic_orders(rows, gx, gy, cyclic.ANGLE_TIE), expected), n


def random_masks(m: int, n: int, seed: int) -> np.ndarray:
    """Side masks whose planes stretch with probability 0.6; plane (0, 0) never does."""
    rng = np.random.default_rng(seed)
    planes = rng.random((m, n, 9)) < 0.6
    planes[..., 4] = False
    return (planes.astype(np.uint16) << np.arange(9, dtype=np.uint16)).sum(axis=2).astype(np.uint16)


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_steps_1_and_2_from_masks_equal_the_vectorized_planners(n):
    masks = random_masks(20000, n, seed=n)
    table = ((masks[..., None] >> np.arange(9, dtype=np.uint16)) & 1).astype(bool).reshape(-1, n, 3, 3)
    ok1 = fast_fingers.step1_from_masks(masks)
    assert np.array_equal(ok1, step1_mask(table)) and 0 < ok1.sum() < len(ok1)
    ok2 = fast_fingers.step2_from_masks(masks[ok1])
    assert np.array_equal(ok2, step2_mask(table[ok1])) and 0 < ok2.sum() < len(ok2)


@pytest.mark.parametrize("n", [3, 4, 5])
def test_tabulated_metrics_equal_grasp_metrics_to_the_bit(n):
    """The survivors' lambda_mean and area from the side tables' terms, inside out too."""
    from drakegrasp.planning.vectorized import grasp_metrics

    model, params = four_holes() if n == 4 else (
        edge_model_from_shape(star([14, 9, 16, 12, 10, 15], np.linspace(0, 5, 6)), 2.5 * MM),
        PlannerParams(n_fingers=n, segment_mode="all"))
    ctx = prepare(model, params)
    _, tables, groups = fast_fingers._groups(ctx, compiled=False)
    for sigma, segs, firsts, _ in groups:
        batches = list(fast_fingers._batches(ctx, tables, sigma, segs, firsts, [0, 0, 0], compiled=False))
        rows, _, lam, area = (np.concatenate([b[i] for b in batches]) for i in range(4))
        assert len(rows) > 20
        expected = grasp_metrics(ctx, rows, sigma)
        assert np.array_equal(lam, expected[0]) and np.array_equal(area, expected[1]), sigma


@pytest.mark.parametrize("compiled", [False, True])
def test_the_n_finger_path_with_three_fingers_equals_the_three_finger_planner(compiled):
    if compiled and not kernel.available():
        pytest.skip("the compiled kernel was not built here")
    _, model, params = example_model("square-1")
    holes_model, holes_params = three_holes()
    for m, p in ((model, params), (model, replace(params, equilibrium_test="friction")),
                 (holes_model, holes_params), (holes_model, replace(holes_params, equilibrium_test="friction"))):
        ctx = prepare(m, p)
        a, b = fast_fingers.evaluate_fingers(ctx, compiled), evaluate_fast(ctx, compiled)
        assert (a.n_potential, a.n_trials, a.rejected) == (b.n_potential, b.n_trials, b.rejected)
        for name in ("key", "points", "inside_out", "lambda_mean", "area", "ceva_residual"):
            assert np.array_equal(getattr(a.found, name), getattr(b.found, name), equal_nan=True), name


def assert_identical(a, b):
    """Same counts and the same immobilizing set, every float equal to the bit."""
    assert (a.n_potential, a.n_trials, a.rejected) == (b.n_potential, b.n_trials, b.rejected)
    for name in ("key", "points", "inside_out", "lambda_mean", "area", "ceva_residual"):
        x, y = getattr(a.found, name), getattr(b.found, name)
        assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name


@needs_kernel
def test_compiled_equals_numpy_bit_for_bit_in_small_chunks(monkeypatch):
    """The 47 x 26 mm rectangle (2 mm edge points), four fingers and friction; the plate with four
    holes, inside out; a five-finger star; whole and in chunks small enough for many of each."""
    rectangle = Shape("rectangle", polygon_loop([(0, 0), (47 * MM, 0), (47 * MM, 26 * MM), (0, 26 * MM)]))
    cases = [prepare(edge_model_from_shape(rectangle, 2 * MM),
                     PlannerParams(n_fingers=4, equilibrium_test="friction", friction_coefficient=0.3)),
             prepare(*four_holes()),
             prepare(edge_model_from_shape(star([14, 9, 16, 12, 10, 15], np.linspace(0, 5, 6)), 2.5 * MM),
                     PlannerParams(n_fingers=5, equilibrium_test="friction", segment_mode="all"))]
    for ctx in cases:
        whole = fast_fingers.evaluate_fingers(ctx, compiled=True)
        assert len(whole.found) > 0 and sum(whole.rejected.values()) > 0
        assert_identical(whole, fast_fingers.evaluate_fingers(ctx, compiled=False))
        monkeypatch.setattr(fast_fingers, "CANDIDATE_CHUNK", 700)
        monkeypatch.setattr(fast_fingers, "SURVIVOR_CHUNK", 300)
        assert_identical(fast_fingers.evaluate_fingers(ctx, compiled=True), whole)
        assert_identical(fast_fingers.evaluate_fingers(ctx, compiled=False), whole)
        monkeypatch.undo()


@needs_kernel
def test_the_steps_kernel_checks_its_tables():
    counts, starts = np.array([2, 2, 2, 2]), np.array([0, 2, 4, 6])
    comb = np.array([[16, 0, 0, 1, 2, 3]], dtype=np.int64)
    offsets = np.full(16, -1, dtype=np.int64)  # no side table at all
    g = (np.zeros(8), np.zeros(8))
    with pytest.raises(ValueError, match="side table entry"):
        kernel.steps_n(0, 16, comb, 4, counts, starts, offsets, np.zeros(4, dtype=np.uint16), np.zeros((4, 2)), g,
                       False, 1e-12, [0, 0, 0])
