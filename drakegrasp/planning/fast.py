"""The fast planner: exact LMG for three fingers with per-pair tables and packed bitsets.

With three fingers every pair of fingers is a side of the grasp polygon, and
each clause of steps 1 and 2 compares one side's length before and after its
two ends move by u_a, u_b in {-1, 0, +1} x dg. So for every pair of segments
(X, Y) a table S_XY[u_x, u_y][x, y] ("this side stretches") is computed once
over the two segments' points; a candidate (a, b, c) passes the clause of the
joint motion u when S_AB[a, b] | S_BC[b, c] | S_AC[a, c]. Step 3 is a property
of each side as well (its two test points lie in the grown object; decided
only for the entries that candidates alive after step 2 use), and so is the
positive-spanning half of step 4 (the sign of n_x x n_y): pair tables joined
with AND. The pair tables cost O(n^2) against the O(n^3) candidates.

For each combination the candidates are rows (a, b), each a bitset over the
points c of the third segment, 64 to a machine word, evaluated in blocks of
rows by broadcasting, with the motions as an array axis. Ceva's condition
(which needs all three fingers) and the metrics run on the survivors with the
vectorized planner's array code. Other finger counts use the vectorized
planner.

The tables use the same length formula, operands and tolerance as the other
planners, so the three agree exactly, not just approximately.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from drakegrasp.planning.evaluation import Evaluation, PlanningContext
from drakegrasp.planning.vectorized import FoundCollector, evaluate_vectorized

WORD_BITS = 64
ALL_ONES = np.uint64(0xFFFFFFFFFFFFFFFF)
ZERO = np.uint64(0)
#: The 26 joint motions of step 2 as indices 0, 1, 2 for u = -1, 0, +1.
MOTIONS = [u for u in itertools.product((0, 1, 2), repeat=3) if u != (1, 1, 1)]
#: Step 1's six single-finger motions (one non-zero entry); step 2 adds the other 20.
SINGLE = np.array([u for u in MOTIONS if sum(x != 1 for x in u) == 1])
JOINT = np.array([u for u in MOTIONS if sum(x != 1 for x in u) > 1])
#: Candidate words per block and motion; bounds the temporaries to about
#: 20 motions x 8 bytes x BLOCK_WORDS (a few MB).
BLOCK_WORDS = 1 << 14
#: Segment pairs with at least this many point pairs get their tables by broadcasting;
#: smaller ones are computed together on gathered arrays (fewer, larger numpy calls).
BROADCAST_MIN_ENTRIES = 1024
#: Survivors of step 3 gathered before step 4 and the metrics run on them (bounds memory).
SURVIVOR_CHUNK = 1 << 18


def _pack(table: np.ndarray, words: int) -> np.ndarray:
    """bool[..., n] -> uint64[..., words]; bit k of word w is entry 64 w + k."""
    n = table.shape[-1]
    padded = np.zeros(table.shape[:-1] + (words * WORD_BITS,), dtype=bool)
    padded[..., :n] = table
    bits = np.packbits(padded, axis=-1, bitorder="little")
    return np.ascontiguousarray(bits).view("<u8").astype(np.uint64, copy=False)


def _length_xy(p: list, q: list) -> np.ndarray:
    """|p - q| from coordinate arrays; the same operations as ``vectorized.lengths``."""
    dx, dy = p[0] - q[0], p[1] - q[1]
    return np.sqrt(dx * dx + dy * dy)


class _FlatTables:
    """Per-entry arrays being filled: stretch, side length, step-3 test points, normal turn."""

    def __init__(self, n: int):
        self.stretch = np.zeros((3, 3, n), dtype=bool)
        self.base = np.empty(n)
        self.tests = np.empty((n, 2, 2))
        self.turn = np.empty((2, n), dtype=bool)

    def fill(self, ctx: PlanningContext, sigma: int, where: slice, X: list, Y: list) -> None:
        """Entries ``where`` from points X (first segment) against Y: [motion or normal][axis]."""
        base = _length_xy(X[1], Y[1])
        for ux in range(3):
            for uy in range(3):
                if ux == 1 and uy == 1:
                    continue  # no motion: no change
                change = _length_xy(X[ux], Y[uy]) - base
                self.stretch[ux, uy, where] = (sigma * change > ctx.length_tolerance).ravel()
        self.base[where] = base.ravel()
        # step 3: test points moved from both ends towards each other (apart for inside-out)
        d = ctx.false_minimum_offset * sigma
        with np.errstate(invalid="ignore", divide="ignore"):
            for k in range(2):
                unit = (Y[1][k] - X[1][k]) / base
                self.tests[where, 0, k] = (X[1][k] + d * unit).ravel()
                self.tests[where, 1, k] = (Y[1][k] - d * unit).ravel()
        nx, ny = X[3], Y[3]
        cross = nx[0] * ny[1] - nx[1] * ny[0]  # as in vectorized.step4_mask
        self.turn[0, where] = (cross > 0).ravel()
        self.turn[1, where] = (cross < 0).ravel()


@dataclass
class PairTables:
    """Tables of every segment pair used with one sign sigma, stacked.

    ``stretch[ux, uy, e]`` and ``valid[e]`` are flat over entries e = offset + x n_y + y;
    ``stretch_packed[ux, uy, r, w]`` and ``valid_packed[r, w]`` have one row r = row0 + x
    per point of the pair's first segment, the second segment packed into words.
    ``valid`` and ``valid_packed`` are None until :meth:`settle_step3`.
    """

    offset: dict
    row0: dict
    stretch: np.ndarray
    valid: np.ndarray
    stretch_packed: np.ndarray
    valid_packed: np.ndarray
    turn: np.ndarray
    """bool[2, e]: [0] n_x x n_y > 0, [1] n_x x n_y < 0 (step 4's positive spanning, per side)."""
    turn_packed: np.ndarray
    tests: np.ndarray
    """float[e, 2, 2]: step 3's two test points of every entry."""
    base: np.ndarray
    """float[e]: side length of every entry."""
    packed_pairs: list
    words: int
    needed: np.ndarray
    """bool[e]: entries some candidate that passed steps 1 and 2 uses (step 3 is decided
    only for these; ``valid`` is False elsewhere, where no live candidate looks)."""

    def settle_step3(self, ctx: PlanningContext, counts: np.ndarray) -> None:
        """Step 3 for the needed entries, then its packed tables."""
        valid = np.zeros(len(self.base), dtype=bool)
        need = np.flatnonzero(self.needed & (self.base > 0))
        valid[need] = ctx.grown.contains(self.tests[need].reshape(-1, 2)).reshape(-1, 2).all(axis=1)
        packed = [_pack(valid[self.offset[(x, y)]:self.offset[(x, y)] + counts[x] * counts[y]]
                        .reshape(counts[x], counts[y]), self.words) for x, y in self.packed_pairs]
        self.valid = valid
        self.valid_packed = np.concatenate(packed, axis=0)


def build_pair_tables(ctx: PlanningContext, pairs: list[tuple[int, int]], packed_pairs: list[tuple[int, int]],
                      sigma: int, words: int) -> PairTables:
    """Flat tables of ``pairs``; packed ones (``words`` per row) of ``packed_pairs`` too.

    Small pairs are computed together on gathered point arrays, large ones one by one by
    broadcasting their two segments against each other (no gathers); both use the same
    operations as :func:`drakegrasp.planning.vectorized.lengths`.
    """
    pts, counts = ctx.points, ctx.points.counts()
    small = [p for p in pairs if counts[p[0]] * counts[p[1]] < BROADCAST_MIN_ENTRIES]
    large = [p for p in pairs if counts[p[0]] * counts[p[1]] >= BROADCAST_MIN_ENTRIES]
    offset, row0 = {}, {}
    e = r = 0
    for x, y in small + large:
        offset[(x, y)] = e
        e += counts[x] * counts[y]
    for x, y in packed_pairs:
        row0[(x, y)] = r
        r += counts[x]
    tables = _FlatTables(e)
    # coordinates as separate contiguous arrays: [motion -1, 0, +1][axis], then the normals
    coords = [[np.ascontiguousarray(m[:, k]) for k in range(2)] for m in (pts.g_minus, pts.g, pts.g_plus)]
    coords.append([np.ascontiguousarray(pts.normals[:, k]) for k in range(2)])
    if small:
        rx = np.concatenate([np.repeat(pts.rows(x), counts[y]) for x, y in small])
        ry = np.concatenate([np.tile(pts.rows(y), counts[x]) for x, y in small])
        tables.fill(ctx, sigma, slice(0, len(rx)), [[c[k][rx] for k in range(2)] for c in coords],
                    [[c[k][ry] for k in range(2)] for c in coords])
    for x, y in large:
        o = offset[(x, y)]
        sx, sy = slice(pts.starts[x], pts.starts[x + 1]), slice(pts.starts[y], pts.starts[y + 1])
        tables.fill(ctx, sigma, slice(o, o + counts[x] * counts[y]),
                    [[c[k][sx][:, None] for k in range(2)] for c in coords],
                    [[c[k][sy][None, :] for k in range(2)] for c in coords])
    np.nan_to_num(tables.tests, copy=False)
    stretch, turn = tables.stretch, tables.turn
    packed_s, packed_t = [], []
    for x, y in packed_pairs:
        o, n = offset[(x, y)], counts[x] * counts[y]
        packed_s.append(_pack(stretch[:, :, o:o + n].reshape(3, 3, counts[x], counts[y]), words))
        packed_t.append(_pack(turn[:, o:o + n].reshape(2, counts[x], counts[y]), words))
    return PairTables(offset, row0, stretch, None, np.concatenate(packed_s, axis=2), None,
                      turn, np.concatenate(packed_t, axis=1), tables.tests, tables.base,
                      packed_pairs, words, np.zeros(e, dtype=bool))


def _clauses(tables: PairTables, motions: np.ndarray, ab: np.ndarray, bc: np.ndarray, ac: np.ndarray,
             words: np.ndarray) -> None:
    """words &= AND over the motions of S_AB | S_BC | S_AC, by broadcasting (a, b, word) blocks.

    ``ab`` is bool[3, 3, n_a, n_b]; ``bc`` uint64[3, 3, n_b, W]; ``ac`` uint64[3, 3, n_a, W].
    """
    ua, ub, uc = motions[:, 0], motions[:, 1], motions[:, 2]
    side_ab = np.where(ab[ua, ub], ALL_ONES, ZERO)[..., None]
    words &= np.bitwise_and.reduce(side_ab | bc[ub, uc][:, None] | ac[ua, uc][:, :, None], axis=0)


def packing_roles(combo, counts) -> tuple[int, ...]:
    """Positions of the combination taking the roles (A, B, C): the segment packed into words
    (C) is the one that leaves the fewest words, n_A n_B ceil(n_C / 64), to process."""
    def words(c: int) -> tuple:
        a, b = (int(counts[combo[i]]) for i in range(3) if i != c)
        return (a * b * -(-int(counts[combo[c]]) // WORD_BITS), c)

    c = min(range(3), key=words)
    return tuple(i for i in range(3) if i != c) + (c,)


@dataclass
class _Live:
    """Candidate bits of a block of rows of one combination that passed steps 1 and 2."""

    combo: tuple
    first: int
    lo: int
    bits: np.ndarray


def _combination_views(tables: PairTables, combo, counts):
    """Roles, sizes and the slices of the pair tables one combination reads."""
    roles = packing_roles(combo, counts)
    A, B, C = (combo[i] for i in roles)
    n_a, n_b, n_c = int(counts[A]), int(counts[B]), int(counts[C])
    n_words = -(-n_c // WORD_BITS)
    return roles, (A, B, C), (n_a, n_b, n_c), n_words, tables.offset[(A, B)], tables.row0[(B, C)], \
        tables.row0[(A, C)]


def _steps_1_and_2(ctx: PlanningContext, tables: PairTables, combo, first: int, passed: list, live: list) -> int:
    """Steps 1 and 2 for one combination, in blocks of rows of A; keeps the blocks with live
    candidates and marks the table entries they use. Returns the number of candidates.

    The motions are symmetric under relabelling the fingers, so the segments may take the
    roles A, B, C in any order; survivors are mapped back to the enumeration order later.
    """
    counts = ctx.points.counts()
    roles, (A, B, C), (n_a, n_b, n_c), n_words, o, r_bc, r_ac = _combination_views(tables, combo, counts)
    ab = tables.stretch[:, :, o:o + n_a * n_b].reshape(3, 3, n_a, n_b)
    bc = tables.stretch_packed[:, :, r_bc:r_bc + n_b, :n_words]
    ac = tables.stretch_packed[:, :, r_ac:r_ac + n_a, :n_words]
    tail = np.full(n_words, ALL_ONES)
    if n_c % WORD_BITS:
        tail[-1] = np.uint64((1 << (n_c % WORD_BITS)) - 1)
    o_bc, o_ac = tables.offset[(B, C)], tables.offset[(A, C)]
    block = max(1, BLOCK_WORDS // (n_b * n_words))
    for lo in range(0, n_a, block):
        a = slice(lo, min(lo + block, n_a))
        bits = np.broadcast_to(tail, (a.stop - lo, n_b, n_words)).copy()
        _clauses(tables, SINGLE, ab[:, :, a], bc, ac[:, :, a], bits)
        passed[0] += int(np.bitwise_count(bits).sum())
        if not bits.any():
            continue
        _clauses(tables, JOINT, ab[:, :, a], bc, ac[:, :, a], bits)
        count = int(np.bitwise_count(bits).sum())
        passed[1] += count
        if count == 0:
            continue
        live.append(_Live(combo, first, lo, bits))
        ia, ib = np.nonzero(bits.any(axis=2))
        tables.needed[o + (ia + lo) * n_b + ib] = True
        for entries_offset, words_by_row in ((o_bc, np.bitwise_or.reduce(bits, axis=0)),
                                              (o_ac + lo * n_c, np.bitwise_or.reduce(bits, axis=1))):
            row, c = np.nonzero(_unpack(words_by_row, n_c))
            tables.needed[entries_offset + row * n_c + c] = True
    return n_a * n_b * n_c


def _unpack(words: np.ndarray, n: int) -> np.ndarray:
    """uint64[..., W] -> bool[..., n] (the inverse of ``_pack``)."""
    bits = np.unpackbits(np.ascontiguousarray(words).astype("<u8").view(np.uint8), axis=-1, bitorder="little")
    return bits[..., :n].astype(bool)


def _step_3_and_spanning(ctx: PlanningContext, tables: PairTables, block: _Live, io: bool, passed: list,
                         survivors: list, keys: list) -> None:
    """Step 3 and step 4's positive spanning on a live block; its survivors in enumeration order."""
    pts, counts = ctx.points, ctx.points.counts()
    roles, (A, B, C), (n_a, n_b, n_c), n_words, o, r_bc, r_ac = _combination_views(tables, block.combo, counts)
    bits, lo = block.bits, block.lo
    a = slice(lo, lo + bits.shape[0])
    valid_ab = tables.valid[o:o + n_a * n_b].reshape(n_a, n_b)
    bits &= (np.where(valid_ab[a], ALL_ONES, ZERO)[..., None] & tables.valid_packed[r_bc:r_bc + n_b, :n_words][None]
             & tables.valid_packed[r_ac:r_ac + n_a, :n_words][a][:, None])
    passed[2] += int(np.bitwise_count(bits).sum())
    if ctx.params.equilibrium_test == "ceva":
        # step 4's positive spanning: n_A x n_B, n_B x n_C, n_C x n_A all of one sign
        # (n_C x n_A > 0 is n_A x n_C < 0); Ceva's condition follows on the survivors
        turn_ab = tables.turn[:, o:o + n_a * n_b].reshape(2, n_a, n_b)
        turn_bc = tables.turn_packed[:, r_bc:r_bc + n_b, :n_words]
        turn_ac = tables.turn_packed[:, r_ac:r_ac + n_a, :n_words]
        pos_ab = np.where(turn_ab[0, a], ALL_ONES, ZERO)[..., None]
        neg_ab = np.where(turn_ab[1, a], ALL_ONES, ZERO)[..., None]
        bits &= ((pos_ab & turn_bc[0][None] & turn_ac[1, a][:, None])
                 | (neg_ab & turn_bc[1][None] & turn_ac[0, a][:, None]))
    ia, ib, iw = np.nonzero(bits)
    if len(ia) == 0:
        return
    unpacked = np.unpackbits(bits[ia, ib, iw].astype("<u8").view(np.uint8).reshape(-1, 8), axis=1,
                             bitorder="little")
    k, bit = np.nonzero(unpacked)
    local = [None, None, None]
    for role, index in zip(roles, (ia[k] + lo, ib[k], iw[k] * WORD_BITS + bit)):
        local[role] = index
    in_order = [int(counts[s]) for s in block.combo]
    survivors.append(np.column_stack([int(pts.starts[s]) + local[i] for i, s in enumerate(block.combo)]))
    keys.append(2 * (block.first + (local[0] * in_order[1] + local[1]) * in_order[2] + local[2]) + int(io))


def evaluate_fast(ctx: PlanningContext) -> Evaluation:
    """Exact LMG evaluation; three fingers by pair tables, other counts by the vectorized planner."""
    if ctx.params.n_fingers != 3:
        return evaluate_vectorized(ctx)
    pts, counts = ctx.points, ctx.points.counts()
    out = FoundCollector(3)
    combos = [tuple(c) for c in ctx.combinations]
    totals = [int(np.prod([int(counts[i]) for i in c], dtype=np.int64)) for c in combos]
    firsts = np.concatenate([[0], np.cumsum(totals, dtype=np.int64)])[:-1]
    n_potential = int(sum(totals))
    for sigma in (+1, -1):
        chosen = [i for i, c in enumerate(combos)
                  if sigma > 0 or (ctx.params.inside_out and bool(np.all(pts.is_hole[list(c)])))]
        if not chosen:
            continue
        out.n_trials += sum(totals[i] for i in chosen)
        group = [combos[i] for i in chosen]
        in_roles = [tuple(c[i] for i in packing_roles(c, counts)) for c in group]
        pairs = sorted({p for A, B, C in in_roles for p in ((A, B), (B, C), (A, C))})
        packed_pairs = sorted({p for A, B, C in in_roles for p in ((B, C), (A, C))})
        words = max(1, -(-int(max(counts[C] for _, _, C in in_roles)) // WORD_BITS))
        tables = build_pair_tables(ctx, pairs, packed_pairs, sigma, words)
        passed, live = [0, 0, 0], []
        total = sum(_steps_1_and_2(ctx, tables, combos[i], int(firsts[i]), passed, live) for i in chosen)
        tables.settle_step3(ctx, counts)
        survivors, keys = [], []
        n_found = 0
        for j, block in enumerate(live):
            _step_3_and_spanning(ctx, tables, block, sigma < 0, passed, survivors, keys)
            if sum(len(k) for k in keys) >= SURVIVOR_CHUNK or j == len(live) - 1:
                if keys:  # step 4 and the metrics, a bounded batch at a time
                    rows, batch_keys = np.concatenate(survivors), np.concatenate(keys)
                    n_found += len(batch_keys)
                    out.finish_after_step3(ctx, rows, batch_keys, sigma)
                survivors, keys = [], []
        out.rejected["step1"] += total - passed[0]
        out.rejected["step2"] += passed[0] - passed[1]
        out.rejected["step3"] += passed[1] - passed[2]
        out.rejected["step4"] += passed[2] - n_found  # not positively spanning; Ceva counted after
    return Evaluation(n_potential=n_potential, n_trials=out.n_trials, rejected=out.rejected,
                      found=out.immobilizing_set())
