"""The Puma 762 arm: its Denavit-Hartenberg table, joint data and direct kinematics.

Standard DH convention, one row per joint: ``A_i = Rz(q_i) Tz(d_i) Tx(a_i)
Rx(alpha_i)``. In the URDF, joint i+1's origin is ``xyz="a_i 0 d_i" rpy="alpha_i
0 0"`` in link i and every joint turns about its z axis, so Drake's forward
kinematics equals the DH product (a test checks it). The base link's frame M is
the mount; joint 1 sits ``base_height`` above it; the flange frame is the
fixed part of row 6 after joint 6, with z pointing out of the flange.

Numbers only (no pydrake): the URDF is written from them by
:mod:`drakegrasp.modelgen.arm_urdf`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Height of joint 1 (the shoulder column axis origin) above the mount (m).
DEFAULT_BASE_HEIGHT = 0.66


@dataclass(frozen=True)
class DHRow:
    """One row of the DH table: offset d and length a (m), twist alpha and symmetric limit (rad)."""

    d: float
    a: float
    alpha: float
    limit: float


def _deg(x: float) -> float:
    return math.radians(x)


#: The Puma 762 DH table (hardware-and-parts.md).
PUMA_DH = (
    DHRow(0.0, 0.0, _deg(-90), _deg(160)),
    DHRow(0.190, 0.650, 0.0, _deg(110)),
    DHRow(0.0, 0.0, _deg(90), _deg(135)),
    DHRow(0.600, 0.0, _deg(-90), _deg(266)),
    DHRow(0.0, 0.0, _deg(90), _deg(100)),
    DHRow(0.125, 0.0, 0.0, _deg(266)),
)

#: Model joint and link names, in order.
ARM_JOINTS = tuple(f"puma_joint{i}" for i in range(1, 7))
ARM_LINKS = ("puma_base",) + tuple(f"puma_link{i}" for i in range(1, 7)) + ("puma_flange",)
#: Link masses (kg) and visual radii (m): plausible figures for an arm of this size.
LINK_MASSES = (30.0, 35.0, 15.0, 12.0, 4.0, 1.0)
LINK_RADII = (0.14, 0.09, 0.10, 0.07, 0.06, 0.04)
#: Joint effort limits (N m) and velocity limits (rad/s).
EFFORT_LIMITS = (900.0, 900.0, 500.0, 120.0, 120.0, 60.0)
VELOCITY_LIMITS = (2.0, 2.0, 2.0, 4.0, 4.0, 4.0)
#: Stiff in-plant PD gains of the joints (``drake:controller_gains`` in the
#: URDF): p (N m/rad), d (N m s/rad). Gravity sags the arm by under 2 mrad.
ARM_PD_GAINS = ((2e5, 2e4), (2e5, 2e4), (1e5, 1e4), (1e4, 5e2), (1e4, 5e2), (2e3, 1e2))
#: Density-free inertia floor (kg m^2) that keeps every link's inertia positive.
MIN_INERTIA = 1e-3


def dh_transform(row: DHRow, q: float) -> np.ndarray:
    """The 4 x 4 homogeneous transform Rz(q) Tz(d) Tx(a) Rx(alpha) of one DH row."""
    cq, sq = math.cos(q), math.sin(q)
    ca, sa = math.cos(row.alpha), math.sin(row.alpha)
    return np.array([[cq, -sq * ca, sq * sa, row.a * cq],
                     [sq, cq * ca, -cq * sa, row.a * sq],
                     [0.0, sa, ca, row.d],
                     [0.0, 0.0, 0.0, 1.0]])


def flange_pose_in_mount(q, base_height: float = DEFAULT_BASE_HEIGHT) -> np.ndarray:
    """X_MF (4 x 4): the flange frame in the mount frame, by the direct DH product."""
    X = np.eye(4)
    X[2, 3] = base_height
    for row, qi in zip(PUMA_DH, q):
        X = X @ dh_transform(row, float(qi))
    return X
