"""Step 4 with Coulomb friction, decided over many grasps at once without a linear program.

The question (:mod:`.friction` states it as the linear program the reference
planner solves, one grasp at a time): finger i touches at contact c_i with
unit tangent t_i and outward unit normal n_i and pushes with a force between
the edges e_i+- = (-n_i +- mu t_i) / sqrt(1 + mu^2) of its friction cone. Edge k
(k = 0..n-1 the "+" edges of fingers 0..n-1, then the "-" edges) has the wrench
p_k = (e_x, e_y, ((c - c0) x e) / rho) in R^3, moments about the contacts'
centroid c0 in units of the grasp's size rho (the largest |c_i - c0|). The grasp
is in equilibrium when weights w_k >= delta = f / 2n (f = min_push_fraction),
summing to 1, give zero net wrench: P w = 0. (The LP's columns are not divided
by sqrt(1 + mu^2); scaling every column alike leaves its feasible set unchanged.)

**Reduction to a point in a convex hull.** Put w = delta 1 + (1 - f) lambda.
Then sum w = 1 is sum lambda = 1, w >= delta is lambda >= 0, and, with
S = sum_k p_k, P w = 0 is sum_k lambda_k q_k = 0 for the shrunk edge wrenches

    q_k = (1 - f) p_k + delta S.

So the grasp is in equilibrium exactly when **the origin lies in the convex hull
of the 2n points q_k** (for f = 0 that is: in the convex cone of the edge
wrenches, boundary included; for f > 0 it asks for a margin inside that cone,
every edge carrying at least delta).

**Caratheodory.** In R^3 the origin is in the hull of a point set iff it is in
the hull of some 4 of them; when the points span R^3 affinely (contacts apart, with
friction: all but special geometry) those 4 can be taken affinely independent, a
tetrahedron.
With D(a, b, c) = det[q_a q_b q_c], the four vectors of a tetrahedron satisfy
D(b,c,d) q_a - D(a,c,d) q_b + D(a,b,d) q_c - D(a,b,c) q_d = 0, so with
s = (D(b,c,d), -D(a,c,d), D(a,b,d), -D(a,b,c)) and V = s_1 + s_2 + s_3 + s_4
(six times the tetrahedron's signed volume) the origin's barycentric coordinates
are s / V. All the 2n-choose-4 tetrahedra need only the 2n-choose-3
determinants D, each m_i X_jk - m_j X_ik + m_k X_ij from the 2-D cross products
X_ab of the force parts: 56 determinants and 70 tetrahedra for four fingers.

**The decision.** A grasp is in equilibrium when some tetrahedron of its 2n
shrunk edge wrenches with |V| > ``SINGULAR_VOLUME`` has every barycentric
coordinate >= -``BARYCENTRIC_SLACK`` (division-free: s_q sgn V >= -slack |V|).
Tetrahedra are tried with one edge from each of four fingers and alternating
edge signs first, which finds one within the first few for most grasps that
have one (compiled code stops there); grasps without equilibrium need all of
them. (Dually, the origin is outside the hull exactly when some plane through
it has every q_k strictly on one side.)

**Ties.** The boundary counts as equilibrium, as in the linear program, whose
bounds w_k >= delta are closed: a grasp that balances only with some edge at
exactly delta (for f = 0: with a finger idle or an edge unused) passes; then
the origin lies on a face of a tetrahedron (a barycentric coordinate of zero,
+-1e-16 after rounding) and the slack accepts it. Tetrahedra with |V| at most
``SINGULAR_VOLUME`` are skipped, never trusted: their coordinates are noise (a
grasp whose every tetrahedron is that flat, its edge wrenches all but coplanar,
is decided as without equilibrium; the LP may decide it either way). The LP
(HiGHS, primal feasibility tolerance 1e-7) accepts grasps up to about 1e-7
(relative) past the boundary, which this test rejects: the two can differ only
there (measured by bisection on f in tests/core/test_friction_fast.py).

``equilibrium`` is the readable numpy version (every determinant and
tetrahedron of every grasp); the compiled kernel (:mod:`.kernel`,
``_kernel.c: friction``) computes the same floating-point operations on batches
of eight grasps (loops the compiler vectorizes), trying the first 16 tetrahedra
on each batch and the others only on the grasps still undecided, regrouped,
and is tested against it bit for bit.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from drakegrasp.planning import kernel

#: Tetrahedra whose |V| (six times their volume, in wrench units cubed: unit forces,
#: moments per grasp size) is at most this are skipped as degenerate.
SINGULAR_VOLUME = 1e-12
#: A tetrahedron contains the origin when its barycentric coordinates are >= -this
#: (dimensionless): rounding on the boundary is about 1e-16 / |V|.
BARYCENTRIC_SLACK = 1e-9
#: Grasp size (m) below which the moments are not divided by it (every contact in one point).
MIN_GRASP_SIZE = 1e-300
#: Most fingers the vectorized test takes (2n-choose-4 tetrahedra per grasp); more use the LP.
MAX_FINGERS = 8
#: Numbers per temporary array of a chunk of grasps (bounds memory: 8 MB of floats).
CHUNK_ENTRIES = 1 << 20


@functools.lru_cache(maxsize=None)
def index_tables(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index tables over the m = 2n edges of n fingers (edge k: finger k mod n, "+" for k < n), int64:

    pairs (C(m, 2), 2): i < j, the 2-D cross products X_ij in this order;
    triples (T, 6): for i < j < k, the edges i, j, k and the pairs (j, k), (i, k), (i, j), the
    determinants D in this order;
    tetra (C(m, 4), 4): for a < b < c < d, the triples (b,c,d), (a,c,d), (a,b,d), (a,b,c); those
    with edges of four different fingers first, then by how often the edge sign changes going
    round the fingers in cyclic order, most first (the order the compiled test tries them in).
    """
    m = 2 * n
    pairs = list(itertools.combinations(range(m), 2))
    pair = {p: i for i, p in enumerate(pairs)}
    triples = list(itertools.combinations(range(m), 3))
    triple = {t: i for i, t in enumerate(triples)}
    tetra = list(itertools.combinations(range(m), 4))

    def preference(t):
        sign = {k % n: k >= n for k in t}
        fingers = sorted(sign)
        changes = sum(sign[a] != sign[b] for a, b in zip(fingers, fingers[1:] + fingers[:1]))
        return -len(fingers), -changes

    tetra.sort(key=preference)  # stable: lexicographic within equal preference
    return (np.array(pairs, dtype=np.int64).reshape(-1, 2),
            np.array([[i, j, k, pair[(j, k)], pair[(i, k)], pair[(i, j)]] for i, j, k in triples],
                     dtype=np.int64).reshape(-1, 6),
            np.array([[triple[(b, c, d)], triple[(a, c, d)], triple[(a, b, d)], triple[(a, b, c)]]
                      for a, b, c, d in tetra], dtype=np.int64).reshape(-1, 4))


def shrunk_edge_wrenches(C, T, N, mu: float, f: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q_k = (1 - f) p_k + delta S of grasps given as contacts C, tangents T and normals N,
    each [axis][finger] arrays over the grasps; returns (q_x, q_y, q_m), each (2n, M)."""
    n = len(C[0])
    cx, cy = np.zeros(len(C[0][0])), np.zeros(len(C[0][0]))
    for i in range(n):  # the reference's sum, finger by finger
        cx = cx + C[0][i]
        cy = cy + C[1][i]
    cx, cy = cx / n, cy / n
    rx, ry = [C[0][i] - cx for i in range(n)], [C[1][i] - cy for i in range(n)]
    size2 = np.zeros_like(cx)
    for i in range(n):  # rho = sqrt(max |r_i|^2), the same as max |r_i|
        size2 = np.maximum(size2, rx[i] * rx[i] + ry[i] * ry[i])
    per_size = 1.0 / np.maximum(np.sqrt(size2), MIN_GRASP_SIZE)
    k = 1.0 / math.sqrt(1.0 + mu * mu)
    ex, ey, em = [], [], []
    for sign in (1.0, -1.0):
        for i in range(n):
            ax, ay = mu * T[0][i], mu * T[1][i]
            x = ((-N[0][i] + ax) if sign > 0 else (-N[0][i] - ax)) * k
            y = ((-N[1][i] + ay) if sign > 0 else (-N[1][i] - ay)) * k
            ex.append(x)
            ey.append(y)
            em.append((rx[i] * y - ry[i] * x) * per_size)
    keep, delta = 1.0 - f, f / (2 * n)
    out = []
    for e in (ex, ey, em):
        total = np.zeros_like(e[0])
        for column in e:
            total = total + column
        out.append(np.stack([keep * column + delta * total for column in e]))
    return out[0], out[1], out[2]


def determinants(qx: np.ndarray, qy: np.ndarray, qm: np.ndarray) -> np.ndarray:
    """D (T, M): det[q_i q_j q_k] of every triple i < j < k, as m_i X_jk - m_j X_ik + m_k X_ij."""
    pairs, triples, _ = index_tables(len(qx) // 2)
    a, b = pairs.T
    X = qx[a] * qy[b] - qy[a] * qx[b]
    i, j, k, jk, ik, ij = triples.T
    return qm[i] * X[jk] - qm[j] * X[ik] + qm[k] * X[ij]


def contained(D: np.ndarray, n: int) -> np.ndarray:
    """bool[M]: some non-degenerate tetrahedron of the 2n shrunk edge wrenches holds the origin
    (within the slack)."""
    tetra = index_tables(n)[2]
    s = D[tetra]  # (Q, 4, M)
    s[:, 1] = -s[:, 1]
    s[:, 3] = -s[:, 3]
    V = s[:, 0] + s[:, 1] + s[:, 2] + s[:, 3]
    slack = BARYCENTRIC_SLACK * np.abs(V)
    up = (V > SINGULAR_VOLUME) & np.all(s >= -slack[:, None], axis=1)
    down = (V < -SINGULAR_VOLUME) & np.all(s <= slack[:, None], axis=1)
    return (up | down).any(axis=0)


def equilibrium(C, T, N, mu: float, f: float) -> np.ndarray:
    """bool[M]: the decision of the module docstring for grasps given as contacts C, tangents T and
    normals N ([axis][finger] arrays over M grasps), in chunks that bound memory."""
    n, total = len(C[0]), len(C[0][0])
    if n > MAX_FINGERS:  # C(2n, 4) tetrahedra a grasp: the linear program is faster
        from drakegrasp.planning.friction import lp_equilibria

        by_grasp = lambda A: np.stack([np.asarray(A[0]).T, np.asarray(A[1]).T], axis=-1)
        return lp_equilibria(by_grasp(C), by_grasp(T), by_grasp(N), mu, f)
    chunk = max(64, CHUNK_ENTRIES // (4 * len(index_tables(n)[2])))
    out = np.zeros(total, dtype=bool)
    for lo in range(0, total, chunk):
        part = slice(lo, min(lo + chunk, total))
        cut = lambda A: [[A[a][i][part] for i in range(n)] for a in range(2)]
        q = shrunk_edge_wrenches(cut(C), cut(T), cut(N), mu, f)
        out[part] = contained(determinants(*q), n)
    return out


def friction_equilibrium(contacts: np.ndarray, tangents: np.ndarray, normals: np.ndarray, mu: float,
                         min_push_fraction: float) -> np.ndarray:
    """:func:`equilibrium` of grasps given as (M, n, 2) arrays (the signature of
    :func:`.friction.friction_equilibrium`)."""
    by = lambda A: [np.ascontiguousarray(A[:, :, a].T) for a in range(2)]
    return equilibrium(by(contacts), by(tangents), by(normals), mu, min_push_fraction)


def equilibrium_rows(points, rows: np.ndarray, params, compiled: bool = False) -> np.ndarray:
    """bool[M]: step 4 with friction of grasps given as point rows (M, n) of a GraspPointSet, fingers
    in cyclic order; contacts are g - R_f n, as in the reference planner. ``compiled`` runs the
    compiled kernel (the same result); more than ``MAX_FINGERS`` fingers use the LP."""
    mu, f = params.friction_coefficient, params.min_push_fraction
    contacts = contact_coordinates(points, params.finger_radius)
    n = rows.shape[1]
    if compiled and n <= MAX_FINGERS:
        return kernel.friction(rows, compiled_arguments(points, params, n))
    by_finger = rows.T
    gather = lambda axes: [c[by_finger] for c in axes]
    return equilibrium(gather(contacts), gather(points.by_axis["tangents"]), gather(points.by_axis["normals"]),
                       mu, f)


def compiled_arguments(points, params, n: int) -> tuple:
    """The compiled kernel's arguments of the friction test of n-finger grasps of ``points``."""
    return kernel.friction_arguments(contact_coordinates(points, params.finger_radius), points.by_axis["tangents"],
                                     points.by_axis["normals"], params.friction_coefficient, params.min_push_fraction,
                                     n, index_tables(n), (SINGULAR_VOLUME, BARYCENTRIC_SLACK, MIN_GRASP_SIZE))


def contact_coordinates(points, finger_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of every point's contact as step 4 uses it: g - R_f n, as the reference planner."""
    (gx, gy), (nx, ny) = points.by_axis["g"], points.by_axis["normals"]
    return np.ascontiguousarray(gx - finger_radius * nx), np.ascontiguousarray(gy - finger_radius * ny)
