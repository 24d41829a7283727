"""The fast planner's compiled inner loops (``_kernel.c``), when they were built.

``pip install`` compiles ``drakegrasp/planning/_kernel.c`` where a C compiler
is available; without one the package installs all the same and the fast
planner runs its numpy code, which gives identical results (tests compare
both bit for bit). The compiled loops are the pair tables, steps 1 and 2 on
candidate words, step 3 with its bookkeeping and step 4 (Ceva's test) of
three-finger grasps; steps 1 to 3 of n-finger grasps with their metrics
(:mod:`.fast_fingers`); step 4 with friction (:mod:`.friction_fast`) and the
metrics for any number of fingers. The exact polygon test for points near the
grown object's boundary, the layout and the ranking stay in Python.
``planner="fast"`` uses them where they were built, ``planner="fast-numpy"``
never.
"""

from __future__ import annotations

import math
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
    """:func:`.vectorized.grasp_metrics` of grasps given as point rows (fingers in cyclic order), compiled."""
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    pts = ctx.points
    (gx, gy), (px, py), (mx, my) = (pts.by_axis[name] for name in ("g", "g_plus", "g_minus"))
    lam, area = np.empty(len(rows)), np.empty(len(rows))
    _kernel.metrics(rows, len(rows), rows.shape[1], gx, gy, px, py, mx, my, len(gx),
                    float(ctx.params.path_displacement), int(sigma), lam, area)
    return lam, area


def friction_arguments(contacts, tangents, normals, mu: float, f: float, n: int, tables, tolerances) -> tuple:
    """The kernel's arguments of the friction test of n-finger grasps: contacts, tangents and normals are
    (x, y) arrays over the points, ``tables`` are :func:`.friction_fast.index_tables` of n fingers,
    ``tolerances`` its (SINGULAR_VOLUME, BARYCENTRIC_SLACK, MIN_GRASP_SIZE)."""
    pairs, triples, tetra = tables
    return (contacts[0], contacts[1], tangents[0], tangents[1], normals[0], normals[1], float(mu),
            1.0 / math.sqrt(1.0 + mu * mu), 1.0 - f, f / (2 * n), pairs, len(pairs), triples, len(triples), tetra,
            len(tetra), *map(float, tolerances))


def friction(rows: np.ndarray, arguments: tuple) -> np.ndarray:
    """:func:`.friction_fast.equilibrium` of grasps given as point rows (M, n), compiled (``arguments``:
    :func:`friction_arguments`)."""
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    out = np.empty(len(rows), dtype=np.uint8)
    cx, cy, tx, ty, nx, ny, mu, scale, keep, delta, *tables = arguments
    _kernel.friction(rows, len(rows), rows.shape[1], cx, cy, tx, ty, nx, ny, len(cx), mu, scale, keep, delta, *tables,
                     out)
    return out.view(bool)


def steps_n(lo: int, hi: int, comb: np.ndarray, fingers: int, counts: np.ndarray, starts: np.ndarray,
            offsets: np.ndarray, masks: np.ndarray, terms: np.ndarray, g: tuple, io: bool, angle_tie: float,
            passed: list, friction_args: tuple | None = None):
    """Steps 1 to 3 of candidates lo..hi-1 of a group of n-finger combinations (the table of
    :func:`.fast_fingers.combination_table`, side masks and terms of :class:`.fast_fingers.SideTables`;
    ``angle_tie``: :data:`.cyclic.ANGLE_TIE`): (rows in cyclic order, keys, lambda_mean, area) of the
    survivors; adds to passed[0..2] the candidates that pass steps 1, 2 and 3. With ``friction_args``
    (:func:`friction_arguments`) also step 4 with friction: the survivors are those in equilibrium,
    and passed[3] counts the ones it rejects."""
    cap = hi - lo
    rows = np.empty((cap, fingers), dtype=np.int64)
    keys = np.empty(cap, dtype=np.int64)
    lam, area = np.empty(cap), np.empty(cap)
    n_out, p1, p2, p3 = _kernel.steps_n(lo, hi, comb, len(comb), fingers, counts, starts, len(counts), offsets, masks,
                                        terms, len(masks), g[0], g[1], len(g[0]), int(io), float(angle_tie), rows,
                                        keys, lam, area, friction_args)
    passed[0] += p1
    passed[1] += p2
    passed[2] += p3
    if friction_args is not None:
        passed[3] += p3 - n_out
    return rows[:n_out], keys[:n_out], lam[:n_out], area[:n_out]


def cyclic_orders(rows: np.ndarray, gx: np.ndarray, gy: np.ndarray, angle_tie: float) -> np.ndarray:
    """:func:`.cyclic.cyclic_permutation` of grasps given as point rows (M, n > 3), compiled (the code
    steps_n orders candidates with)."""
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    perm = np.empty(rows.shape, dtype=np.int64)
    _kernel.cyclic_orders(rows, len(rows), rows.shape[1], np.ascontiguousarray(gx, dtype=float),
                          np.ascontiguousarray(gy, dtype=float), len(gx), float(angle_tie), perm)
    return perm


def settle(ctx, rows: np.ndarray, points=None) -> dict:
    """:func:`.settling.settle_arrays` of three-finger grasps given as point rows of ``points`` (default
    ``ctx.points``), compiled: the same figures to the bit."""
    from drakegrasp.planning.settling import SETTLE_NEWTON_STEPS, SPAN_TOLERANCE

    pts, p = points if points is not None else ctx.points, ctx.params
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    n = len(rows)
    out = {name: np.empty(n, dtype=np.uint8) for name in ("spans", "stable")}
    out.update({name: np.empty(n) for name in ("displacement", "rotation", "least_force", "disturbance_displacement",
                                                 "disturbance_rotation", "disturbance_force")})
    (gx, gy), (nx, ny) = pts.by_axis["g"], pts.by_axis["normals"]
    kappa = np.ascontiguousarray(pts.curvature, dtype=float)
    _kernel.settle(rows, n, gx, gy, nx, ny, kappa, len(gx), float(p.finger_radius), float(p.finger_compliance),
                   float(p.disturbance_ratio), float(ctx.radius_of_gyration), float(ctx.centre_of_mass[0]),
                   float(ctx.centre_of_mass[1]), SETTLE_NEWTON_STEPS, SPAN_TOLERANCE, out["spans"], out["stable"],
                   out["displacement"], out["rotation"], out["least_force"], out["disturbance_displacement"],
                   out["disturbance_rotation"], out["disturbance_force"])
    out["spans"], out["stable"] = out["spans"].view(bool), out["stable"].view(bool)
    return out
