"""The fast planner: exact LMG for three fingers with per-pair tables and packed bitsets.

With three fingers every pair of fingers is a side of the grasp polygon, and
each clause of steps 1 and 2 compares one side's length before and after its
two ends move by u_a, u_b in {-1, 0, +1} x dg. So for every pair of segments
(X, Y) a table S_XY[u_x, u_y][x, y] of "this side stretches" is computed once
over the two segments' points; a candidate (a, b, c) then passes a clause when
S_AB[a, b] | S_BC[b, c] | S_AC[a, c] holds. The tables of the third segment's
axis are packed 64 candidates to a machine word, so each clause over a whole
segment combination is a handful of word-wide OR/AND operations. Steps 3 and 4
and the metrics run only on the survivors, with the vectorized planner's array
code. Other finger counts use the vectorized planner.

The tables use the same length formula, operands and tolerance as the other
planners, so the three agree exactly, not just approximately.
"""

from __future__ import annotations

import itertools

import numpy as np

from drakegrasp.planning.evaluation import Evaluation, PlanningContext
from drakegrasp.planning.vectorized import FoundCollector, evaluate_vectorized, lengths

WORD_BITS = 64
ALL_ONES = np.uint64(0xFFFFFFFFFFFFFFFF)
#: The 26 joint motions of step 2 as indices 0, 1, 2 for u = -1, 0, +1.
MOTIONS = [u for u in itertools.product((0, 1, 2), repeat=3) if u != (1, 1, 1)]
#: Step 1's six single-finger motions are the motions with one non-zero entry.
SINGLE = [u for u in MOTIONS if sum(x != 1 for x in u) == 1]
#: Rows (a, b) of one segment combination processed at once; bounds the bitset memory
#: to about 26 * 8 * BLOCK_ROWS * words bytes.
BLOCK_ROWS = 1 << 14


class PairTables:
    """Stretch tables of every pair of segments, computed on first use and kept."""

    def __init__(self, ctx: PlanningContext, sigma: int):
        self.ctx, self.sigma = ctx, sigma
        self._bool: dict[tuple[int, int], np.ndarray] = {}
        self._packed: dict[tuple[int, int], np.ndarray] = {}

    def table(self, x: int, y: int) -> np.ndarray:
        """bool[3, 3, n_x, n_y]: side (x-point, y-point) stretches under motion (u_x, u_y)."""
        key = (x, y)
        if key not in self._bool:
            pts = self.ctx.points
            rx, ry = pts.rows(x), pts.rows(y)
            moved_x = [pts.g_minus[rx], pts.g[rx], pts.g_plus[rx]]
            moved_y = [pts.g_minus[ry], pts.g[ry], pts.g_plus[ry]]
            base = lengths(moved_x[1][:, None], moved_y[1][None, :])
            out = np.empty((3, 3, len(rx), len(ry)), dtype=bool)
            for ux in range(3):
                for uy in range(3):
                    change = lengths(moved_x[ux][:, None], moved_y[uy][None, :]) - base
                    out[ux, uy] = self.sigma * change > self.ctx.length_tolerance
            self._bool[key] = out
        return self._bool[key]

    def packed(self, x: int, y: int) -> np.ndarray:
        """uint64[3, 3, n_x, words]: ``table(x, y)`` with the y axis packed into words."""
        key = (x, y)
        if key not in self._packed:
            t = self.table(x, y)
            n_y = t.shape[-1]
            words = -(-n_y // WORD_BITS)
            padded = np.zeros(t.shape[:-1] + (words * WORD_BITS,), dtype=bool)
            padded[..., :n_y] = t
            bits = np.packbits(padded, axis=-1, bitorder="little")
            self._packed[key] = np.ascontiguousarray(bits).view("<u8").astype(np.uint64, copy=False)
        return self._packed[key]


def _expand(t: np.ndarray) -> np.ndarray:
    """bool[..., n_a, n_b] -> uint64[..., n_a, n_b, 1] of all-ones or all-zeros words."""
    return np.where(t, ALL_ONES, np.uint64(0))[..., None]


def _clauses(motions, ab, bc, ac, a_rows, b_rows):
    """uint64[len(motions), len(a_rows), words]: clause words for candidate rows (a, b)."""
    ua = np.array([u[0] for u in motions])
    ub = np.array([u[1] for u in motions])
    uc = np.array([u[2] for u in motions])
    return _expand(ab[ua, ub][:, a_rows, b_rows]) | bc[ub, uc][:, b_rows] | ac[ua, uc][:, a_rows]


def _survivors(ctx: PlanningContext, tables: PairTables, combo, out: FoundCollector, first: int):
    """Steps 1 and 2 for one segment combination; returns candidate rows and their indices."""
    pts = ctx.points
    A, B, C = combo
    n_a, n_b, n_c = (int(pts.counts()[i]) for i in combo)
    ab, bc, ac = tables.table(A, B), tables.packed(B, C), tables.packed(A, C)
    words = bc.shape[-1]
    tail = np.full(words, ALL_ONES)
    if n_c % WORD_BITS:
        tail[-1] = np.uint64((1 << (n_c % WORD_BITS)) - 1)
    total = n_a * n_b * n_c
    passed1 = 0
    found_rows = []
    for lo in range(0, n_a * n_b, BLOCK_ROWS):
        pair = np.arange(lo, min(lo + BLOCK_ROWS, n_a * n_b))
        a_rows, b_rows = pair // n_b, pair % n_b
        ok1 = np.bitwise_and.reduce(_clauses(SINGLE, ab, bc, ac, a_rows, b_rows), axis=0) & tail
        passed1 += int(np.bitwise_count(ok1).sum())
        live = np.flatnonzero(ok1.any(axis=1))
        if len(live) == 0:
            continue
        ok2 = ok1[live] & np.bitwise_and.reduce(
            _clauses(MOTIONS, ab, bc, ac, a_rows[live], b_rows[live]), axis=0)
        r, w = np.nonzero(ok2)
        if len(r) == 0:
            continue
        bits = np.unpackbits(ok2[r, w].astype("<u8").view(np.uint8).reshape(-1, 8), axis=1, bitorder="little")
        k, bit = np.nonzero(bits)
        c = w[k] * WORD_BITS + bit
        pair_index = pair[live[r[k]]]
        found_rows.append(np.stack([pair_index // n_b, pair_index % n_b, c], axis=1))
    local = np.concatenate(found_rows) if found_rows else np.zeros((0, 3), np.int64)  # enumeration order
    out.rejected["step1"] += total - passed1
    out.rejected["step2"] += passed1 - len(local)
    rows = local + np.array([pts.starts[A], pts.starts[B], pts.starts[C]])
    return rows, first + (local[:, 0] * n_b + local[:, 1]) * n_c + local[:, 2]


def evaluate_fast(ctx: PlanningContext) -> Evaluation:
    """Exact LMG evaluation; three fingers by pair tables, other counts by the vectorized planner."""
    if ctx.params.n_fingers != 3:
        return evaluate_vectorized(ctx)
    pts = ctx.points
    out = FoundCollector(3)
    tables = {+1: PairTables(ctx, +1), -1: PairTables(ctx, -1)}
    first = 0
    for combo in ctx.combinations:
        total = int(np.prod([int(pts.counts()[i]) for i in combo], dtype=np.int64))
        all_holes = bool(np.all(pts.is_hole[list(combo)]))
        for sigma in ((+1, -1) if (all_holes and ctx.params.inside_out) else (+1,)):
            out.n_trials += total
            rows, candidates = _survivors(ctx, tables[sigma], combo, out, first)
            out.finish_block(ctx, rows, 2 * candidates + (sigma < 0), sigma)
        first += total
    return Evaluation(n_potential=first, n_trials=out.n_trials, rejected=out.rejected,
                      found=out.immobilizing_set())
