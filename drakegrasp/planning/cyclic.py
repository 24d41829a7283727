"""The cyclic order of a grasp's fingers, exactly as the reference planner sorts them, without atan2.

method.md 3: the fingers are ordered by the angle of their grasp points about
their centroid; the reference sorts (math.atan2 angle, index). Here each vector
d = g - centroid (the centroid summed finger by finger, as the reference sums)
gets the class of its atan2 angle (-pi, (-pi, 0), +-0, (0, pi), +pi, signed zeros
as atan2 treats them), and within an open half plane d_u comes first when
d_u x d_v > 0. Such a comparison is certain when the cross product exceeds
``ANGLE_TIE`` times |d_u|_1 |d_v|_1 (the angles then differ by far more than
atan2's rounding of about 1e-16 rad) and, across classes, when neither vector lies
that close to the axis (where atan2 may round onto 0 or +-pi). A grasp with any
uncertain pair (two fingers on one ray from the centroid up to rounding: common
on grid-like parts, where atan2 makes them equal and the index decides) is sorted
by the C library's atan2, the function math.atan2 calls, ties by index. numpy's
arctan2 would not do: it is not the C library's, and breaks some exact ties
(collinear vectors) that math.atan2 keeps. A fixed network of compare-exchanges
(bubble sort) sorts; the compiled kernel (``_kernel.c: steps_n``) does the same.
"""

from __future__ import annotations

import math

import numpy as np

#: Angle classes of atan2 (see :func:`angle_class`): -pi, (-pi, 0), +-0, (0, pi), +pi.
MINUS_PI, LOWER, ZERO, UPPER, PLUS_PI = range(5)
#: Two directions whose cross product is at most this times |d_u|_1 |d_v|_1 (dimensionless, about
#: the angle between them in radians) are a near tie, ordered by their atan2 values; atan2 rounds
#: to about 1e-16 rad.
ANGLE_TIE = 1e-12


def angle_class(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """int8: the class of atan2(dy, dx) among -pi, (-pi, 0), +-0, (0, pi), +pi, with the signed zeros
    as atan2 has them (atan2(+-0, x) is +-0 for x > 0 or x = +0, +-pi for x < 0 or x = -0)."""
    right = (dx > 0) | ((dx == 0) & ~np.signbit(dx))
    on_axis = np.where(right, ZERO, np.where(np.signbit(dy), MINUS_PI, PLUS_PI))
    return np.where(dy > 0, UPPER, np.where(dy < 0, LOWER, on_axis)).astype(np.int8)


def before(cu, xu, yu, iu, cv, xv, yv, iv) -> np.ndarray:
    """Whether vector u (class, x, y, index) comes before v in the cyclic order, where the comparison is
    certain (:func:`uncertain`): a lower class; in the same open half plane a positive cross product
    u x v; otherwise (the same angle) the lower index."""
    cross = xu * yv - yu * xv
    half = (cu == LOWER) | (cu == UPPER)
    same = np.where(half & (cross != 0), cross > 0, iu < iv)
    return np.where(cu != cv, cu < cv, same)


def uncertain(cu, xu, yu, cv, xv, yv) -> np.ndarray:
    """Whether atan2 might order u and v otherwise than :func:`before`: nearly parallel in one open
    half plane, or (classes apart) one of them within ``ANGLE_TIE`` of the axis."""
    half_u, half_v = (cu == LOWER) | (cu == UPPER), (cv == LOWER) | (cv == UPPER)
    scale = (np.abs(xu) + np.abs(yu)) * (np.abs(xv) + np.abs(yv))
    parallel = half_u & (np.abs(xu * yv - yu * xv) <= ANGLE_TIE * scale)
    on_axis = (half_u & (np.abs(yu) <= ANGLE_TIE * np.abs(xu))) | (half_v & (np.abs(yv) <= ANGLE_TIE * np.abs(xv)))
    return np.where(cu == cv, parallel, on_axis)


def cyclic_permutation(rows: np.ndarray, gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
    """perm (M, n): perm[m, a] is the position (in ``rows[m]``) of the a-th finger in cyclic order
    about the centroid of the grasp points, exactly as the reference orders them (identity for 3)."""
    m, n = rows.shape
    perm = np.tile(np.arange(n, dtype=np.int64), (m, 1))
    if n == 3:
        return perm
    X, Y = gx[rows], gy[rows]
    cx, cy = np.zeros(m), np.zeros(m)
    for i in range(n):  # the reference's sum, finger by finger
        cx = cx + X[:, i]
        cy = cy + Y[:, i]
    dx, dy = X - (cx / n)[:, None], Y - (cy / n)[:, None]
    cls = angle_class(dx, dy)
    unsure = np.zeros(m, dtype=bool)
    for i in range(n):
        for j in range(i + 1, n):
            unsure |= uncertain(cls[:, i], dx[:, i], dy[:, i], cls[:, j], dx[:, j], dy[:, j])
    index = np.arange(m)
    for passes in range(n - 1):  # bubble sort network, the compiled kernel's
        for i in range(n - 1 - passes):
            a, b = perm[:, i], perm[:, i + 1]
            swap = before(cls[index, b], dx[index, b], dy[index, b], b, cls[index, a], dx[index, a], dy[index, a], a)
            perm[:, i], perm[:, i + 1] = np.where(swap, b, a), np.where(swap, a, b)
    for k in np.flatnonzero(unsure):  # the reference's sort
        angle = [math.atan2(y, x) for x, y in zip(dx[k].tolist(), dy[k].tolist())]
        perm[k] = sorted(range(n), key=lambda i: (angle[i], i))
    return perm
