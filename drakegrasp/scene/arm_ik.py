"""Arm inverse kinematics: put a frame on the hand (the palm camera) at a pose over the table.

Two steps: a least-squares fit on the arm's DH kinematics from a fixed set of
starting postures finds candidate postures (the Puma's elbow and wrist limits
leave only narrow branches for a palm looking down from high up), then
Drake's InverseKinematics polishes the best candidate on the plant itself to
the tolerances below.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from drakegrasp.errors import DrakeGraspError
from drakegrasp.scene import puma

#: Position (m) and orientation (rad) tolerance of the frame's pose.
IK_POSITION_TOLERANCE = 1e-6
IK_ANGLE_TOLERANCE = 1e-5
#: Starting postures of the least-squares fit, drawn from a fixed seed.
IK_STARTS = 60
IK_SEED = 0
#: Weight (m per unit of rotation-matrix entry) of orientation in the fit.
ORIENTATION_WEIGHT = 0.3
#: A fit counts as a candidate when its squared residual is below this (m^2).
FIT_TOLERANCE = 1e-12


def _fit_candidates(X_MF_desired: np.ndarray, base_height: float, lower, upper) -> list[np.ndarray]:
    """Arm postures whose DH flange pose matches ``X_MF_desired``, closest to zero first."""
    from scipy.optimize import least_squares

    def residual(q):
        X = puma.flange_pose_in_mount(q, base_height)
        return np.concatenate([X[:3, 3] - X_MF_desired[:3, 3],
                               ORIENTATION_WEIGHT * (X[:3, :3] - X_MF_desired[:3, :3]).ravel()])

    rng = np.random.default_rng(IK_SEED)
    box_lo, box_hi = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    found = []
    for _ in range(IK_STARTS):
        fit = least_squares(residual, rng.uniform(box_lo, box_hi), bounds=(lower, upper))
        if 2 * fit.cost < FIT_TOLERANCE:
            found.append(fit.x)
    return sorted(found, key=lambda q: float(np.sum(q * q)))


def solve_arm_ik(plant, plant_context, arm_joints, base_height: float, frame_T, frame_M, frame_F, frame_B,
                 X_TB_desired: RigidTransform) -> np.ndarray:
    """Arm joint angles (rad) that give frame B (fixed to the flange F) the pose ``X_TB_desired`` in T.

    ``frame_M`` is the arm's mount (its base link), ``frame_F`` its flange;
    every other position of the plant stays at its value in
    ``plant_context``. Raises :class:`DrakeGraspError` when the pose is out of
    reach.
    """
    X_TM = plant.CalcRelativeTransform(plant_context, frame_T, frame_M)
    X_FB = plant.CalcRelativeTransform(plant_context, frame_F, frame_B)
    X_MF = X_TM.inverse() @ X_TB_desired @ X_FB.inverse()
    lower = np.array([j.position_lower_limits()[0] for j in arm_joints])
    upper = np.array([j.position_upper_limits()[0] for j in arm_joints])
    candidates = _fit_candidates(X_MF.GetAsMatrix4(), base_height, lower, upper)

    q0 = plant.GetPositions(plant_context)
    arm_index = np.array([j.position_start() for j in arm_joints])
    fixed = np.setdiff1d(np.arange(plant.num_positions()), arm_index)
    p = X_TB_desired.translation()
    for guess in candidates:
        ik = InverseKinematics(plant, plant_context, with_joint_limits=False)
        q = ik.q()
        prog = ik.get_mutable_prog()
        prog.AddBoundingBoxConstraint(lower, upper, q[arm_index])
        if len(fixed):
            prog.AddBoundingBoxConstraint(q0[fixed], q0[fixed], q[fixed])
        ik.AddPositionConstraint(frame_B, np.zeros(3), frame_T, p - IK_POSITION_TOLERANCE,
                                 p + IK_POSITION_TOLERANCE)
        ik.AddOrientationConstraint(frame_T, X_TB_desired.rotation(), frame_B, RotationMatrix(),
                                    IK_ANGLE_TOLERANCE)
        prog.AddQuadraticErrorCost(np.eye(len(arm_index)), guess, q[arm_index])
        initial = q0.copy()
        initial[arm_index] = guess
        result = Solve(prog, initial)
        if result.is_success():
            return result.GetSolution(q)[arm_index]
    raise DrakeGraspError(f"no arm posture puts {frame_B.name()} at p_T = {np.round(p, 4).tolist()} m "
                          f"looking as asked ({len(candidates)} candidate postures from {IK_STARTS} starts)")
