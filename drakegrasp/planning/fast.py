"""The fast planner: exact LMG for three fingers with per-pair tables and packed bitsets.

With three fingers every pair of fingers is a side of the grasp polygon, and
each clause of steps 1 and 2 compares one side's length before and after its
two ends move by u_a, u_b in {-1, 0, +1} x dg. So for every pair of segments
(X, Y) a table S_XY[u_x, u_y][x, y] ("this side stretches") is computed once
over the two segments' points (:mod:`.pair_tables`); a candidate (a, b, c) passes the clause of the
joint motion u when S_AB[a, b] | S_BC[b, c] | S_AC[a, c]. The pair tables cost
O(n^2) against the O(n^3) candidates.

Candidates are packed 64 to a machine word along the third segment C: a *unit*
is one word of one row (a, b) of one combination. All combinations are laid
out as one sequence of units, processed in chunks of ``UNIT_CHUNK`` with the
same few numpy calls whatever the number of combinations:

1. step 1 (the six single-finger motions) on every unit, by gathering its
   rows of the tables;
2. step 2 (the other twenty motions) only on the units with a candidate left,
   which after step 1 are a few percent;
3. the surviving bits become explicit candidates; step 3 is a property of each
   side too (its two test points lie in the grown object) and is decided once
   per table entry, the first time a surviving candidate uses it;
4. step 4 and the metrics run on the survivors with the vectorized planner's
   array code.

Every temporary is bounded by the chunk sizes below, small enough to stay in
cache and out of the allocator's page-mapping path. The tables use the same
length formula, operands and tolerance as the other planners, so the three
agree exactly, not just approximately. Other finger counts use the side
tables of :mod:`.fast_fingers`.

Where the compiled kernel was built (:mod:`.kernel`), the tables, steps 1 to 4
and the metrics run there instead, loop by loop the same arithmetic as the
numpy functions here, which stay the readable version it is tested against
bit for bit (``compiled=False``, planner ``"fast-numpy"``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from drakegrasp.planning import kernel
from drakegrasp.planning.context import PlanningContext
from drakegrasp.planning.evaluation import Evaluation
from drakegrasp.planning.pair_tables import WORD_BITS, PairTables, as_words, build_pair_tables, entry_points
from drakegrasp.planning.vectorized import FoundCollector, sides_pass_step3

#: The 26 joint motions of step 2 as indices 0, 1, 2 for u = -1, 0, +1.
MOTIONS = [u for u in itertools.product((0, 1, 2), repeat=3) if u != (1, 1, 1)]
#: Step 2's twenty motions of two or three fingers (step 1 has the six of one finger).
JOINT = [u for u in MOTIONS if sum(x != 1 for x in u) > 1]
#: Units (candidate words) per chunk of steps 1 and 2: about twenty 256 KB arrays at a time.
UNIT_CHUNK = 1 << 15
#: Survivors of step 3 gathered before step 4 and the metrics run on them (bounds memory).
SURVIVOR_CHUNK = 1 << 18


def _planes(motions: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each motion (u_a, u_b, u_c): the table planes of sides AB, BC and AC."""
    m = np.array(motions)
    return m[:, 0] * 3 + m[:, 1], m[:, 1] * 3 + m[:, 2], m[:, 0] * 3 + m[:, 2]


JOINT_PLANES = _planes(JOINT)


#: roles[c]: positions of A, B, C when position c is packed (A and B keep their order).
ROLES_WITH_C_AT = np.array([[1, 2, 0], [0, 2, 1], [0, 1, 2]])


def packing_roles(n: np.ndarray) -> np.ndarray:
    """roles[k, r]: position in combination k (of n[k] points per position) of role r = A, B,
    C. The segment packed into words (C) is the one that leaves the fewest words,
    n_A n_B ceil(n_C / 64), to process (the first such position on ties)."""
    words = n[:, [1, 0, 0]] * n[:, [2, 2, 1]] * -(-n // WORD_BITS)
    return ROLES_WITH_C_AT[np.argmin(words, axis=1)]


class _Layout:
    """Per-combination arrays (index k) of a group of combinations in the roles (A, B, C),
    and the units: unit_start[k] .. unit_start[k + 1] - 1 are the n_a n_b W_k words of k."""

    def __init__(self, n_roles: np.ndarray, roles: np.ndarray, stride: np.ndarray, first: np.ndarray,
                 starts_of_roles: np.ndarray, pair_offsets: np.ndarray, packed_rows: np.ndarray):
        self.n_roles = n_roles
        self.n_a, self.n_b, self.n_c = n_roles.T
        self.n_words = -(-self.n_c // WORD_BITS)
        self.unit_start = np.zeros(len(n_roles) + 1, dtype=np.int64)
        np.cumsum(self.n_a * self.n_b * self.n_words, out=self.unit_start[1:])
        self.pair_offsets, self.packed_rows = pair_offsets, packed_rows
        self.off_ab, self.off_bc, self.off_ac = pair_offsets.T
        """First table entry of the sides AB, BC and AC."""
        self.row_bc, self.row_ac = packed_rows.T
        """First packed row of the sides BC and AC."""
        self.roles = roles
        """roles[k, r]: position in the combination of role r (0 = A, 1 = B, 2 = C)."""
        self.stride = stride
        """stride[k, r]: weight of role r's point index in the enumeration index (key // 2)."""
        self.first = first
        self.starts_of_roles = starts_of_roles

    @classmethod
    def of(cls, ctx: PlanningContext, n: np.ndarray, roles: np.ndarray, role_segs: np.ndarray,
           sides: list, first: np.ndarray, tables: PairTables) -> _Layout:
        """The layout of combinations with n[k] points per position, in the given roles."""
        in_order = np.ones_like(n)  # weights of the positions: n_1 n_2, n_2, 1
        in_order[:, 1] = n[:, 2]
        in_order[:, 0] = n[:, 1] * n[:, 2]
        offsets = tables.offset[[[tables.index[side] for side in abc] for abc in sides]]
        rows = np.array([[tables.row0[bc], tables.row0[ac]] for _, bc, ac in sides], dtype=np.int64)
        by_role = np.arange(len(n))[:, None], roles
        return cls(n[by_role], roles, in_order[by_role], first, ctx.points.starts[role_segs],
                   offsets.reshape(-1, 3), rows.reshape(-1, 2))


@dataclass
class _Units:
    """A set of units: combination k, row (a, b), word w, and their candidate bits."""

    k: np.ndarray
    a: np.ndarray
    b: np.ndarray
    w: np.ndarray
    bits: np.ndarray


def _clauses(planes: tuple, ab: np.ndarray, bc: np.ndarray, ac: np.ndarray) -> np.ndarray:
    """AND over the motions of S_AB | S_BC | S_AC, from the units' gathered table planes."""
    p_ab, p_bc, p_ac = planes
    return np.bitwise_and.reduce(ab[p_ab] | bc[p_bc] | ac[p_ac], axis=0)


def _steps_1_and_2(lay: _Layout, tables: PairTables, sigma: int, lo: int, hi: int, passed: list) -> _Units | None:
    """Steps 1 and 2 on units lo..hi-1; the units with candidates left, or None.

    Step 1 reads only the four one-end planes of each table; the other planes are gathered
    for step 2 on the few units that step 1 leaves.
    """
    u = np.arange(lo, hi, dtype=np.int64)
    k = np.searchsorted(lay.unit_start[1:], u, side="right")
    row, w = np.divmod(u - lay.unit_start[k], lay.n_words[k])
    a, b = np.divmod(row, lay.n_b[k])
    packed = tables.packed[sigma]
    e_ab = lay.off_ab[k] + row
    i_bc = (lay.row_bc[k] + b) * tables.words + w
    i_ac = (lay.row_ac[k] + a) * tables.words + w
    planes = tables.gather[sigma]
    ab = as_words(planes.signed_step1.take(e_ab, axis=1))
    bc, ac = planes.packed_step1.take(i_bc, axis=1), planes.packed_step1.take(i_ac, axis=1)
    # planes (u_x, u_y): 1 = (-1, 0), 7 = (+1, 0), 3 = (0, -1), 5 = (0, +1); each finger
    # moved either way must stretch one of its two sides: A (first of AB and of AC),
    # B (second of AB, first of BC) and C (second of BC and of AC). The packed planes' bits past
    # C's last point are 0, so C's clause clears them.
    moved = ab[:2] | ac[:2]
    moved &= ab[2:] | bc[:2]
    moved &= bc[2:] | ac[2:]
    bits = moved[0] & moved[1]
    passed[0] += int(np.bitwise_count(bits).sum())
    alive = np.flatnonzero(bits)
    if len(alive) == 0:
        return None
    e_ab, i_bc, i_ac = e_ab[alive], i_bc[alive], i_ac[alive]
    bits = bits[alive] & _clauses(JOINT_PLANES, as_words(planes.signed.take(e_ab, axis=1)),
                                  packed.take(i_bc, axis=1), packed.take(i_ac, axis=1))
    passed[1] += int(np.bitwise_count(bits).sum())
    keep = np.flatnonzero(bits)
    if len(keep) == 0:
        return None
    alive = alive[keep]
    return _Units(k[alive], a[alive], b[alive], w[alive], bits[keep])


class _Step3:
    """Step 3 per table entry (both test points of the side inside the grown object), decided
    once, the first time a surviving candidate uses the entry."""

    UNKNOWN, VALID, INVALID, PENDING = 0, 1, 2, 3

    def __init__(self, ctx: PlanningContext, tables: PairTables, sigma: int):
        self.ctx, self.tables, self.sigma = ctx, tables, sigma
        self.state = np.zeros(int(tables.offset[-1]), dtype=np.int8)

    def valid(self, entries: np.ndarray) -> np.ndarray:
        """Whether each entry passes step 3 (entries may repeat)."""
        unknown = entries[self.state[entries] == self.UNKNOWN]
        if len(unknown):
            self.state[unknown] = self.PENDING
            self.decide(np.flatnonzero(self.state == self.PENDING))
        return self.state[entries] == self.VALID

    def decide(self, entries: np.ndarray) -> None:
        """Decide step 3 of the given distinct entries now, exactly."""
        rx, ry = entry_points(entries, self.tables)
        gx, gy = self.ctx.points.by_axis["g"]
        self.record(entries, sides_pass_step3(self.ctx, (gx[rx], gy[rx]), (gx[ry], gy[ry]), self.sigma))

    def record(self, entries: np.ndarray, ok: np.ndarray) -> None:
        """Step 3 of the given distinct entries, as decided: passes where ``ok``."""
        self.state[entries] = np.where(ok, self.VALID, self.INVALID)


def _candidates(units: _Units) -> tuple[np.ndarray, np.ndarray]:
    """The set bits of the units as candidates: the unit of each and its point index c."""
    unpacked = np.unpackbits(units.bits.view(np.uint8), bitorder="little").view(bool)
    where = np.flatnonzero(unpacked)  # 1-D: much faster than np.nonzero on (n, 64)
    j = where // WORD_BITS
    return j, units.w[j] * WORD_BITS + where % WORD_BITS


def _step_3(units: _Units, lay: _Layout, step3: _Step3, io: bool, passed: list) -> tuple[np.ndarray, np.ndarray]:
    """Step 3 on the candidates of ``units``; survivors as point rows and keys in enumeration order.

    Table entries, keys and rows are linear in the point index c, so the parts that do not
    depend on c are computed once per unit.
    """
    k, a, b = units.k, units.a, units.b
    j, c = _candidates(units)
    n_c = lay.n_c[k]
    e_ab = lay.off_ab[k] + a * lay.n_b[k] + b
    e_bc, e_ac = lay.off_bc[k] + b * n_c, lay.off_ac[k] + a * n_c  # + c
    sides = step3.valid(np.concatenate([e_ab[j], e_bc[j] + c, e_ac[j] + c])).reshape(3, -1)
    ok = sides[0] & sides[1] & sides[2]
    passed[2] += int(np.count_nonzero(ok))
    j, c = j[ok], c[ok]
    stride = lay.stride[k]
    keys = (2 * (lay.first[k] + a * stride[:, 0] + b * stride[:, 1]) + int(io))[j] + (2 * stride[:, 2])[j] * c
    rows = np.empty((len(k), 3), dtype=np.int64)  # in the combination's order; C's column without c
    units_index = np.arange(len(k))
    starts = lay.starts_of_roles[k]
    for role, index in enumerate((a, b, 0)):
        rows[units_index, lay.roles[k, role]] = starts[:, role] + index
    rows = rows[j]
    rows[np.arange(len(j)), lay.roles[k, 2][j]] += c
    return rows, keys


def _compiled_chunk(comb: np.ndarray, tables: PairTables, step3: _Step3, sigma: int, lo: int, hi: int,
                    passed: list, with_step4: bool):
    """Steps 1 to 3 (and 4, ``with_step4``) of units lo..hi-1 in the compiled kernel:
    (rows, keys, Ceva residuals or None) of the survivors, or None."""
    before = passed[1]
    units = kernel.steps_1_and_2(comb, tables, sigma, lo, hi, passed)
    if units is None:
        return None
    return kernel.step_3(units, comb, tables, step3, sigma < 0, passed[1] - before, passed, with_step4)


def evaluate_fast(ctx: PlanningContext, compiled: bool | None = None) -> Evaluation:
    """Exact LMG evaluation; three fingers by packed pair tables, other counts by side tables
    (:mod:`.fast_fingers`).

    ``compiled``: fill the tables and run steps 1 to 4 and the metrics in the compiled kernel
    (:mod:`.kernel`); None uses it where it was built. The results are the same to the bit
    either way.
    """
    if compiled is None:
        compiled = kernel.available()
    elif compiled and not kernel.available():
        raise RuntimeError("the fast planner's compiled kernel was not built on this machine")
    if ctx.params.n_fingers != 3:
        from drakegrasp.planning.fast_fingers import evaluate_fingers

        return evaluate_fingers(ctx, compiled)
    pts, counts = ctx.points, ctx.points.counts()
    out = FoundCollector(3, compiled)
    segs = np.array(ctx.combinations, dtype=np.int64).reshape(-1, 3)
    if len(segs) == 0:
        return Evaluation(n_potential=0, n_trials=0, rejected=out.rejected, found=out.immobilizing_set())
    n = counts[segs]
    totals = n[:, 0] * n[:, 1] * n[:, 2]
    firsts = np.cumsum(totals) - totals
    hole = pts.is_hole[segs]
    inside_out = hole[:, 0] & hole[:, 1] & hole[:, 2] & bool(ctx.params.inside_out)
    roles = packing_roles(n)
    role_segs = segs[np.arange(len(segs))[:, None], roles]  # columns: segments A, B, C
    A, B, C = role_segs.T.tolist()
    sides = [((a, b), (b, c), (a, c)) for a, b, c in zip(A, B, C)]
    packed_pairs = sorted({p for s in sides for p in s[1:]})
    pairs = sorted({p for s in sides for p in s})
    inside_out_pairs = {p for s, io in zip(sides, inside_out.tolist()) if io for p in s}
    words = max(1, -(-int(counts[C].max()) // WORD_BITS))
    tables = build_pair_tables(ctx, pairs, packed_pairs, words, inside_out_pairs, compiled)
    groups = [(+1, slice(None))] + ([(-1, np.flatnonzero(inside_out))] if inside_out_pairs else [])
    for sigma, chosen in groups:
        lay = _Layout.of(ctx, n[chosen], roles[chosen], role_segs[chosen],
                         sides if sigma > 0 else [sides[k] for k in chosen.tolist()], firsts[chosen], tables)
        step3 = _Step3(ctx, tables, sigma)
        comb = kernel.combination_table(lay) if compiled else None
        step4_compiled = compiled and ctx.params.equilibrium_test == "ceva"
        total = int(totals[chosen].sum())
        out.n_trials += total
        passed = [0, 0, 0, 0]  # candidates that pass steps 1, 2, 3; step 4 rejections in the kernel
        survivors, keys, residuals = [], [], []
        n_units = int(lay.unit_start[-1])
        for lo in range(0, n_units, UNIT_CHUNK):
            hi = min(lo + UNIT_CHUNK, n_units)
            if compiled:
                batch = _compiled_chunk(comb, tables, step3, sigma, lo, hi, passed, step4_compiled)
            else:
                units = _steps_1_and_2(lay, tables, sigma, lo, hi, passed)
                batch = None if units is None else _step_3(units, lay, step3, sigma < 0, passed)
            if batch is not None:
                survivors.append(batch[0])
                keys.append(batch[1])
                residuals.append(batch[2] if step4_compiled else None)
            last = lo + UNIT_CHUNK >= n_units
            if keys and (last or sum(len(x) for x in keys) >= SURVIVOR_CHUNK):
                rows, batch_keys = np.concatenate(survivors), np.concatenate(keys)
                if step4_compiled:
                    out.finish_after_step4(ctx, rows, batch_keys, np.concatenate(residuals), sigma,
                                           kernel.grasp_metrics)
                else:
                    out.finish_after_step3(ctx, rows, batch_keys, sigma)
                survivors, keys, residuals = [], [], []
        out.rejected["step1"] += total - passed[0]
        out.rejected["step2"] += passed[0] - passed[1]
        out.rejected["step3"] += passed[1] - passed[2]
        out.rejected["step4"] += passed[3]
    return Evaluation(n_potential=int(totals.sum()), n_trials=out.n_trials, rejected=out.rejected,
                      found=out.immobilizing_set())
