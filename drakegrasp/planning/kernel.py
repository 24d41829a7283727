"""The fast planner's compiled inner loops (``_kernel.c``), when they were built.

``pip install`` compiles ``drakegrasp/planning/_kernel.c`` where a C compiler
is available; without one the package installs all the same and the fast
planner runs its numpy code, which gives identical results (tests compare
both bit for bit). The compiled loops are the pair tables, steps 1 and 2 on
candidate words, step 3 with its bookkeeping, step 4 (Ceva's test) and the
metrics of three-finger grasps; the exact polygon test for points near the
grown object's boundary, the layout and the ranking stay in Python.
``planner="fast"`` uses them where they were built, ``planner="fast-numpy"``
never.
"""

from __future__ import annotations

import sys

import numpy as np

try:
    if sys.byteorder != "little":  # the packed tables' words are little-endian
        raise ImportError("the compiled kernel reads little-endian words")
    from drakegrasp.planning import _kernel
except ImportError:
    _kernel = None

#: Columns of a layout's per-combination table as the kernel reads it (``F_*`` in _kernel.c).
COMBINATION_FIELDS = ("unit_end", "n_words", "n_b", "n_c", "off_ab", "off_bc", "off_ac", "row_bc", "row_ac",
                      "first", "stride_a", "stride_b", "stride_c", "role_a", "role_b", "role_c",
                      "start_a", "start_b", "start_c")


def available() -> bool:
    """Whether the compiled kernel was built and loads on this machine."""
    return _kernel is not None


def combination_table(lay) -> np.ndarray:
    """int64[K, len(COMBINATION_FIELDS)]: the per-combination arrays of a fast-planner layout."""
    return np.concatenate([lay.unit_start[1:, None], lay.n_words[:, None], lay.n_roles[:, 1:], lay.pair_offsets,
                           lay.packed_rows, lay.first[:, None], lay.stride, lay.roles, lay.starts_of_roles],
                          axis=1, dtype=np.int64)


def steps_1_and_2(comb: np.ndarray, tables, sigma: int, lo: int, hi: int, passed: list):
    """Steps 1 and 2 on units lo..hi-1: (k, a, b, w, bits) of the units with candidates left,
    or None; adds to passed[0] and passed[1] the candidates that pass each step."""
    n = hi - lo
    k, a, b, w = (np.empty(n, dtype=np.int64) for _ in range(4))
    bits = np.empty(n, dtype=np.uint64)
    stretch, packed = tables.stretch[sigma], tables.packed[sigma]
    n_out, passed1, passed2 = _kernel.steps_1_2(lo, hi, comb, len(comb), stretch, stretch.shape[1], packed,
                                                 packed.shape[1], tables.words, k, a, b, w, bits)
    passed[0] += passed1
    passed[1] += passed2
    if n_out == 0:
        return None
    return k[:n_out], a[:n_out], b[:n_out], w[:n_out], bits[:n_out]


def step_3(units, comb: np.ndarray, tables, step3, io: bool, n_candidates: int, passed: list,
           with_step4: bool):
    """Step 3 on the candidates of ``units`` (``n_candidates`` bits): survivors as point rows
    (in the combination's order) and keys, in enumeration order, and their Ceva residuals.

    Entries with a test point in the containment raster's band are decided by the exact
    polygon test on both test points (where the raster says inside, the exact test agrees:
    the raster's invariant, tested in test_grasp_points). ``with_step4`` also applies step 4
    (Ceva's test and the normals' positive span); then the residuals are of the survivors of
    both steps, and step 4's rejections are added to ``passed[3]``.
    """
    k, a, b, w, bits = units
    ctx = step3.ctx
    gx, gy = ctx.points.by_axis["g"]
    raster = ctx.grown.raster
    pending = np.empty(3 * n_candidates, dtype=np.int64)
    test_points = np.empty((2, 2, len(pending)))
    n_pending = _kernel.step3_mark(len(k), k, a, b, w, bits, comb, len(comb), tables.offset, tables.n_y,
                                   tables.start_x, tables.start_y, len(tables.n_y), gx, gy, len(gx), step3.state,
                                   len(step3.state), ctx.false_minimum_offset * step3.sigma, raster.grid,
                                   raster.shape[0], raster.shape[1], float(raster.origin[0]),
                                   float(raster.origin[1]), float(raster.cell), pending, test_points, len(pending))
    if n_pending:  # both test points inside, by the exact test
        inside = ctx.grown.contains_exact_xy(test_points[:, 0, :n_pending].ravel(),
                                             test_points[:, 1, :n_pending].ravel())
        step3.record(pending[:n_pending], inside[:n_pending] & inside[n_pending:])
    rows = np.empty((n_candidates, 3), dtype=np.int64)
    keys = np.empty(n_candidates, dtype=np.int64)
    residual = np.empty(n_candidates if with_step4 else 0)
    (tx, ty), (nx, ny) = ctx.points.by_axis["tangents"], ctx.points.by_axis["normals"]
    passed3, n_out = _kernel.step3_collect(len(k), k, a, b, w, bits, comb, len(comb), step3.state,
                                           len(step3.state), int(io), rows, keys, n_candidates, int(with_step4),
                                           gx, gy, tx, ty, nx, ny, len(gx), float(ctx.params.ceva_tolerance),
                                           residual)
    passed[2] += passed3
    passed[3] += passed3 - n_out if with_step4 else 0
    return rows[:n_out], keys[:n_out], residual[:n_out] if with_step4 else None


#: Columns of fill_tables' pair table (``P_*`` in _kernel.c).
PAIR_FIELDS = ("start_x", "n_x", "start_y", "n_y", "offset", "row0", "both_signs")


def fill_tables(ctx, tables, inside_out_pairs: set) -> None:
    """Fill ``tables`` (zeroed, laid out by the numpy builder), every pair in its order."""
    pairs = np.empty((len(tables.index), len(PAIR_FIELDS)), dtype=np.int64)
    pairs[:, 0], pairs[:, 2], pairs[:, 3] = tables.start_x, tables.start_y, tables.n_y
    pairs[:, 1] = np.diff(tables.offset) // tables.n_y
    pairs[:, 4] = tables.offset[:-1]
    pairs[:, 5] = [tables.row0.get(p, -1) for p in tables.index]
    pairs[:, 6] = [p in inside_out_pairs for p in tables.index]
    motions = ctx.points.by_axis["motions"]
    negative = -1 in tables.stretch
    stretch, packed = tables.stretch[+1], tables.packed[+1]
    _kernel.fill_tables(pairs, len(pairs), motions, motions.shape[1], ctx.length_tolerance, int(negative),
                        stretch, tables.stretch[-1] if negative else stretch, stretch.shape[1], packed,
                        tables.packed[-1] if negative else packed, packed.shape[1], tables.words)


def grasp_metrics(ctx, rows: np.ndarray, sigma: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`.vectorized.grasp_metrics` of three-finger grasps (point rows), compiled."""
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    pts = ctx.points
    (gx, gy), (px, py), (mx, my) = (pts.by_axis[name] for name in ("g", "g_plus", "g_minus"))
    lam, area = np.empty(len(rows)), np.empty(len(rows))
    _kernel.metrics3(rows, len(rows), gx, gy, px, py, mx, my, len(gx), float(ctx.params.path_displacement),
                     int(sigma), lam, area)
    return lam, area
