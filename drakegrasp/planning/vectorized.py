"""The vectorized planner: every step evaluated over blocks of candidates with numpy.

Candidates are generated per segment combination, in the reference planner's
order, in chunks of at most ``CHUNK_CANDIDATES`` so that memory stays bounded.
The array steps here (``step3_mask``, ``step4_mask``, ``grasp_metrics``) are
also used by the fast planner on its survivors.
"""

from __future__ import annotations

import functools
import itertools
from typing import Optional

import numpy as np

from drakegrasp.planning.context import PlanningContext
from drakegrasp.planning.evaluation import Evaluation
from drakegrasp.planning.feasibility import feasibility_masks
from drakegrasp.planning.result import STEP_NAMES, ImmobilizingSet

#: Candidates per block; about 1 KB of temporaries per candidate for 3 fingers.
CHUNK_CANDIDATES = 1 << 16


def lengths(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    d = p - q
    return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])


def cyclic_order(rows: np.ndarray, g_all: np.ndarray) -> np.ndarray:
    """Rows reordered by angle around the centroid of their grasp points, ties in enumeration order
    (unchanged for 3), as the reference sorts its math.atan2 angles. The angles are compared, not
    computed: numpy's arctan2 is not the C library's and breaks exact ties (collinear vectors) that
    math.atan2 keeps (:mod:`.cyclic`)."""
    if rows.shape[1] == 3:
        return rows
    from drakegrasp.planning.cyclic import cyclic_permutation

    return np.take_along_axis(rows, cyclic_permutation(rows, g_all[:, 0], g_all[:, 1]), axis=1)


def side_stretch_table(ctx: PlanningContext, rows: np.ndarray, sigma: int) -> np.ndarray:
    """S[m, a, ua+1, ub+1]: does side (a, a+1) stretch when its ends move by ua, ub (x dg)?"""
    pts = ctx.points
    moved = [pts.g_minus[rows], pts.g[rows], pts.g_plus[rows]]
    base = lengths(moved[1], np.roll(moved[1], -1, axis=1))
    table = np.empty(rows.shape + (3, 3), dtype=bool)
    for ua in range(3):
        for ub in range(3):
            change = lengths(moved[ua], np.roll(moved[ub], -1, axis=1)) - base
            table[..., ua, ub] = sigma * change > ctx.length_tolerance
    return table


def step1_mask(table: np.ndarray) -> np.ndarray:
    """Moving any single grasp point either way stretches one of its two sides."""
    ok = np.ones(table.shape[0], dtype=bool)
    for v in (0, 2):  # u = -1, +1
        forward = table[:, :, v, 1]  # side (a, a+1), a moved
        backward = np.roll(table[:, :, 1, v], 1, axis=1)  # side (a-1, a), a moved
        ok &= np.all(forward | backward, axis=1)
    return ok


def step2_mask(table: np.ndarray) -> np.ndarray:
    """Every joint motion u in {-1,0,1}^n (but 0) stretches at least one side."""
    n = table.shape[1]
    sides = np.arange(n)
    ok = np.ones(table.shape[0], dtype=bool)
    for u in itertools.product((0, 1, 2), repeat=n):
        if all(x == 1 for x in u):
            continue
        ua = np.array(u)
        ok &= np.any(table[:, sides, ua, np.roll(ua, -1)], axis=1)
    return ok


def sides_pass_step3(ctx: PlanningContext, g: tuple, nxt: tuple, sigma: int) -> np.ndarray:
    """Step 3 of each side from g to nxt (grasp points as (x, y) 1-D coordinate arrays): the
    side has a length, and its test points, the false minimum offset in from either end, lie
    inside the grown object (the reference's arithmetic)."""
    (gx, gy), (nx, ny) = g, nxt
    side = lengths_xy(g, nxt)
    nonzero = side > 0  # a side of length 0 fails; its test points are not used
    side[~nonzero] = 1.0
    ex, ey = (nx - gx) / side, (ny - gy) / side
    d = ctx.false_minimum_offset * sigma
    inside = ctx.grown.contains_xy(np.concatenate([gx + d * ex, nx - d * ex]),
                                   np.concatenate([gy + d * ey, ny - d * ey]))
    return nonzero & inside[:len(side)] & inside[len(side):]


def step3_mask(ctx: PlanningContext, g: np.ndarray, sigma: int) -> np.ndarray:
    """Test points near both ends of every side lie inside the grown object."""
    nxt = np.roll(g, -1, axis=1)
    axes = lambda p: (p[..., 0].ravel(), p[..., 1].ravel())
    return np.all(sides_pass_step3(ctx, axes(g), axes(nxt), sigma).reshape(g.shape[:2]), axis=1)


def step4_mask(ctx: PlanningContext, g: np.ndarray, t: np.ndarray, nrm: np.ndarray) -> np.ndarray:
    """Equilibrium: three-finger frictionless (Ceva concurrency and positively spanning pushes),
    or with Coulomb friction for any number of fingers (see :mod:`.friction_fast`)."""
    test = ctx.params.equilibrium_test
    if test == "friction":
        from drakegrasp.planning.friction_fast import friction_equilibrium

        contacts = g - ctx.params.finger_radius * nrm
        return friction_equilibrium(contacts, t, nrm, ctx.params.friction_coefficient,
                                    ctx.params.min_push_fraction)
    if g.shape[1] != 3 or test == "none":
        return np.ones(len(g), dtype=bool)
    G, T, N = (np.ascontiguousarray(a.transpose(2, 1, 0)) for a in (g, t, nrm))
    return (ceva_residual(G, T) <= ctx.params.ceva_tolerance) & positively_spanning(N)


def step4_rows(ctx: PlanningContext, rows: np.ndarray, compiled: bool = False) -> tuple[np.ndarray, np.ndarray,
                                                                                     np.ndarray, Optional[np.ndarray]]:
    """:func:`step4_mask` of grasps given as point rows, each grasp's Ceva residual (NaN where
    step 4 is neither Ceva's test nor the settled one), whether it passes the stiffness step
    (True where that does not apply) and the slide (m) the settled model predicts under its
    disturbance (None where it predicts none: the segment-end step then keeps its fixed margin).
    For three frictionless fingers the coordinates are gathered as (finger, grasp) arrays per axis, without (M, 3, 2) arrays; the friction test
    reads the point rows (in the compiled kernel with ``compiled``, the same verdicts)."""
    pts, test = ctx.points, ctx.params.equilibrium_test
    every = np.ones(len(rows), dtype=bool)
    if test == "friction":
        from drakegrasp.planning.friction_fast import equilibrium_rows

        return equilibrium_rows(pts, rows, ctx.params, compiled), np.full(len(rows), np.nan), every, None
    if rows.shape[1] != 3 or test not in ("ceva", "settled"):
        return (step4_mask(ctx, pts.g[rows], pts.tangents[rows], pts.normals[rows]),
                np.full(len(rows), np.nan), every, None)
    by_finger = rows.T
    G, T, N = ([c[by_finger] for c in pts.by_axis[name]] for name in ("g", "tangents", "normals"))
    residual = ceva_residual(G, T)
    if test == "ceva":
        return (residual <= ctx.params.ceva_tolerance) & positively_spanning(N), residual, every, None
    from drakegrasp.planning.settling import settle_arrays, settle_masks

    if compiled:
        from drakegrasp.planning.kernel import settle

        out = settle(ctx, rows)
    else:
        out = settle_arrays(G, N, pts.curvature[by_finger], ctx.centre_of_mass, ctx.radius_of_gyration, ctx.params)
    settled, firm = settle_masks(out, ctx.params)
    if ctx.params.disturbance_ratio <= 0:
        return settled, residual, every, None
    return settled, residual, firm, out["disturbance_displacement"] * ctx.radius_of_gyration


def ceva_residual(G, T) -> np.ndarray:
    """|p1 - p2| / max(|p1|, |p2|) of the trigonometric Ceva condition, from grasp points G and
    tangents T indexed [axis][finger] by arrays over the grasps (the reference's arithmetic)."""
    l1 = (G[0][1] - G[0][0], G[1][1] - G[1][0])
    l2 = (G[0][2] - G[0][1], G[1][2] - G[1][1])
    l3 = (G[0][0] - G[0][2], G[1][0] - G[1][2])
    dot = lambda a, i: a[0] * T[0][i] + a[1] * T[1][i]
    p1 = dot(l1, 0) * dot(l2, 1) * dot(l3, 2)
    p2 = dot(l3, 0) * dot(l1, 1) * dot(l2, 2)
    scale = np.maximum(np.abs(p1), np.abs(p2))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(scale > 0, np.abs(p1 - p2) / scale, 0.0)


def ceva_worst_residual(points, rows: np.ndarray, angle: float) -> np.ndarray:
    """Ceva's residual of each three-finger grasp (point rows of ``points``, a GraspPointSet)
    at its worst when every finger's tangent is turned by ``angle`` (rad) either way."""
    by_finger = rows.T
    G = [c[by_finger] for c in points.by_axis["g"]]
    tx, ty = (c[by_finger] for c in points.by_axis["tangents"])
    worst = np.zeros(len(rows))
    for signs in itertools.product((-1.0, 1.0), repeat=3):
        turn = np.array(signs)[:, None] * angle
        cos, sin = np.cos(turn), np.sin(turn)
        np.maximum(worst, ceva_residual(G, [tx * cos - ty * sin, tx * sin + ty * cos]), out=worst)
    return worst


def positively_spanning(N) -> np.ndarray:
    """Whether the three normals N ([axis][finger] arrays over the grasps) turn the same way
    round (n_0 x n_1, n_1 x n_2, n_2 x n_0 all of one sign)."""
    cross = lambda i, j: N[0][i] * N[1][j] - N[1][i] * N[0][j]
    c01, c12, c20 = cross(0, 1), cross(1, 2), cross(2, 0)
    return ((c01 > 0) & (c12 > 0) & (c20 > 0)) | ((c01 < 0) & (c12 < 0) & (c20 < 0))


#: Grasps whose metrics are computed together: (4 n, M) float temporaries stay in cache.
METRICS_CHUNK = 1024


@functools.lru_cache(maxsize=8)
def _metric_terms(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The reference's order of lambda_mean's terms: finger i, then its neighbours (i + 1) and
    (i - 1), then the motions +dg and -dg. Returns the fingers i and neighbours of the 2n
    sides as seen from i, and per term its side and its moved row (of [+dg fingers, -dg fingers])."""
    finger = np.repeat(np.arange(n), 2)
    neighbour = np.stack([(np.arange(n) + 1) % n, (np.arange(n) - 1) % n], axis=1).ravel()
    side_of_term = np.repeat(np.arange(2 * n), 2)
    moved_row = np.repeat(finger, 2) + n * np.tile([0, 1], 2 * n)
    return finger, neighbour, side_of_term, moved_row


def grasp_metrics(ctx: PlanningContext, rows: np.ndarray, sigma: int) -> tuple[np.ndarray, np.ndarray]:
    """lambda_mean and grasp polygon area of grasps given as cyclically ordered point rows.

    lambda_mean averages, over every finger i, its two neighbours and both motions, the
    length gradients that stretch (sigma = +1) or shrink (sigma = -1) the side. The 4n terms
    of a grasp are rows of one (4n, M) array; the arithmetic and the order of the sum are the
    reference's.
    """
    if len(rows) > METRICS_CHUNK:
        parts = [grasp_metrics(ctx, rows[lo:lo + METRICS_CHUNK], sigma) for lo in range(0, len(rows), METRICS_CHUNK)]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    pts, dg = ctx.points, ctx.params.path_displacement
    n = rows.shape[1]
    finger, neighbour, side_of_term, moved_row = _metric_terms(n)
    by_finger = rows.T
    (gx, gy), motions = pts.by_axis["g"], pts.by_axis["motions"].reshape(-1)
    X, Y = gx[by_finger], gy[by_finger]  # (finger, grasp)
    n_points = len(gx)
    moved = np.concatenate([by_finger + 2 * n_points, by_finger])  # x of g_plus, then of g_minus
    MX, MY = motions[moved], motions[moved + 3 * n_points]
    base = lengths_xy((X[finger], Y[finger]), (X[neighbour], Y[neighbour]))
    other = neighbour[side_of_term]
    grad = (lengths_xy((MX[moved_row], MY[moved_row]), (X[other], Y[other])) - base[side_of_term]) / dg
    terms = np.maximum(sigma * grad, 0.0)  # |grad| where sigma grad > 0, else 0
    total = np.zeros(len(rows))
    for term in terms:
        total += term
    nxt = (np.arange(n) + 1) % n
    cross = X * Y[nxt] - X[nxt] * Y
    twice = np.zeros(len(rows))
    for c in cross:
        twice += c
    return total / (4 * n), np.abs(0.5 * twice)


def lengths_xy(p: list, q: list) -> np.ndarray:
    """:func:`lengths` of points given as [x, y] coordinate arrays (the same operations)."""
    dx, dy = p[0] - q[0], p[1] - q[1]
    return np.sqrt(dx * dx + dy * dy)


class FoundCollector:
    """Accumulates immobilizing grasps and rejection counts across blocks. ``compiled``: step 4
    with friction and the metrics run in the compiled kernel (the same results)."""

    def __init__(self, n_fingers: int, compiled: bool = False):
        self.n_fingers = n_fingers
        self.compiled = compiled
        self.rejected = {name: 0 for name in STEP_NAMES}
        self.parts: list[tuple] = []
        self.n_trials = 0

    def finish_block(self, ctx, rows, keys, sigma):
        """Steps 3, 4 and the metrics on the survivors of steps 1 and 2."""
        ok3 = step3_mask(ctx, ctx.points.g[rows], sigma)
        self.rejected["step3"] += int(np.count_nonzero(~ok3))
        self.finish_after_step3(ctx, rows[ok3], keys[ok3], sigma)

    def finish_after_step3(self, ctx, rows, keys, sigma):
        """Step 4 and the metrics on the survivors of steps 1 to 3."""
        ok4, residual, firm, slide = step4_rows(ctx, rows, self.compiled)
        self.rejected["step4"] += int(np.count_nonzero(~ok4))
        self.finish_after_step4(ctx, rows[ok4], keys[ok4], residual[ok4], sigma, firm=firm[ok4],
                                slide=None if slide is None else slide[ok4])

    def finish_after_step4(self, ctx, rows, keys, residual, sigma, metrics=None, known=None, firm=None,
                           slide=None):
        """The stiffness step (``firm``: the rows that pass it; None: all) and the feasibility steps
        (with each row's predicted ``slide`` under load, m, or None) on the survivors of steps 1 to 4,
        then the metrics of the immobilizing grasps, by ``metrics``
        (same signature as :func:`grasp_metrics`, its default), or ``known`` (lambda_mean, area) of
        every row where they were computed already."""
        if not len(rows):
            return
        firm = np.ones(len(rows), dtype=bool) if firm is None else firm
        apart, clear = feasibility_masks(ctx, rows, slide)
        self.rejected["stiffness"] += int(np.count_nonzero(~firm))
        self.rejected["finger_gap"] += int(np.count_nonzero(firm & ~apart))
        self.rejected["segment_end"] += int(np.count_nonzero(firm & apart & ~clear))
        ok = firm & apart & clear
        if not ok.all():
            rows, keys, residual = rows[ok], keys[ok], residual[ok]
            known = None if known is None else (known[0][ok], known[1][ok])
        if len(rows):
            if known is not None:
                lam, area = known
            else:
                if metrics is None and self.compiled:
                    from drakegrasp.planning.kernel import grasp_metrics as metrics
                lam, area = (metrics or grasp_metrics)(ctx, rows, sigma)
            self.parts.append((rows, keys, np.full(len(rows), sigma < 0), lam, area, residual))

    def immobilizing_set(self) -> ImmobilizingSet:
        if not self.parts:
            return ImmobilizingSet(np.zeros((0, self.n_fingers), np.int64), np.zeros(0, np.int64),
                                   np.zeros(0, bool), np.zeros(0), np.zeros(0))
        rows, keys, io, lam, area, residual = (np.concatenate(x) for x in zip(*self.parts))
        if len(keys) > 1 and not np.all(keys[1:] > keys[:-1]):  # in enumeration order already: most often
            order = np.argsort(keys, kind="stable")
            rows, keys, io, lam, area, residual = (x[order] for x in (rows, keys, io, lam, area, residual))
        return ImmobilizingSet(rows, keys, io, lam, area, ceva_residual=residual)


def combination_blocks(ctx: PlanningContext, chunk: int = CHUNK_CANDIDATES):
    """Yield (combo, rows (M, n_f) in enumeration order, candidate indices) block by block."""
    pts = ctx.points
    first = 0
    for combo in ctx.combinations:
        counts = [int(pts.counts()[i]) for i in combo]
        total = int(np.prod(counts, dtype=np.int64))
        starts = np.array([pts.starts[i] for i in combo], dtype=np.int64)
        for lo in range(0, total, chunk):
            local = np.arange(lo, min(lo + chunk, total), dtype=np.int64)
            idx = np.stack(np.unravel_index(local, counts), axis=1)
            yield combo, idx + starts, first + local
        first += total


def evaluate_vectorized(ctx: PlanningContext) -> Evaluation:
    pts = ctx.points
    out = FoundCollector(ctx.params.n_fingers)
    n_potential = 0
    for combo, rows, candidates in combination_blocks(ctx):
        n_potential += len(rows)
        all_holes = bool(np.all(pts.is_hole[list(combo)]))
        sigmas = (+1, -1) if (all_holes and ctx.params.inside_out) else (+1,)
        rows = cyclic_order(rows, pts.g)
        for sigma in sigmas:
            out.n_trials += len(rows)
            table = side_stretch_table(ctx, rows, sigma)
            ok1 = step1_mask(table)
            out.rejected["step1"] += int(np.count_nonzero(~ok1))
            ok2 = step2_mask(table[ok1])
            out.rejected["step2"] += int(np.count_nonzero(~ok2))
            keep = np.flatnonzero(ok1)[ok2]
            out.finish_block(ctx, rows[keep], 2 * candidates[keep] + (sigma < 0), sigma)
    return Evaluation(n_potential=n_potential, n_trials=out.n_trials, rejected=out.rejected,
                      found=out.immobilizing_set())
