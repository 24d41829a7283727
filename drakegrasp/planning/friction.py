"""Step 4 with Coulomb friction: can the fingers push the part into equilibrium?

Finger i touches at contact c_i with outward normal n_i; it can push with any
force f_i = a_i e_i+ + b_i e_i- (a_i, b_i >= 0) between the two edges
e_i+- = -n_i +- mu t_i of its friction cone. The grasp is in equilibrium when
some such forces have zero net force and zero net moment. To exclude idle
fingers every edge weight is at least delta = min_push_fraction / (2 n), with
the weights normalized to sum to 1. That is a linear feasibility problem
A x = b, x >= 0 with 4 equations.

Two readable versions, both the oracle of :mod:`.friction_fast` (the planners'
test, which decides the same question as a point-in-hull test, without a
linear program):

- :func:`lp_equilibrium`: one grasp, one linear program (scipy's HiGHS), the
  matrix built as the reference planner builds it;
- :func:`friction_equilibrium`: many grasps at once. The problem is feasible
  exactly when one of its basic solutions is non-negative, so every grasp is
  decided by solving the C(2n, 4) 4 x 4 systems of its bases.
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np

#: Bases whose determinant is below this (relative to the largest) are treated as singular.
SINGULAR_RELATIVE_DETERMINANT = 1e-12
#: A basic solution counts as non-negative down to this (weights sum to 1).
NONNEGATIVE_SLACK = 1e-12


def friction_columns(contacts: np.ndarray, tangents: np.ndarray, normals: np.ndarray, mu: float) -> np.ndarray:
    """(M, 4, 2n) columns [force x, force y, moment z, 1] of the cone edges, moments about
    the contacts' centroid in units of the grasp's size (for conditioning)."""
    centre = contacts.mean(axis=1, keepdims=True)
    r = contacts - centre
    size = np.maximum(np.sqrt((r ** 2).sum(axis=2)).max(axis=1), 1e-300)[:, None]
    cols = []
    for sign in (+1.0, -1.0):
        e = -normals + sign * mu * tangents
        moment = (r[..., 0] * e[..., 1] - r[..., 1] * e[..., 0]) / size
        cols.append(np.stack([e[..., 0], e[..., 1], moment, np.ones_like(moment)], axis=1))
    return np.concatenate(cols, axis=2)


def friction_equilibrium(contacts: np.ndarray, tangents: np.ndarray, normals: np.ndarray, mu: float,
                         min_push_fraction: float) -> np.ndarray:
    """bool[M]: does each grasp (M, n, 2 arrays) admit pushing forces in equilibrium?"""
    m, n = contacts.shape[:2]
    if m == 0:
        return np.zeros(0, dtype=bool)
    A = friction_columns(contacts, tangents, normals, mu)  # (M, 4, 2n)
    delta = min_push_fraction / (2 * n)
    b = np.array([0.0, 0.0, 0.0, 1.0]) - delta * A.sum(axis=2)  # substitute x = w - delta
    feasible = np.zeros(m, dtype=bool)
    for basis in combinations(range(2 * n), 4):
        B = A[:, :, basis]
        det = np.linalg.det(B)
        scale = np.abs(B).max(axis=(1, 2)) ** 4
        ok = np.abs(det) > SINGULAR_RELATIVE_DETERMINANT * scale
        if not ok.any():
            continue
        x = np.linalg.solve(B[ok], b[ok][..., None])[..., 0]
        hit = np.flatnonzero(ok)[np.all(x >= -NONNEGATIVE_SLACK, axis=1)]
        feasible[hit] = True
    return feasible


def lp_equilibrium(contacts, tangents, normals, mu: float, min_push_fraction: float) -> bool:
    """One grasp ((n, 2) contacts, tangents and normals, fingers in cyclic order): the linear program
    of the reference planner, row for row (moments about the contacts' centroid per grasp size)."""
    from scipy.optimize import linprog

    n = len(contacts)
    contacts, tangents, normals = (np.asarray(a, float).tolist() for a in (contacts, tangents, normals))
    cx = sum(c[0] for c in contacts) / n
    cy = sum(c[1] for c in contacts) / n
    size = max(math.hypot(c[0] - cx, c[1] - cy) for c in contacts)
    rows = [[], [], [], []]
    for sign in (+1.0, -1.0):
        for c, t, nr in zip(contacts, tangents, normals):
            ex, ey = -nr[0] + sign * mu * t[0], -nr[1] + sign * mu * t[1]
            for row, value in zip(rows, (ex, ey, ((c[0] - cx) * ey - (c[1] - cy) * ex) / size, 1.0)):
                row.append(value)
    delta = min_push_fraction / (2 * n)
    res = linprog(np.zeros(2 * n), A_eq=np.array(rows), b_eq=np.array([0.0, 0.0, 0.0, 1.0]),
                  bounds=[(delta, None)] * (2 * n), method="highs")
    return res.status == 0


def lp_equilibria(contacts: np.ndarray, tangents: np.ndarray, normals: np.ndarray, mu: float,
                  min_push_fraction: float) -> np.ndarray:
    """bool[M]: :func:`lp_equilibrium` of each grasp of (M, n, 2) arrays."""
    return np.array([lp_equilibrium(c, t, nr, mu, min_push_fraction)
                     for c, t, nr in zip(contacts, tangents, normals)], dtype=bool)
