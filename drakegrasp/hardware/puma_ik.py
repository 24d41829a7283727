"""Closed-form inverse kinematics of the Puma 762 (numbers only, no pydrake).

Frames, in Drake's monogram notation: M is the arm's mount, F the flange (as in
:func:`drakegrasp.hardware.puma.flange_pose_in_mount`), so ``X_MF`` is the pose
of F in M, a 4 x 4 homogeneous matrix with positions in metres. Joint angles
are in radians, in the order of :data:`~drakegrasp.hardware.puma.PUMA_DH`.

The arm has a spherical wrist: axes 4, 5 and 6 meet at the wrist centre W,
``d6`` before the flange along the flange's z axis. So the position of W fixes
joints 1 to 3 (the shoulder offset ``d2`` makes joint 1 two-valued, the elbow
makes joint 3 two-valued), and the remaining rotation ``R_36 = Rz(q4) Ry(q5)
Rz(q6)`` (a z-y-z Euler triple) fixes the wrist, two-valued again (the wrist
flip q5 -> -q5, q4 -> q4 + pi, q6 -> q6 + pi).
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.errors import DrakeGraspError
from drakegrasp.hardware.puma import DEFAULT_BASE_HEIGHT, PUMA_DH

_D2 = PUMA_DH[1].d  # shoulder offset (m)
_A2 = PUMA_DH[1].a  # upper arm (m)
_D4 = PUMA_DH[3].d  # forearm, elbow to wrist centre (m)
_D6 = PUMA_DH[5].d  # wrist centre to flange (m)
#: Symmetric joint limits (rad), joint 1 first.
JOINT_LIMITS = np.array([row.limit for row in PUMA_DH])

#: Wrist singularity tolerance (dimensionless, = |sin q5|): below it the wrist is
#: taken as singular, q4 is set to 0 and the whole wrist rotation goes into q6.
#: Rounding leaves |sin q5| up to about 1e-11 for an exact q5 = 0; forcing q4 = 0
#: moves the flange's rotation entries by at most about pi times this.
WRIST_SINGULARITY_TOLERANCE = 1e-10
#: Reach tolerance (m): a wrist centre at most this far outside the annulus the
#: arm reaches (or inside the shoulder-offset cylinder) counts as on its boundary.
REACH_TOLERANCE = 1e-9
#: Joint-limit tolerance (rad): an angle at most this far past its limit counts
#: as inside it (and is clipped onto the limit by :func:`puma_ik`).
JOINT_LIMIT_TOLERANCE = 1e-9

#: Branch labels, in the row order of :func:`puma_ik_branches`.
BRANCH_LABELS = tuple(f"shoulder {s}, elbow {e}, wrist {w}"
                      for s in ("front", "back") for e in ("c3>=0", "c3<0") for w in ("s5>=0", "s5<0"))


def _wrap(q):
    """Angles (rad) wrapped into (-pi, pi]."""
    q = np.asarray(q, dtype=float)
    w = np.mod(q + np.pi, 2 * np.pi) - np.pi  # [-pi, pi)
    return np.where(w <= -np.pi, w + 2 * np.pi, w)


def _rot_z(q: float) -> np.ndarray:
    c, s = math.cos(q), math.sin(q)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


#: Rx(-90 deg) and Rx(+90 deg), the fixed twists of joints 1 and 3.
_RX_M90 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
_RX_P90 = _RX_M90.T


def wrist_centre_in_mount(X_MF, base_height: float = DEFAULT_BASE_HEIGHT) -> np.ndarray:
    """p_MW (m): the wrist centre W in the mount frame M, ``d6`` back from the flange along its z axis."""
    X_MF = np.asarray(X_MF, dtype=float)
    return X_MF[:3, 3] - _D6 * X_MF[:3, 2]


def _arm_branches(p: np.ndarray) -> list[tuple[float, float, float]]:
    """(q1, q2, q3) (rad) of the four arm branches putting W at ``p`` (m, from joint 1); [] if out of reach.

    With u = a2 c2 + d4 sin(q2 + q3) and v = a2 s2 - d4 cos(q2 + q3), the
    direct kinematics of W is p = (c1 u - s1 d2, s1 u + c1 d2, -v).
    """
    px, py, pz = p
    horizontal2 = px * px + py * py
    if math.sqrt(horizontal2) < _D2 - REACH_TOLERANCE:
        return []
    r = math.sqrt(max(horizontal2 - _D2 * _D2, 0.0))
    rho2 = r * r + pz * pz  # squared distance of W from the shoulder in the arm's plane
    rho = math.sqrt(rho2)
    if rho > _A2 + _D4 + REACH_TOLERANCE or rho < abs(_A2 - _D4) - REACH_TOLERANCE:
        return []
    s3 = min(1.0, max(-1.0, (rho2 - _A2 * _A2 - _D4 * _D4) / (2 * _A2 * _D4)))
    v = -pz
    out = []
    for u in (r, -r):
        q1 = math.atan2(py, px) - math.atan2(_D2, u)
        for c3 in (math.sqrt(1.0 - s3 * s3), -math.sqrt(1.0 - s3 * s3)):
            q3 = math.atan2(s3, c3)
            # (u, v) = Rz(q2) (a2 + d4 s3, -d4 c3)
            q2 = math.atan2(v, u) - math.atan2(-_D4 * c3, _A2 + _D4 * s3)
            out.append((q1, q2, q3))
    return out


def _wrist_branches(R: np.ndarray) -> list[tuple[float, float, float]]:
    """(q4, q5, q6) (rad) of the two wrist branches with Rz(q4) Ry(q5) Rz(q6) = R, s5 >= 0 first.

    q4 comes from the third column, q6 from q4 and the sum q4 + q6 (when
    c5 >= 0) or the difference q4 - q6 (when c5 < 0) read off the 2 x 2 block,
    which stays accurate close to the singularity. At the singularity
    (|sin q5| < WRIST_SINGULARITY_TOLERANCE) q4 = 0.
    """
    s5 = math.hypot(R[0, 2], R[1, 2])
    c5 = R[2, 2]
    # (1 + c5) (cos, sin)(q4 + q6) and (1 - c5) (cos, sin)(q4 - q6) from the 2 x 2 block
    q46_sum = math.atan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1])
    q46_diff = math.atan2(-(R[0, 1] + R[1, 0]), R[1, 1] - R[0, 0])
    out = []
    for sign in (1.0, -1.0):
        q5 = math.atan2(sign * s5, c5)
        q4 = 0.0 if s5 < WRIST_SINGULARITY_TOLERANCE else math.atan2(sign * R[1, 2], sign * R[0, 2])
        q6 = q46_sum - q4 if c5 >= 0 else q4 - q46_diff
        out.append((q4, q5, q6))
    return out


def puma_ik_branches(X_MF, base_height: float = DEFAULT_BASE_HEIGHT) -> np.ndarray:
    """Every exact joint solution (rad) for the flange pose X_MF, one row per branch, shape (k, 6).

    ``X_MF`` (4 x 4, m) is the flange F in the mount M; joint 1 sits
    ``base_height`` (m) above M along its z axis. Rows follow
    :data:`BRANCH_LABELS`: shoulder front/back (the wrist centre's distance
    ``u`` from the joint-1 axis, in the arm's plane, >= 0 or < 0), elbow (cos q3
    >= 0 or < 0) and wrist flip (sin q5 >= 0 or < 0), so k = 8 for a reachable
    pose and k = 0 when the wrist centre is out of reach. Angles are wrapped
    into (-pi, pi] and joint limits are NOT checked. On a boundary of the
    workspace or at a singularity some rows coincide. At a wrist singularity
    (|sin q5| < :data:`WRIST_SINGULARITY_TOLERANCE`) q4 = 0 and q6 carries the
    whole rotation about the aligned axes 4 and 6.
    """
    X_MF = np.asarray(X_MF, dtype=float)
    p = wrist_centre_in_mount(X_MF, base_height) - np.array([0.0, 0.0, base_height])
    rows = []
    for q1, q2, q3 in _arm_branches(p):
        # R_03 = Rz(q1) Rx(-90) Rz(q2 + q3) Rx(+90); the wrist is R_36 = R_03^T R_MF.
        R03 = _rot_z(q1) @ _RX_M90 @ _rot_z(q2 + q3) @ _RX_P90
        for q4, q5, q6 in _wrist_branches(R03.T @ X_MF[:3, :3]):
            rows.append((q1, q2, q3, q4, q5, q6))
    return _wrap(np.array(rows, dtype=float).reshape(-1, 6))


#: Whole turns (2 pi n, |n| <= this) that can keep an angle wrapped into (-pi, pi] inside its limit.
_MAX_TURNS = int(math.floor((float(np.max(JOINT_LIMITS)) + math.pi) / (2 * math.pi)))
_TURNS = 2 * math.pi * np.arange(-_MAX_TURNS, _MAX_TURNS + 1)


def puma_ik(X_MF, base_height: float = DEFAULT_BASE_HEIGHT, q_reference=None) -> np.ndarray:
    """The joint angles (rad, shape (6,)) inside every joint limit that put the flange at X_MF.

    ``X_MF`` (4 x 4, m) is the flange F in the mount M, ``base_height`` (m) the
    height of joint 1 above M. Among every branch of :func:`puma_ik_branches`
    and every representation q + 2 pi n of each angle inside its limit (joints 4
    and 6 turn more than a full turn), returns the one closest to
    ``q_reference`` (rad, default zeros) in the sum of squared joint
    differences. Angles within :data:`JOINT_LIMIT_TOLERANCE` past a limit are
    clipped onto it. Raises :class:`DrakeGraspError` naming the position asked
    for when the pose is out of reach or only reachable outside the limits.
    """
    X_MF = np.asarray(X_MF, dtype=float)
    q_ref = np.zeros(6) if q_reference is None else np.asarray(q_reference, dtype=float).reshape(6)
    branches = puma_ik_branches(X_MF, base_height)
    where = f"flange position p_MF = {np.round(X_MF[:3, 3], 4).tolist()} m"
    if len(branches) == 0:
        p = wrist_centre_in_mount(X_MF, base_height)
        raise DrakeGraspError(f"Puma IK: {where} is out of reach (wrist centre p_MW = {np.round(p, 4).tolist()} m "
                              f"is outside the arm's workspace)")
    # every representation q + 2 pi n of every angle of every branch: shape (k, 6, turns)
    options = branches[:, :, None] + _TURNS
    inside = np.abs(options) <= (JOINT_LIMITS + JOINT_LIMIT_TOLERANCE)[:, None]
    gap2 = np.where(inside, (options - q_ref[:, None]) ** 2, np.inf)
    pick = np.argmin(gap2, axis=2)  # the closest representation per joint (the cost is a sum)
    chosen = np.take_along_axis(options, pick[:, :, None], axis=2)[:, :, 0]
    cost = np.take_along_axis(gap2, pick[:, :, None], axis=2)[:, :, 0].sum(axis=1)
    ok = inside.any(axis=2)  # (k, 6): the joint has a representation inside its limit
    if not ok.all(axis=1).any():
        limits = ", ".join(f"+-{math.degrees(x):.0f}" for x in JOINT_LIMITS)
        violations = "; ".join(
            f"{label}: " + ", ".join(f"joint {j + 1} at {math.degrees(q[j]):.1f} deg" for j in np.flatnonzero(~row))
            for label, q, row in zip(BRANCH_LABELS, branches, ok))
        raise DrakeGraspError(f"Puma IK: {where} is reachable only outside the joint limits "
                              f"({limits} deg); every branch violates one: {violations}")
    best = chosen[int(np.argmin(cost))]  # a branch outside the limits costs inf
    return np.clip(best, -JOINT_LIMITS, JOINT_LIMITS)
