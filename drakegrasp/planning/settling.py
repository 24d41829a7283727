"""Where a squeezed part comes to rest, and how firmly it is held there (drakegrasp's step 4).

A three-finger frictionless grasp squeezes the part; unless the three normals meet exactly in one
point, the part moves until they do (or until a finger lets go). Ceva's relative residual at the
planned pose measures how far the normals miss, not how far the part must move to make them
meet: a finger in a concave bay turns its normal quickly as the part shifts, one on a flat side
does not, and a large part may settle a long way within a small fraction of its size. This
module answers that question with a quasi-static model of the squeeze; the planner's default
step 4 (``equilibrium_test="settled"``) and its ``stiffness`` step use it (method.md 4).

The model, for fingers i = 0, 1, 2 with grasp points g_i, outward normals n_i, tangents
t_i = (-n_iy, n_ix) and signed edge curvatures kappa_i (concave > 0), lengths from the part's
centre of mass:

- the squeeze: forces f_i along -n_i that balance as forces, f_i proportional to
  n_{i+1} x n_{i+2}, scaled to a mean of 1 (all positive only if the pushes positively span the
  plane; the planar check squeezes the same way);
- each finger is a spring of compliance c R_f (``finger_compliance``): stiffness k = 1 / (c R_f), so
  that it yields h_i = f_i / k at its force, pressing from its anchor A_i = g_i - h_i n_i;
- a small motion q = (x, y, theta) of the part changes anchor i's depth in the part grown by R_f
  (whose edge has curvature kappa_g = kappa / (1 - kappa R_f)) to second order:
  phi_i(q) = h_i + w_i . q + 1/2 q^T H_i q, with w_i = (n_i, A_i x n_i) and
  H_i = kappa'_i v_i v_i^T + (A_i . n_i) e_t e_t^T + X_i, v_i = (t_i, A_i . n_i),
  kappa'_i = kappa_g,i / (1 + kappa_g,i h_i), X_i the symmetric matrix with X_xt = -n_iy and
  X_yt = n_ix (a rotation of the part about the origin turns the anchor's offset);
- the part rests where the springs' energy U(q) = sum_i k/2 max(phi_i, 0)^2 is stationary:
  ``SETTLE_NEWTON_STEPS`` Newton steps from the planned pose q = 0, solving the 3 x 3 systems by
  cofactors. The first step is delta q = -K^{-1} (0, 0, M0) with K = k sum_i w_i w_i^T +
  sum_i f_i H_i (Rimon and Burdick's compliant grasp stiffness) and M0 = sum_i f_i (A_i x n_i)
  the squeeze's unbalanced moment.

At the rest q*: the part has *settled within tolerance* when the energy's Hessian K* there is
positive definite (a stable rest), the largest displacement of the contacts and the centre of
mass is at most ``settle_displacement`` r_g, the rotation at most ``settle_rotation``, and every
finger still pushes with ``min_force_share`` of the mean. It is held *stiffly* when a disturbance
force of ``disturbance_ratio`` times the mean squeeze (in any direction) or a torque of that
times r_g, resisted by K*, moves it at most ``disturbance_displacement`` r_g and
``disturbance_rotation`` and leaves every finger at least ``disturbance_force_share`` of its
force. r_g is the radius of gyration of the part's material (uniform density).

:func:`settle_arrays` evaluates any number of grasps at once with numpy (element by element,
no reductions whose order could vary); :func:`settle_one` is one grasp through it; the
compiled kernel's ``settle`` repeats the same operations in C, tested against it to the bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Newton steps from the planned pose to the rest (the first is the linear prediction; with three,
#: the settle of the 47 random outlines' grasps matched the planar check's within a few per cent,
#: where the first step alone fell up to 2 times short of settles near the tolerance).
SETTLE_NEWTON_STEPS = 3

#: Least |n_j x n_k| (the sine of the angle between two fingers' normals) of a finger's share of the
#: pushes: a grasp whose normals are parallel or antiparallel within this does not span the
#: plane's forces (its third finger pushes nothing), however the rounding of its normals falls
#: (a mirrored drawing gives the same verdict).
SPAN_TOLERANCE = 1e-9

#: The outcome's figures for a grasp with no stable rest (pushes that do not span, or a
#: stiffness that is not positive definite at some step).
NOT_SETTLED = dict(displacement=math.inf, rotation=math.inf, least_force=0.0, disturbance_displacement=math.inf,
                   disturbance_rotation=math.inf, disturbance_force=0.0)


@dataclass(frozen=True)
class Settling:
    """The quasi-static outcome of one squeeze (lengths as fractions of r_g, forces of the mean squeeze)."""

    spans: bool
    """The three pushes positively span the plane (every f_i > 0)."""
    stable: bool
    """The energy's Hessian stayed positive definite at every Newton step and at the rest."""
    displacement: float
    """Largest displacement of the contacts and the centre of mass while settling, / r_g."""
    rotation: float
    """Rotation while settling, rad."""
    least_force: float
    """Least finger force at the rest, as a share of the mean squeeze."""
    disturbance_displacement: float
    """Largest displacement under the worst disturbance of the model, / r_g."""
    disturbance_rotation: float
    """Largest rotation under the worst disturbance, rad."""
    disturbance_force: float
    """Least finger force under the worst disturbance, as a fraction of its force at the rest."""

    def to_dict(self) -> dict:
        return {k: (v if isinstance(v, bool) or math.isfinite(v) else None) for k, v in self.__dict__.items()}


def _solve(k11, k12, k13, k22, k23, k33, r1, r2, r3):
    """(x1, x2, x3, det, positive definite) of the symmetric system K x = r, by cofactors."""
    c11, c12, c13 = k22 * k33 - k23 * k23, k13 * k23 - k12 * k33, k12 * k23 - k13 * k22
    c22, c23, c33 = k11 * k33 - k13 * k13, k12 * k13 - k11 * k23, k11 * k22 - k12 * k12
    det = k11 * c11 + k12 * c12 + k13 * c13
    definite = (k11 > 0) & (c33 > 0) & (det > 0)
    return ((c11 * r1 + c12 * r2 + c13 * r3) / det, (c12 * r1 + c22 * r2 + c23 * r3) / det,
            (c13 * r1 + c23 * r2 + c33 * r3) / det, (c11, c12, c13, c22, c23, c33), det, definite)


def settle_arrays(G, N, KAPPA, com, radius_of_gyration: float, params) -> dict:
    """The quasi-static squeeze (module docstring) of many three-finger grasps: ``G`` grasp points
    and ``N`` outward normals indexed [axis][finger] by arrays over the grasps (m; as
    :func:`~drakegrasp.planning.vectorized.ceva_residual` takes them), ``KAPPA`` [finger] signed
    edge curvatures (1/m), ``com`` the part's centre of mass (m), ``params`` PlannerParams.
    Returns the fields of :class:`Settling` as arrays."""
    R, c, L, r_g = params.finger_radius, params.finger_compliance, params.disturbance_ratio, radius_of_gyration
    nx, ny = N
    m = len(nx[0])
    zero = np.zeros(m)
    F = [nx[1] * ny[2] - ny[1] * nx[2], nx[2] * ny[0] - ny[2] * nx[0], nx[0] * ny[1] - ny[0] * nx[1]]
    tol = SPAN_TOLERANCE
    spans = ((F[0] > tol) & (F[1] > tol) & (F[2] > tol)) | ((F[0] < -tol) & (F[1] < -tol) & (F[2] < -tol))
    k = 1.0 / (c * R)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        total = F[0] + F[1] + F[2]
        f = [3.0 * F[i] / total for i in range(3)]
        h, wa, vb, kp, arms = [], [], [], [], []
        for i in range(3):  # per finger: depth, w_i's and v_i's third components, kappa'
            h.append(f[i] / k)
            ax, ay = G[0][i] - h[i] * nx[i] - com[0], G[1][i] - h[i] * ny[i] - com[1]
            wa.append(ax * ny[i] - ay * nx[i])
            vb.append(ax * nx[i] + ay * ny[i])
            kg = KAPPA[i] / (1.0 - KAPPA[i] * R)
            kp.append(kg / (1.0 + kg * h[i]))
            arms.append((G[0][i] - R * nx[i] - com[0], G[1][i] - R * ny[i] - com[1]))
        arms.append((zero, zero))
        qx, qy, qt = zero.copy(), zero.copy(), zero.copy()
        stable = spans.copy()

        def state(qx, qy, qt):
            """Per finger: depth phi_i, its gradient (gx, gy, gt); and the energy's gradient and Hessian."""
            e = [zero.copy() for _ in range(9)]  # gradient (3), Hessian entries 11 12 13 22 23 33
            phis, grads = [], []
            for i in range(3):
                u = (-ny[i]) * qx + nx[i] * qy + vb[i] * qt  # v_i . q
                phi = (h[i] + (nx[i] * qx + ny[i] * qy + wa[i] * qt) + 0.5 * (kp[i] * (u * u))
                       + 0.5 * (vb[i] * (qt * qt)) + ((-ny[i]) * (qx * qt) + nx[i] * (qy * qt)))
                gx = nx[i] + kp[i] * u * (-ny[i]) + (-ny[i]) * qt
                gy = ny[i] + kp[i] * u * nx[i] + nx[i] * qt
                gt = wa[i] + kp[i] * u * vb[i] + vb[i] * qt + ((-ny[i]) * qx + nx[i] * qy)
                force = np.where(phi > 0, k * phi, 0.0)
                on = np.where(phi > 0, k, 0.0)
                e[0] = e[0] + force * gx
                e[1] = e[1] + force * gy
                e[2] = e[2] + force * gt
                fk = force * kp[i]
                e[3] = e[3] + (on * (gx * gx) + fk * (ny[i] * ny[i]))
                e[4] = e[4] + (on * (gx * gy) - fk * (nx[i] * ny[i]))
                e[5] = e[5] + (on * (gx * gt) + (fk * (-ny[i]) * vb[i] - force * ny[i]))
                e[6] = e[6] + (on * (gy * gy) + fk * (nx[i] * nx[i]))
                e[7] = e[7] + (on * (gy * gt) + (fk * nx[i] * vb[i] + force * nx[i]))
                e[8] = e[8] + (on * (gt * gt) + (fk * (vb[i] * vb[i]) + force * vb[i]))
                phis.append(phi)
                grads.append((gx, gy, gt))
            return phis, grads, e

        for _ in range(SETTLE_NEWTON_STEPS):
            _, _, e = state(qx, qy, qt)
            sx, sy, st, _, _, definite = _solve(*e[3:], e[0], e[1], e[2])
            stable &= definite
            qx, qy, qt = qx - sx, qy - sy, qt - st
        phis, grads, e = state(qx, qy, qt)
        _, _, _, cof, det, definite = _solve(*e[3:], zero, zero, zero)
        stable &= definite
        i11, i12, i13, i22, i23, i33 = (x / det for x in cof)
        forces = [np.where(p > 0, k * p, 0.0) for p in phis]
        moved = zero.copy()
        for px, py in arms:
            ex, ey = qx - qt * py, qy + qt * px
            moved = np.maximum(moved, ex * ex + ey * ey)
        worst = zero.copy()
        for px, py in arms:  # a force L u (any unit u) and a torque L r_g, resisted by the rest's stiffness
            m11, m12, m21, m22 = i11 - py * i13, i12 - py * i23, i12 + px * i13, i22 + px * i23
            frob = m11 * m11 + m12 * m12 + m21 * m21 + m22 * m22
            dm = m11 * m22 - m12 * m21
            largest = 0.5 * (frob + np.sqrt(np.maximum(frob * frob - 4.0 * dm * dm, 0.0)))
            tx, ty = i13 - py * i33, i23 + px * i33
            worst = np.maximum(worst, np.maximum((L * L) * largest, (L * r_g) * (L * r_g) * (tx * tx + ty * ty)))
        turn = np.maximum(L * np.sqrt(i13 * i13 + i23 * i23), (L * r_g) * np.abs(i33))
        kept = np.full(m, np.inf)
        for i in range(3):
            gx, gy, gt = grads[i]
            u0 = gx * i11 + gy * i12 + gt * i13
            u1 = gx * i12 + gy * i22 + gt * i23
            u2 = gx * i13 + gy * i23 + gt * i33
            drop = k * np.maximum(L * np.sqrt(u0 * u0 + u1 * u1), (L * r_g) * np.abs(u2))
            kept = np.minimum(kept, np.where(forces[i] > 0, (forces[i] - drop) / forces[i], -np.inf))
        out = {"spans": spans, "stable": stable, "displacement": np.sqrt(moved) / r_g, "rotation": np.abs(qt),
               "least_force": np.minimum(np.minimum(forces[0], forces[1]), forces[2]),
               "disturbance_displacement": np.sqrt(worst) / r_g, "disturbance_rotation": turn,
               "disturbance_force": kept}
    for name, value in NOT_SETTLED.items():  # no figures without a stable rest
        out[name] = np.where(stable, out[name], value)
    return out


def settle_one(g, n, kappa, com, radius_of_gyration: float, params) -> Settling:
    """The quasi-static squeeze of one three-finger grasp: ``g``, ``n`` three (x, y) grasp points (m)
    and outward normals, ``kappa`` three signed edge curvatures (1/m)."""
    g, n = np.asarray(g, float), np.asarray(n, float)
    G = [[np.array([g[i, axis]]) for i in range(3)] for axis in range(2)]
    N = [[np.array([n[i, axis]]) for i in range(3)] for axis in range(2)]
    out = settle_arrays(G, N, [np.array([float(x)]) for x in kappa], com, radius_of_gyration, params)
    return Settling(**{name: (bool(v[0]) if v.dtype == bool else float(v[0])) for name, v in out.items()})


def settle_masks(out: dict, params) -> tuple[np.ndarray, np.ndarray]:
    """(settled within tolerance, stiff) of :func:`settle_arrays`' outcome, grasp by grasp."""
    ok = (out["stable"] & (out["displacement"] <= params.settle_displacement)
          & (out["rotation"] <= params.settle_rotation) & (out["least_force"] >= params.min_force_share))
    firm = ((out["disturbance_displacement"] <= params.disturbance_displacement)
            & (out["disturbance_rotation"] <= params.disturbance_rotation)
            & (out["disturbance_force"] >= params.disturbance_force_share))
    return ok, firm


def settles(s: Settling, params) -> bool:
    """Step 4 "settled" of one grasp (:func:`settle_masks`)."""
    return bool(s.stable and s.displacement <= params.settle_displacement and s.rotation <= params.settle_rotation
                and s.least_force >= params.min_force_share)


def stiff(s: Settling, params) -> bool:
    """The stiffness step of one grasp (:func:`settle_masks`)."""
    return bool(s.disturbance_displacement <= params.disturbance_displacement
                and s.disturbance_rotation <= params.disturbance_rotation
                and s.disturbance_force >= params.disturbance_force_share)
