"""The fast planner for any number of fingers: side tables, cyclic order by comparison, walk counting.

With n > 3 fingers the sides of the grasp polygon depend on each candidate's
cyclic order, so the three-finger planner's packing along one segment
(:mod:`.fast`) does not apply. What carries over is that every clause of steps
1 to 3 is a property of one side, a pair of grasp points:

- **Side tables.** For every ordered pair of segments (X, Y) that occur in one
  combination, and every point pair (x, y), a 16-bit mask: bit 3 u_x + u_y
  (u = 0, 1, 2 for -dg, 0, +dg) says "this side stretches (sigma = +1) or shrinks
  (sigma = -1) when its ends move by u_x, u_y" (the three-finger planner's
  tables, :func:`.pair_tables.build_pair_tables`), and bit ``STEP3_BIT`` that both of
  its step-3 test points lie in the grown object (decided once per pair of
  points, exactly as :func:`.vectorized.sides_pass_step3`).
- **Cyclic order**: exactly the reference's, from comparisons where they are
  certain (:mod:`.cyclic`).
- **Step 1** reads, for finger a and u = -1, +1, bit (u, 0) of side a and bit
  (0, u) of side a - 1.
- **Step 2** asks whether some motion u != 0 in {-1, 0, 1}^n stretches no side:
  a closed walk u_0 -> u_1 -> ... -> u_0 through the 3 x 3 "does not stretch"
  matrices N_a of the sides. trace(N_0 N_1 ... N_{n-1}) counts the closed walks;
  the motionless walk is one of them (plane (0, 0) never stretches), so step 2
  passes exactly when the trace is 1. Counts are kept at min(count, 2), which is
  exact for the question (it respects sums and products): O(27 n) operations
  instead of 3^n clauses. (The compiled kernel asks the same question of a
  6-state automaton, (motion, moved yet), one table lookup per side and start.)
- **Step 3** is the AND of the sides' step-3 bits.
- **Metrics.** Each of lambda_mean's 4n terms (:func:`.vectorized.grasp_metrics`)
  depends on one finger, one neighbour and the motion only: the two terms of
  every ordered point pair are tabulated once (``SideTables.terms``, the same
  arithmetic), and a grasp's lambda_mean sums its 4n table values in the same
  order, so it equals ``grasp_metrics`` to the bit; the area is computed as there.

Step 4 runs on the survivors of step 3, with :mod:`.friction_fast` for the
friction test. Candidates are enumerated in the reference planner's order, keys
2 x candidate + (inside-out), so results compare exactly. The numpy functions
here are the readable version (tested against the reference's cyclic order and
:mod:`.vectorized`'s ``step1_mask``, ``step2_mask``); the compiled kernel
(``_kernel.c: steps_n``) runs steps 1 to 3 over chunks of candidates of every
combination at once, tested against them bit for bit (the whole evaluation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakegrasp.planning import kernel
from drakegrasp.planning.context import PlanningContext
from drakegrasp.planning.cyclic import ANGLE_TIE, cyclic_permutation
from drakegrasp.planning.evaluation import Evaluation
from drakegrasp.planning.pair_tables import build_pair_tables, entry_points
from drakegrasp.planning.vectorized import FoundCollector, lengths_xy, sides_pass_step3, step4_rows

#: Bit of a side mask: both step-3 test points of the side lie in the grown object (bits 0..8 are
#: the stretch planes 3 u_x + u_y).
STEP3_BIT = 9
#: Candidates per chunk of steps 1 to 3 (bounds the temporaries: about 200 bytes each in numpy).
CANDIDATE_CHUNK = 1 << 16
#: Survivors of step 3 gathered before step 4 and the metrics run on them (bounds memory).
SURVIVOR_CHUNK = 1 << 18


def step1_from_masks(masks: np.ndarray) -> np.ndarray:
    """bool[M]: every finger moved either way stretches side a (its first end moved) or side a - 1
    (its second end moved); masks (M, n) of the sides (a, a + 1)."""
    back = np.roll(masks, 1, axis=1)
    bit = lambda x, k: (x >> k) & 1
    return np.all((bit(masks, 1) | bit(back, 3)) & (bit(masks, 7) | bit(back, 5)), axis=1)


def step2_from_masks(masks: np.ndarray) -> np.ndarray:
    """bool[M]: the only closed walk of motions that stretches no side is the motionless one."""
    planes = (masks[..., None] >> np.arange(9, dtype=np.uint16)) & 1
    N = (1 - planes.astype(np.int64)).reshape(masks.shape + (3, 3))  # N[m, a, u_a, u_{a+1}]
    walks = N[:, 0]
    for a in range(1, masks.shape[1] - 1):
        walks = np.minimum(walks @ N[:, a], 2)
    return np.einsum("mik,mki->m", walks, N[:, -1]) < 2


@dataclass
class SideTables:
    """Side masks of every ordered segment pair in use, for each sign sigma in use."""

    offsets: np.ndarray
    """int64[K * K]: first entry of the ordered pair (X, Y) of kept segments (-1: not in use); the
    entry of points (x, y) (indices within X and Y) is offsets[X K + Y] + x n_Y + y."""
    masks: dict
    """sigma -> uint16[E]."""
    terms: dict
    """sigma -> float64[E, 2]: the positive parts of sigma times the length gradients of the entry's
    side when its first point moves by +dg, -dg (two of lambda_mean's terms)."""

    @classmethod
    def of(cls, ctx: PlanningContext, segs: np.ndarray, inside_out: np.ndarray, compiled: bool) -> SideTables:
        """The tables of combinations ``segs`` (K_c, n), the inside-out ones marked."""
        k = len(ctx.points.segments)
        a, b = np.nonzero(~np.eye(segs.shape[1], dtype=bool))
        codes = lambda rows: np.unique((rows[:, a] * k + rows[:, b]).ravel())
        pairs = [divmod(int(c), k) for c in codes(segs)]
        io_pairs = {divmod(int(c), k) for c in codes(segs[inside_out])} if inside_out.any() else set()
        t = build_pair_tables(ctx, pairs, [], 1, io_pairs, compiled)
        offsets = np.full(k * k, -1, dtype=np.int64)
        for (x, y), p in t.index.items():
            offsets[x * k + y] = t.offset[p]
        rx, ry = entry_points(np.arange(int(t.offset[-1])), t)
        by_axis, dg = ctx.points.by_axis, ctx.params.path_displacement
        gx, gy = by_axis["g"]
        base = lengths_xy((gx[rx], gy[rx]), (gx[ry], gy[ry]))
        moved = [(lengths_xy((mx[rx], my[rx]), (gx[ry], gy[ry])) - base) / dg
                 for mx, my in (by_axis["g_plus"], by_axis["g_minus"])]
        masks, terms = {}, {}
        for sigma, stretch in t.stretch.items():
            bits = np.packbits(stretch, axis=0, bitorder="little")  # (2, E): planes 0-7, plane 8
            mask = bits[0].astype(np.uint16) | (bits[1].astype(np.uint16) << 8)
            passes = sides_pass_step3(ctx, (gx[rx], gy[rx]), (gx[ry], gy[ry]), sigma)
            masks[sigma] = mask | (passes.astype(np.uint16) << STEP3_BIT)
            terms[sigma] = np.ascontiguousarray(np.stack([np.maximum(sigma * grad, 0.0) for grad in moved], axis=1))
        return cls(offsets, masks, terms)


def combination_table(segs: np.ndarray, counts: np.ndarray, firsts: np.ndarray) -> np.ndarray:
    """int64 (K_c, 2 + n): the kernel's view of a group of combinations: the end of each one's
    candidates within the group (cumulative), its first candidate index in the enumeration, and
    its segments."""
    totals = np.prod(counts[segs], axis=1, dtype=np.int64)
    return np.concatenate([np.cumsum(totals)[:, None], firsts[:, None], segs], axis=1).astype(np.int64)


def _steps_numpy(ctx: PlanningContext, tables: SideTables, sigma: int, segs: np.ndarray, first: int,
                 lo: int, hi: int, passed: list) -> tuple:
    """Steps 1 to 3 of candidates lo..hi-1 (local indices) of one combination: survivors as point
    rows in cyclic order, their keys, lambda_mean and area."""
    pts = ctx.points
    counts = pts.counts()[segs]
    k = len(pts.segments)
    local = np.arange(lo, hi, dtype=np.int64)
    digits = np.stack(np.unravel_index(local, counts), axis=1)
    rows = digits + pts.starts[segs]
    perm = cyclic_permutation(rows, *pts.by_axis["g"])
    take = lambda a: np.take_along_axis(a, perm, axis=1)
    dig, seg = take(digits), segs[perm]
    entry = lambda shift: (tables.offsets[seg * k + np.roll(seg, shift, axis=1)]
                           + dig * pts.counts()[np.roll(seg, shift, axis=1)] + np.roll(dig, shift, axis=1))
    forward = entry(-1)  # side (a, a + 1), a first
    masks = tables.masks[sigma][forward]
    ok = step1_from_masks(masks)
    passed[0] += int(np.count_nonzero(ok))
    ok[ok] = step2_from_masks(masks[ok])
    passed[1] += int(np.count_nonzero(ok))
    ok &= np.all(((masks >> STEP3_BIT) & 1).astype(bool), axis=1)
    passed[2] += int(np.count_nonzero(ok))
    rows = take(rows)[ok]
    lam, area = _metrics(ctx, tables.terms[sigma], rows, forward[ok], entry(1)[ok])
    return rows, 2 * (first + local[ok]) + (sigma < 0), lam, area


def _metrics(ctx, terms: np.ndarray, rows: np.ndarray, forward: np.ndarray, backward: np.ndarray):
    """lambda_mean and area of grasps (rows in cyclic order) from the tabulated terms of their sides
    (entries from each finger to its next and to its previous neighbour), summed in the order of
    :func:`.vectorized.grasp_metrics`, which they equal to the bit."""
    n = rows.shape[1]
    total = np.zeros(len(rows))
    for i in range(n):
        for e in (forward[:, i], backward[:, i]):
            total += terms[e, 0]
            total += terms[e, 1]
    X, Y = (c[rows] for c in ctx.points.by_axis["g"])
    twice = np.zeros(len(rows))
    for i in range(n):
        j = (i + 1) % n
        twice += X[:, i] * Y[:, j] - X[:, j] * Y[:, i]
    return total / (4 * n), np.abs(0.5 * twice)


def evaluate_fingers(ctx: PlanningContext, compiled: bool | None = None) -> Evaluation:
    """Exact LMG evaluation of n-finger grasps (n >= 3) by side tables; the same results as the
    reference planner. ``compiled``: steps 1 to 3, the friction test and the metrics in the compiled
    kernel (bit for bit the numpy results); None uses it where it was built."""
    compiled = _use_kernel(compiled)
    n = ctx.params.n_fingers
    out = FoundCollector(n, compiled)
    groups = _groups(ctx, compiled)
    if groups is None:
        return Evaluation(n_potential=0, n_trials=0, rejected=out.rejected, found=out.immobilizing_set())
    n_potential, tables, group_list = groups
    for sigma, segs, firsts, total in group_list:
        out.n_trials += total
        passed = [0, 0, 0, 0]  # candidates that pass steps 1, 2, 3; step 4's rejections in the kernel
        pending, size = [], 0
        for batch in _batches(ctx, tables, sigma, segs, firsts, passed, compiled):
            if len(batch) == 5:  # step 4 done in the kernel: immobilizing grasps, kept as they are
                rows, keys, lam, area, _ = batch
                out.finish_after_step4(ctx, rows, keys, np.full(len(rows), np.nan), sigma, known=(lam, area))
                continue
            pending.append(batch)
            size += len(batch[1])
            if size >= SURVIVOR_CHUNK:
                _finish(ctx, out, pending, sigma)
                pending, size = [], 0
        _finish(ctx, out, pending, sigma)
        out.rejected["step1"] += total - passed[0]
        out.rejected["step2"] += passed[0] - passed[1]
        out.rejected["step3"] += passed[1] - passed[2]
        out.rejected["step4"] += passed[3]
    return Evaluation(n_potential=n_potential, n_trials=out.n_trials, rejected=out.rejected,
                      found=out.immobilizing_set())


def step3_survivors(ctx: PlanningContext, compiled: bool | None = None) -> np.ndarray:
    """Point rows (cyclic order) of the outside-in candidates that pass steps 1 to 3: the grasps step 4
    decides (for timing it alone)."""
    compiled = _use_kernel(compiled)
    groups = _groups(ctx, compiled)
    if groups is None:
        return np.zeros((0, ctx.params.n_fingers), dtype=np.int64)
    _, tables, group_list = groups
    sigma, segs, firsts, _ = group_list[0]
    parts = [batch[0] for batch in _batches(ctx, tables, sigma, segs, firsts, [0, 0, 0, 0], compiled, False)]
    return np.concatenate(parts) if parts else np.zeros((0, ctx.params.n_fingers), dtype=np.int64)


def _use_kernel(compiled: bool | None) -> bool:
    if compiled is None:
        return kernel.available()
    if compiled and not kernel.available():
        raise RuntimeError("the fast planner's compiled kernel was not built on this machine")
    return compiled


def _groups(ctx: PlanningContext, compiled: bool):
    """(n_potential, side tables, [(sigma, combinations, their first candidates, candidates)]): every
    combination outside-in, then those on holes only inside-out; None without combinations."""
    pts, n = ctx.points, ctx.params.n_fingers
    segs = np.array(ctx.combinations, dtype=np.int64).reshape(-1, n)
    if len(segs) == 0:
        return None
    totals = np.prod(pts.counts()[segs], axis=1, dtype=np.int64)
    firsts = np.cumsum(totals) - totals
    inside_out = np.all(pts.is_hole[segs], axis=1) & bool(ctx.params.inside_out)
    tables = SideTables.of(ctx, segs, inside_out, compiled)
    groups = [(+1, segs, firsts, int(totals.sum()))]
    if inside_out.any():
        groups.append((-1, segs[inside_out], firsts[inside_out], int(totals[inside_out].sum())))
    return int(totals.sum()), tables, groups


def _batches(ctx, tables, sigma, segs, firsts, passed, compiled, with_step4=True):
    """Survivors of steps 1 to 3 chunk by chunk: (rows, keys, lambda_mean, area), and a fifth element
    (True) where the compiled kernel applied step 4 with friction too (``with_step4``)."""
    if not compiled:
        return _numpy_batches(ctx, tables, sigma, segs, firsts, passed)
    return _compiled_batches(ctx, tables, sigma, segs, firsts, passed, with_step4)


def _numpy_batches(ctx, tables, sigma, segs, firsts, passed):
    for combo, first in zip(segs, firsts.tolist()):
        total = int(np.prod(ctx.points.counts()[combo], dtype=np.int64))
        for lo in range(0, total, CANDIDATE_CHUNK):
            yield _steps_numpy(ctx, tables, sigma, combo, first, lo, min(lo + CANDIDATE_CHUNK, total), passed)


def _compiled_batches(ctx, tables, sigma, segs, firsts, passed, with_step4):
    from drakegrasp.planning.friction_fast import MAX_FINGERS, compiled_arguments

    pts, n = ctx.points, segs.shape[1]
    comb = combination_table(segs, pts.counts(), firsts)
    counts, starts = np.ascontiguousarray(pts.counts(), dtype=np.int64), np.ascontiguousarray(pts.starts[:-1])
    friction = with_step4 and ctx.params.equilibrium_test == "friction" and n <= MAX_FINGERS
    arguments = compiled_arguments(pts, ctx.params, n) if friction else None
    total = int(comb[-1, 0])
    for lo in range(0, total, CANDIDATE_CHUNK):
        batch = kernel.steps_n(lo, min(lo + CANDIDATE_CHUNK, total), comb, n, counts, starts, tables.offsets,
                               tables.masks[sigma], tables.terms[sigma], pts.by_axis["g"], sigma < 0, ANGLE_TIE, passed,
                               arguments)
        yield batch + ((True,) if friction else ())


def _finish(ctx, out: FoundCollector, pending: list, sigma: int) -> None:
    """Step 4 of the gathered survivors of step 3 (rows, keys, lambda_mean, area), and the
    immobilizing grasps with their metrics."""
    if pending:
        rows, keys, lam, area = (np.concatenate([p[i] for p in pending]) for i in range(4))
        ok, residual, firm, slide = step4_rows(ctx, rows, out.compiled)
        out.rejected["step4"] += int(np.count_nonzero(~ok))
        out.finish_after_step4(ctx, rows[ok], keys[ok], residual[ok], sigma, known=(lam[ok], area[ok]), firm=firm[ok],
                               slide=None if slide is None else slide[ok])
