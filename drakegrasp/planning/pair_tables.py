"""Side-stretch tables of segment pairs: the LMG steps' clauses, computed once per pair of grasp points.

A clause of steps 1 and 2 compares the length of one side of the grasp polygon
before and after its two ends move by u_x, u_y in {-1, 0, +1} x dg. For every
pair of segments (X, Y) the table S_XY[u_x, u_y][x, y] ("this side stretches")
is computed once over the two segments' points, with the same length formula,
operands and tolerance as the reference planner: the fast planners read their
clauses from it (:mod:`.fast` for three fingers, packed into words along one
segment; :mod:`.fast_fingers` for any number, as 16-bit masks).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from drakegrasp.planning import kernel
from drakegrasp.planning.context import PlanningContext
from drakegrasp.planning.vectorized import lengths_xy

WORD_BITS = 64
#: Little-endian words, so that bit k of a word is bit k % 8 of its byte k // 8 (``packbits``).
WORD = np.dtype("<u8")
#: Table planes: plane 3 u_x + u_y holds "the side stretches when its ends move by u_x, u_y";
#: plane 4 (no motion) stays False.
PLANES = [(ux, uy) for ux in range(3) for uy in range(3) if (ux, uy) != (1, 1)]
#: Step 1's planes: 3 u_x + u_y with one end moved (u = -1 or +1) and the other fixed; the
#: first end's two motions, then the second end's.
STEP1_PLANES = [1, 7, 3, 5]
#: Table entries computed per block: 64 KB float temporaries stay in cache.
TABLE_BLOCK_ENTRIES = 8192
#: Segment pairs with at least this many point pairs are computed by broadcasting their two
#: segments (no gathers); smaller ones are computed together on gathered point arrays.
BROADCAST_MIN_ENTRIES = 1024


def _fill_stretch(tables: dict, lo: int, hi: int, shape: tuple, tolerance: float, X: list, Y: list) -> None:
    """Planes of entries lo..hi-1 of the tables (sigma -> bool[9, E]) from points X against Y,
    given as [motion -1, 0, +1][axis] arrays broadcasting to ``shape``; each length change is
    computed once for both signs."""
    base = lengths_xy(X[1], Y[1])
    for ux, uy in PLANES:
        change = lengths_xy(X[ux], Y[uy])
        change -= base
        for sigma, out in tables.items():
            target = out[3 * ux + uy, lo:hi].reshape(shape)
            if sigma > 0:  # sigma * change > tolerance, without the product
                np.greater(change, tolerance, out=target)
            else:
                np.less(change, -tolerance, out=target)


@dataclass
class PairTables:
    """Tables of every segment pair used, for each sign sigma in use.

    ``stretch[sigma][plane, e]`` is flat over entries e = offset[p] + x n_y + y of pair
    p = (X, Y); ``packed[sigma][plane, r * words + w]`` has one row r = row0[(X, Y)] + x per
    point of a packed pair's first segment, its second segment packed into words. The sigma =
    -1 planes are filled for the pairs that inside-out grasps use (and, in passing, for the
    small gathered pairs); elsewhere they stay False and are never read.
    """

    index: dict
    """(X, Y) -> pair number p, in the order of p."""
    offset: np.ndarray
    """int64[P + 1]: entries of pair p are offset[p] .. offset[p + 1] - 1."""
    start_x: np.ndarray
    """int64[P]: first point row of the first segment X of each pair."""
    start_y: np.ndarray
    """int64[P]: first point row of the second segment Y of each pair."""
    n_y: np.ndarray
    """int64[P]: points of the second segment of each pair."""
    row0: dict
    stretch: dict
    packed: dict
    words: int
    gather: dict
    """sigma -> :class:`GatherPlanes`."""


@dataclass
class GatherPlanes:
    """The tables as step 1 and 2 gather them: flat entries as int8 -1 (stretches) or 0, which
    widen to whole words of ones or zeros, and step 1's planes contiguous."""

    signed: np.ndarray
    """int8[9, E]: -stretch."""
    signed_step1: np.ndarray
    """int8[4, E]: the planes STEP1_PLANES of ``signed``."""
    packed_step1: np.ndarray
    """WORD[4, rows x words]: the planes STEP1_PLANES of ``packed``."""

    @classmethod
    def of(cls, stretch: np.ndarray, packed: np.ndarray) -> GatherPlanes:
        signed = np.negative(stretch.view(np.int8))
        return cls(signed, signed[STEP1_PLANES], packed[STEP1_PLANES])


def as_words(signed: np.ndarray) -> np.ndarray:
    """int8 0 / -1 as words of zeros / ones (sign extension; much faster than np.where)."""
    return signed.astype(np.int64).view(WORD)


def build_pair_tables(ctx: PlanningContext, pairs: list[tuple[int, int]], packed_pairs: list[tuple[int, int]],
                      words: int, inside_out_pairs: set, compiled: bool = False) -> PairTables:
    """Flat tables of ``pairs``; packed ones (``words`` per row) of ``packed_pairs`` too; the
    sigma = -1 planes of ``inside_out_pairs`` as well when there are any. ``compiled`` fills
    them in the compiled kernel (the same values; no ``gather`` planes, which only the numpy
    steps read)."""
    pts = ctx.points
    counts, starts = pts.counts().tolist(), pts.starts.tolist()
    small = [p for p in pairs if counts[p[0]] * counts[p[1]] < BROADCAST_MIN_ENTRIES]
    large = [p for p in pairs if counts[p[0]] * counts[p[1]] >= BROADCAST_MIN_ENTRIES]
    ordered = small + large
    offset_list = list(itertools.accumulate((counts[x] * counts[y] for x, y in ordered), initial=0))
    t = PairTables(index={pair: p for p, pair in enumerate(ordered)},
                   offset=np.array(offset_list, dtype=np.int64),
                   start_x=np.array([starts[x] for x, _ in ordered], dtype=np.int64),
                   start_y=np.array([starts[y] for _, y in ordered], dtype=np.int64),
                   n_y=np.array([counts[y] for _, y in ordered], dtype=np.int64),
                   row0={}, stretch={}, packed={}, words=words, gather={})
    n_rows = 0
    for x, y in packed_pairs:
        t.row0[(x, y)] = n_rows
        n_rows += counts[x]
    sigmas = (+1, -1) if inside_out_pairs else (+1,)
    stretch = t.stretch
    for sigma in sigmas:
        stretch[sigma] = np.zeros((9, offset_list[-1]), dtype=bool)
        t.packed[sigma] = np.zeros((9, n_rows * words), dtype=WORD)
    if compiled:
        kernel.fill_tables(ctx, t, inside_out_pairs)
        return t
    tol = ctx.length_tolerance
    coords = [pts.by_axis[name] for name in ("g_minus", "g", "g_plus")]  # [motion -1, 0, +1][axis]
    n_small = offset_list[len(small)]
    for lo in range(0, n_small, TABLE_BLOCK_ENTRIES):  # both signs: cheap beside the lengths
        hi = min(lo + TABLE_BLOCK_ENTRIES, n_small)
        rx, ry = entry_points(np.arange(lo, hi), t)
        _fill_stretch(stretch, lo, hi, (hi - lo,), tol, [[c[k][rx] for k in range(2)] for c in coords],
                      [[c[k][ry] for k in range(2)] for c in coords])
    for p in range(len(small), len(ordered)):
        x, y = ordered[p]
        n_x, n_y, o = counts[x], counts[y], offset_list[p]
        sy = slice(starts[y], starts[y + 1])
        Y = [[c[k][sy][None, :] for k in range(2)] for c in coords]
        signs = stretch if (x, y) in inside_out_pairs else {+1: stretch[+1]}
        step = max(1, TABLE_BLOCK_ENTRIES // n_y)
        for r in range(0, n_x, step):
            r1 = min(r + step, n_x)
            sx = slice(starts[x] + r, starts[x] + r1)
            _fill_stretch(signs, o + r * n_y, o + r1 * n_y, (r1 - r, n_y), tol,
                          [[c[k][sx][:, None] for k in range(2)] for c in coords], Y)
    for sigma in sigmas:
        as_bytes = t.packed[sigma].view(np.uint8).reshape(9, n_rows, words * 8)
        for x, y in packed_pairs:
            if sigma < 0 and (x, y) not in inside_out_pairs:
                continue
            n_x, n_y, o, r0 = counts[x], counts[y], offset_list[t.index[(x, y)]], t.row0[(x, y)]
            bits = np.packbits(stretch[sigma][:, o:o + n_x * n_y].reshape(9, n_x, n_y), axis=-1,
                               bitorder="little")
            as_bytes[:, r0:r0 + n_x, :bits.shape[-1]] = bits
        t.gather[sigma] = GatherPlanes.of(stretch[sigma], t.packed[sigma])
    return t


def entry_points(entries: np.ndarray, tables: PairTables) -> tuple[np.ndarray, np.ndarray]:
    """Point rows (x, y) of flat table entries."""
    p = np.searchsorted(tables.offset[1:], entries, side="right")
    x, y = np.divmod(entries - tables.offset[p], tables.n_y[p])
    x += tables.start_x[p]
    y += tables.start_y[p]
    return x, y
