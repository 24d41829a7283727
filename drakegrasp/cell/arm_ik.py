"""Arm inverse kinematics in the plant: put a frame on the hand (the palm camera) at a pose over the table.

The frames' relative poses come from the plant (the mount M in T, the frame B
on the flange F); the arm's angles come from the closed-form Puma solution of
:func:`drakegrasp.hardware.puma_ik.puma_ik` (all eight branches, joint limits,
the posture closest to a reference), which is exact on the model's DH
kinematics (a test checks Drake's forward kinematics against the DH product).
"""

from __future__ import annotations

import numpy as np

from drakegrasp.hardware import puma
from drakegrasp.hardware.puma_ik import puma_ik


def solve_arm_ik(plant, plant_context, frame_T, frame_M, frame_F, frame_B, X_TB_desired,
                 q_reference=None) -> np.ndarray:
    """Arm joint angles (rad) that give frame B (fixed to the flange F) the pose ``X_TB_desired`` in T.

    ``frame_M`` is the arm's mount (its base link), ``frame_F`` its flange. Among the
    in-limit solutions, the one closest to ``q_reference`` (rad; default zeros). Raises
    :class:`~drakegrasp.errors.DrakeGraspError` when the pose is out of reach or limits.
    """
    X_TM = plant.CalcRelativeTransform(plant_context, frame_T, frame_M)
    X_FB = plant.CalcRelativeTransform(plant_context, frame_F, frame_B)
    X_MF = X_TM.inverse() @ X_TB_desired @ X_FB.inverse()
    return puma_ik(X_MF.GetAsMatrix4(), puma.DEFAULT_BASE_HEIGHT, q_reference)
