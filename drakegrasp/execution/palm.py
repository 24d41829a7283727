"""Palm placement: the palm pose X_TH that fits every finger's positions into its joint ranges.

The palm frame H (hardware/hand.py) is level, +z up, when the hand looks down; every fingertip
reaches the same box |x| <= FINGER_REACH_XY[0], |y| <= FINGER_REACH_XY[1] of H, and heights
from the retracted FINGER_HOMES z down by FINGER_Z_STROKE. The palm's yaw is searched on a grid
(``ExecutionParams.yaw_steps``) with every assignment of fingers to contacts; for each, the
palm's centre puts the positions' bounding box in the middle of the reach box, and the score
is the least margin to the box's sides. The palm's height is the lowest that keeps the safe
height reachable, so that the whole stroke is left for probing and grasping. The arm's posture
comes from the closed-form Puma IK (hardware/puma_ik.py). Numbers only: no pydrake.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from drakegrasp.errors import DrakeGraspError
from drakegrasp.hardware import hand, puma
from drakegrasp.hardware.puma_ik import puma_ik
from drakegrasp.hardware.table import ARM_MOUNT_XYZ, ARM_MOUNT_YAW_DEG

#: Lowest point (m, in H) of the palm with its finger carriages: the palm box, a 4 mm gap and
#: the two 8 mm carriages (modelgen/hand_sdf.py).
PALM_ASSEMBLY_BOTTOM = -(hand.PALM_SIZE[2] + 0.004 + 0.008 + 0.004)


@dataclass(frozen=True)
class PalmPlacement:
    """The palm pose (X_TH, 4 x 4), the finger of each contact, the least joint-range margin (m)
    and the arm posture (rad) that realizes it."""

    X_TH: np.ndarray
    yaw: float
    fingers: tuple[int, ...]
    margin: float
    q_arm: np.ndarray

    def to_dict(self) -> dict:
        return {"X_TH": self.X_TH.tolist(), "yaw": self.yaw, "fingers": list(self.fingers),
                "joint_margin": self.margin, "q_arm": self.q_arm.tolist()}


def pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """A 4 x 4 pose: translation (x, y, z) and a turn ``yaw`` (rad) about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    X = np.eye(4)
    X[:2, :2] = [[c, -s], [s, c]]
    X[:3, 3] = (x, y, z)
    return X


def X_TM() -> np.ndarray:
    """The arm's mount M in T (the cell directives' weld)."""
    return pose(*ARM_MOUNT_XYZ, math.radians(ARM_MOUNT_YAW_DEG))


#: The palm H on the flange F: the flange turned half a turn about x (the directives' hand mount).
X_FH = np.diag([1.0, -1.0, -1.0, 1.0])


def arm_posture(X_TH: np.ndarray, q_reference=None) -> np.ndarray:
    """Arm angles (rad) that put the palm at X_TH, closest to ``q_reference``; DrakeGraspError if none."""
    X_MF = np.linalg.inv(X_TM()) @ X_TH @ np.linalg.inv(X_FH)
    return puma_ik(X_MF, puma.DEFAULT_BASE_HEIGHT, q_reference)


def finger_z_range() -> tuple[float, float]:
    """(lowest, highest) height (m, in H) of a fingertip's bottom."""
    top = hand.FINGER_HOMES[0][2]
    return top - hand.FINGER_Z_STROKE, top


def place_palm(points_T: list[np.ndarray], z_needed: tuple[float, float], part_top: float, margin: float,
               palm_clearance: float, yaw_steps: int, q_reference=None,
               also_T: Optional[np.ndarray] = None) -> tuple[Optional[PalmPlacement], str]:
    """The best palm placement for the contacts' position sets.

    ``points_T[k]`` (N_k x 2, m) are the xy positions contact k's finger takes; ``also_T``
    (M x 2) positions some finger takes besides (the touches'); ``z_needed`` the lowest and
    highest fingertip heights (m, in T) any finger needs. Returns (placement, "") or (None, why).
    """
    reach = np.asarray(hand.FINGER_REACH_XY, float)
    lowest, highest = finger_z_range()
    pz = z_needed[1] - highest + margin
    if z_needed[0] < pz + lowest + margin:
        return None, (f"the fingers' stroke ({hand.FINGER_Z_STROKE * 1e3:.0f} mm) does not span the heights "
                      f"{z_needed[0] * 1e3:.1f} to {z_needed[1] * 1e3:.1f} mm")
    if pz + PALM_ASSEMBLY_BOTTOM < part_top + palm_clearance:
        pz = part_top + palm_clearance - PALM_ASSEMBLY_BOTTOM
        if z_needed[1] > pz + highest - margin or z_needed[0] < pz + lowest + margin:
            return None, "the palm cannot clear the part's top with the fingers in range"
    n = len(points_T)
    homes = np.asarray(hand.PARKED_XY)
    candidates = []
    for yaw in np.linspace(-math.pi, math.pi, yaw_steps, endpoint=False):
        c, s = math.cos(yaw), math.sin(yaw)
        R_HT = np.array([[c, s], [-s, c]])
        rotated = [pts @ R_HT.T for pts in points_T]
        every = np.concatenate(rotated if also_T is None else rotated + [np.asarray(also_T) @ R_HT.T])
        lo, hi = every.min(axis=0), every.max(axis=0)
        center_H = 0.5 * (lo + hi)
        score = float(np.min(reach - 0.5 * (hi - lo)))
        if score < margin:
            continue
        origin_T = R_HT.T @ center_H
        # travel from each finger's parked corner to each contact's first position: a tie-break
        firsts = np.array([pts[0] for pts in rotated]) - center_H
        travel = np.linalg.norm(firsts[:, None, :] - homes[None, :n, :], axis=2)  # [contact, finger]
        for fingers in itertools.permutations(range(1, n + 1)):
            cost = float(travel[np.arange(n), np.asarray(fingers) - 1].sum())
            candidates.append((-score, cost, abs(yaw), float(yaw), fingers, origin_T))
    if not candidates:
        return None, (f"no palm yaw fits every finger's positions into the reach of "
                      f"{2 * reach[0] * 1e3:.0f} x {2 * reach[1] * 1e3:.0f} mm with a {margin * 1e3:.0f} mm margin")
    candidates.sort(key=lambda c: c[:3])
    why = ""
    for neg_score, _, _, yaw, fingers, origin in candidates:
        X_TH = pose(origin[0], origin[1], pz, yaw)
        try:
            q_arm = arm_posture(X_TH, q_reference)
        except DrakeGraspError as error:
            why = str(error)
            continue
        return PalmPlacement(X_TH, yaw, tuple(fingers), -neg_score, q_arm), ""
    return None, f"the arm reaches none of the palm placements that fit the fingers ({why})"


def parked_T(X_TH: np.ndarray) -> dict[int, np.ndarray]:
    """Each finger's parked corner (xy, m, in T) with the palm at X_TH."""
    return {f: X_TH[:2, :2] @ np.asarray(home[:2]) + X_TH[:2, 3] for f, home in enumerate(hand.PARKED_XY, start=1)}


def to_palm(p_T, X_TH: np.ndarray) -> np.ndarray:
    """Points (N x 3 or 3, m) in T as points in H."""
    p = np.atleast_2d(np.asarray(p_T, float))
    X_HT = np.linalg.inv(X_TH)
    return p @ X_HT[:3, :3].T + X_HT[:3, 3]


def finger_joint_positions(finger: int, p_HF) -> np.ndarray:
    """Joint positions (3,) of ``finger`` (1-based) that put its fingertip at p_HF (m, in H)."""
    return np.asarray(p_HF, float) - np.asarray(hand.FINGER_HOMES[finger - 1])
