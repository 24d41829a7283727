"""The vectorized friction test decides as the linear program does; compiled and numpy agree bit for bit."""

import math
from dataclasses import replace

import numpy as np
import pytest

from core_support import example_model
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.geometry.shapes import Shape, polygon_loop
from drakegrasp.planning import friction_fast as ff, kernel
from drakegrasp.planning.friction import friction_equilibrium as basic_solutions, lp_equilibria, lp_equilibrium
from drakegrasp.planning.planner import prepare
from drakegrasp.planning.vectorized import combination_blocks, cyclic_order

MM = 1e-3
needs_kernel = pytest.mark.skipif(not kernel.available(), reason="the compiled kernel was not built here")
#: (mu, min_push_fraction) pairs the random grasps are decided under.
FRICTION_CASES = ((0.1, 0.05), (0.3, 0.05), (1.0, 0.2), (0.3, 0.0), (3.0, 0.5))


def random_grasps(n: int, m: int, seed: int):
    """(M, n, 2) contacts, tangents, outward normals: contacts in a 40 mm square, normals mostly
    pointing away from the contacts' centroid (so that about half the grasps balance)."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-20 * MM, 20 * MM, (m, n, 2))
    centre = c.mean(axis=1, keepdims=True)
    outward = np.arctan2(c[..., 1] - centre[..., 1], c[..., 0] - centre[..., 0])
    angle = np.where(rng.random((m, n)) < 0.8, outward + rng.normal(0, 0.6, (m, n)), rng.uniform(0, 2 * np.pi, (m, n)))
    normals = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    tangents = np.stack([-normals[..., 1], normals[..., 0]], axis=-1) * rng.choice([-1.0, 1.0], (m, n, 1))
    return c, tangents, normals


@pytest.mark.parametrize("n", [3, 4, 5])
def test_verdicts_equal_the_linear_program_on_random_grasps(n):
    c, t, nr = random_grasps(n, 160, seed=n)
    for mu, f in FRICTION_CASES:
        fast = ff.friction_equilibrium(c, t, nr, mu, f)
        lp = lp_equilibria(c, t, nr, mu, f)
        assert np.array_equal(fast, lp), (n, mu, f)
        if mu <= 1.0:
            assert 0 < lp.sum() < len(lp), (n, mu, f)  # both verdicts occur
        assert np.array_equal(fast, basic_solutions(c, t, nr, mu, f)), (n, mu, f)


def step4_candidates(ctx, stride: int):
    """Every stride-th candidate of a planning context, fingers in cyclic order: (contacts, tangents,
    normals) as (M, n, 2) arrays, contacts g - R_f n as the planners take them."""
    rows = np.concatenate([cyclic_order(r, ctx.points.g) for _, r, _ in combination_blocks(ctx)])[::stride]
    pts = ctx.points
    return pts.g[rows] - ctx.params.finger_radius * pts.normals[rows], pts.tangents[rows], pts.normals[rows], rows


@pytest.mark.parametrize("name, n, spacing, stride", [("square-1", 3, None, 31), ("square-2", 4, 2 * MM, 8),
                                                      ("plate-holes", 4, 3 * MM, 97)])
def test_verdicts_equal_the_linear_program_on_example_grasps(name, n, spacing, stride):
    ex, _, params = example_model(name)
    model = edge_model_from_shape(ex.shape, spacing or ex.spacing)
    ctx = prepare(model, replace(params, n_fingers=n, equilibrium_test="friction"))
    c, t, nr, _ = step4_candidates(ctx, stride)
    assert 200 < len(c) < 1000
    for mu in (0.05, 0.3):
        fast = ff.friction_equilibrium(c, t, nr, mu, 0.05)
        assert np.array_equal(fast, lp_equilibria(c, t, nr, mu, 0.05)), mu
        assert 0 < fast.sum() < len(fast)


def squeeze(mu: float):
    """Three fingers, one grasp: A at (0, 0) and B at (1, 0) push up and inward at angle theta to AB
    (tan theta = 3/4); C at (1/2, -1) pushes up. A and B can balance each other only along AB, and only
    when mu >= 3/4. At mu = 3/4 their cones reach down to AB but not below, so nothing can balance C,
    which must stay idle; with more friction A and B can push down a little and C can push."""
    contacts = np.array([[[0.0, 0.0], [1.0, 0.0], [0.5, -1.0]]]) * 10 * MM
    push = np.array([[0.8, 0.6], [-0.8, 0.6], [0.0, 1.0]])  # -n, unit to rounding
    normals = -push[None]
    tangents = np.stack([-normals[..., 1], normals[..., 0]], axis=-1)
    return contacts, tangents, normals, mu


def test_ties_on_the_boundary_count_as_equilibrium_as_in_the_linear_program():
    """At mu = 3/4 the squeeze balances only on the boundary: A's and B's forces on their cone edges
    and C idle (a zero weight, allowed with min_push_fraction 0). Both tests accept it, reject it once
    C must push (min_push_fraction > 0), and agree off the boundary; so do the compiled test, the
    squeeze with a tangent reversed and with its fingers in the other order."""
    from drakegrasp.config import PlannerParams

    for mu, f, expected in ((0.75, 0.0, True), (0.75 * (1 + 1e-6), 0.0, True), (0.75 * (1 - 1e-6), 0.0, False),
                            (0.75, 0.01, False), (0.9, 0.01, True), (0.9, 0.2, False)):
        c, t, nr, mu = squeeze(mu)
        assert lp_equilibrium(c[0], t[0], nr[0], mu, f) is expected, (mu, f)
        flipped = t * np.array([[[-1.0], [1.0], [1.0]]])
        variants = [(c, t, nr), (c, flipped, nr), (c[:, ::-1], t[:, ::-1], nr[:, ::-1])]
        grasps = [np.concatenate(x) for x in zip(*variants)]
        assert np.all(ff.friction_equilibrium(*grasps, mu, f) == expected), (mu, f)
        if kernel.available():
            pts = _Points(*(a.reshape(-1, 2) for a in (grasps[0] + 1.5 * MM * grasps[2], grasps[1], grasps[2])))
            params = PlannerParams(finger_radius=1.5 * MM, friction_coefficient=mu, min_push_fraction=f)
            rows = np.arange(9).reshape(3, 3)
            assert np.all(ff.equilibrium_rows(pts, rows, params, compiled=True) == expected), (mu, f)


def test_a_pinch_on_the_boundary_has_one_tetrahedron_of_either_orientation():
    """Two fingers (four edges: a single tetrahedron) at A and B push inward at angle theta to AB; at
    mu = tan theta = 3/4 they balance only along AB, on their cone edges: a tie, in equilibrium with
    min_push_fraction 0 only. With one tangent reversed, the finger's two edges swap places and the
    tetrahedron's orientation flips (a mirror image would keep it: the wrench map has determinant 1)."""
    from drakegrasp.config import PlannerParams

    contacts = np.array([[[0.0, 0.0], [1.0, 0.0]]]) * 10 * MM
    normals = -np.array([[[0.8, 0.6], [-0.8, 0.6]]])
    tangents = np.stack([-normals[..., 1], normals[..., 0]], axis=-1)
    flipped = tangents * np.array([[[-1.0], [1.0]]])
    for c, t, nr in ((contacts, tangents, normals), (contacts, flipped, normals)):
        for mu, f, expected in ((0.75, 0.0, True), (0.75 * (1 - 1e-6), 0.0, False), (0.75, 0.02, False)):
            assert lp_equilibrium(c[0], t[0], nr[0], mu, f) is expected, (mu, f)
            assert bool(ff.friction_equilibrium(c, t, nr, mu, f)[0]) is expected, (mu, f)
            if kernel.available():
                pts = _Points((c + 1.5 * MM * nr)[0], t[0], nr[0])
                params = PlannerParams(finger_radius=1.5 * MM, friction_coefficient=mu, min_push_fraction=f)
                assert bool(ff.equilibrium_rows(pts, np.array([[0, 1]]), params, compiled=True)[0]) is expected


def test_the_linear_program_accepts_at_most_its_tolerance_past_the_boundary():
    """Bisection on min_push_fraction: the largest f each test accepts. The LP's (HiGHS, primal
    feasibility tolerance 1e-7) lies at or a little above the vectorized test's, by less than 1e-5."""
    c, t, nr = random_grasps(4, 40, seed=11)
    mu = 0.3
    feasible = lp_equilibria(c, t, nr, mu, 0.0)
    checked = 0
    for k in np.flatnonzero(feasible)[:4]:
        grasp = (c[k:k + 1], t[k:k + 1], nr[k:k + 1])
        limits = []
        for test in (lambda f: bool(ff.friction_equilibrium(*grasp, mu, f)[0]),
                     lambda f: lp_equilibrium(grasp[0][0], grasp[1][0], grasp[2][0], mu, f)):
            lo, hi = 0.0, 0.999
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if test(mid) else (lo, mid)
            limits.append(lo)
        fast_limit, lp_limit = limits
        assert 0 < fast_limit and -1e-12 <= (lp_limit - fast_limit) / fast_limit < 1e-5
        checked += 1
    assert checked == 4


def test_index_tables():
    for n in (3, 4, 5):
        m = 2 * n
        pairs, triples, tetra = ff.index_tables(n)
        assert (len(pairs), len(triples), len(tetra)) == (math.comb(m, 2), math.comb(m, 3), math.comb(m, 4))
        assert sorted(map(tuple, tetra.tolist())) == sorted(set(map(tuple, tetra.tolist())))
        first = triples[tetra[0]][:, :3]  # the edges of the first tetrahedron: four different fingers
        assert len({e % n for e in np.unique(first)}) == min(n, 4)
    # D of every triple agrees with numpy's determinant
    q = np.random.default_rng(0).normal(size=(3, 8, 5))
    D = ff.determinants(*q)
    _, triples, _ = ff.index_tables(4)
    for s, (i, j, k) in enumerate(triples[:, :3]):
        np.testing.assert_allclose(D[s], np.linalg.det(q[:, [i, j, k]].transpose(2, 0, 1)), rtol=1e-9, atol=1e-12)


def test_more_fingers_than_the_vectorized_test_takes_use_the_linear_program():
    c, t, nr = random_grasps(ff.MAX_FINGERS + 1, 6, seed=3)
    assert np.array_equal(ff.friction_equilibrium(c, t, nr, 0.3, 0.05), lp_equilibria(c, t, nr, 0.3, 0.05))


class _Points:
    """The fields of a GraspPointSet that the friction test reads."""

    def __init__(self, g, tangents, normals):
        self.g, self.tangents, self.normals = g, tangents, normals
        self.by_axis = {name: tuple(np.ascontiguousarray(a[:, k]) for k in range(2))
                        for name, a in (("g", g), ("tangents", tangents), ("normals", normals))}


@needs_kernel
@pytest.mark.parametrize("n", [2, 3, 4, 5, 8])
def test_compiled_equals_numpy_bit_for_bit(n):
    from drakegrasp.config import PlannerParams

    count = {8: 60}.get(n, 700)  # 1820 tetrahedra a grasp for eight fingers: numpy is slow
    c, t, nr = random_grasps(n, count, seed=20 + n)
    radius = 1.5 * MM
    pts = _Points((c + radius * nr).reshape(-1, 2), t.reshape(-1, 2), nr.reshape(-1, 2))
    rows = np.arange(count * n).reshape(count, n)
    for mu, f in FRICTION_CASES:
        params = PlannerParams(finger_radius=radius, equilibrium_test="friction", friction_coefficient=mu,
                               min_push_fraction=f)
        numpy_verdicts = ff.equilibrium_rows(pts, rows, params, compiled=False)
        compiled = ff.equilibrium_rows(pts, rows, params, compiled=True)
        assert compiled.dtype == bool and np.array_equal(compiled, numpy_verdicts), (n, mu, f)
        if 3 <= n <= 5 and mu <= 1.0:
            assert 0 < compiled.sum() < count


@needs_kernel
def test_compiled_equals_numpy_on_the_rectangles_grasps():
    """The 47 x 26 mm rectangle with four fingers (every 9th candidate): many exact symmetries."""
    from drakegrasp.config import PlannerParams

    shape = Shape("rectangle", polygon_loop([(0, 0), (47 * MM, 0), (47 * MM, 26 * MM), (0, 26 * MM)]))
    ctx = prepare(edge_model_from_shape(shape, 1 * MM), PlannerParams(n_fingers=4, equilibrium_test="friction"))
    *_, rows = step4_candidates(ctx, 9)
    for mu in (0.05, 0.3):
        params = replace(ctx.params, friction_coefficient=mu)
        a = ff.equilibrium_rows(ctx.points, rows[:20000], params, compiled=False)
        b = ff.equilibrium_rows(ctx.points, rows, params, compiled=True)
        assert np.array_equal(a, b[:20000]) and 0 < b.sum() < len(b)


@needs_kernel
def test_the_kernel_checks_its_index_tables():
    pairs, triples, tetra = ff.index_tables(3)
    rows = np.zeros((1, 3), dtype=np.int64)
    axes = (np.zeros(1), np.zeros(1))
    arguments = kernel.friction_arguments(axes, axes, axes, 0.3, 0.05, 3, (pairs, triples, tetra + 1000),
                                          (1e-12, 1e-9, 1e-300))
    with pytest.raises(ValueError, match="tetrahedron index"):
        kernel.friction(rows, arguments)
