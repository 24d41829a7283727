"""Closed-form Puma 762 inverse kinematics against the DH direct kinematics (drakegrasp.hardware.puma_ik)."""

import itertools
import math

import numpy as np
import pytest

from drakegrasp.errors import DrakeGraspError
from drakegrasp.hardware.puma import DEFAULT_BASE_HEIGHT, PUMA_DH, flange_pose_in_mount
from drakegrasp.hardware.puma_ik import JOINT_LIMITS, puma_ik, puma_ik_branches

LIMITS = np.array([row.limit for row in PUMA_DH])
#: FK of every branch reproduces the pose to this (m, and rotation-matrix entries).
POSE_TOL = 1e-9
#: The original posture is among the branches to this (rad, modulo 2 pi).
ANGLE_TOL = 1e-7


def _random_postures(n=200, seed=20240611):
    return np.random.default_rng(seed).uniform(-LIMITS, LIMITS, size=(n, 6))


def _angle_gap(a, b):
    """|a - b| modulo 2 pi, elementwise (rad)."""
    d = np.mod(np.asarray(a) - np.asarray(b) + np.pi, 2 * np.pi) - np.pi
    return np.abs(d)


def _assert_same_pose(X, Y):
    assert np.max(np.abs(X[:3, 3] - Y[:3, 3])) < POSE_TOL
    assert np.max(np.abs(X[:3, :3] - Y[:3, :3])) < POSE_TOL


def _within_limits(q):
    return bool(np.all(np.abs(q) <= LIMITS))


def _rz(theta):
    c, s = math.cos(theta), math.sin(theta)
    X = np.eye(4)
    X[:2, :2] = [[c, -s], [s, c]]
    return X


def test_module_limits_are_the_dh_table():
    np.testing.assert_array_equal(JOINT_LIMITS, LIMITS)


@pytest.mark.parametrize("q", list(_random_postures()))
def test_branches_contain_the_posture_and_all_reproduce_the_pose(q):
    X = flange_pose_in_mount(q)
    branches = puma_ik_branches(X)
    assert branches.shape == (8, 6)
    assert np.all(branches > -np.pi) and np.all(branches <= np.pi)
    assert np.min(np.max(_angle_gap(branches, q), axis=1)) < ANGLE_TOL
    for b in branches:
        _assert_same_pose(flange_pose_in_mount(b), X)
    # the eight branches are different postures (away from singularities)
    gaps = [np.max(_angle_gap(branches[i], branches[j])) for i in range(8) for j in range(i)]
    assert min(gaps) > 1e-6


@pytest.mark.parametrize("q", list(_random_postures()))
def test_ik_with_the_posture_as_reference_returns_it(q):
    got = puma_ik(flange_pose_in_mount(q), q_reference=q)
    assert got.shape == (6,)
    assert _within_limits(got)
    assert np.max(_angle_gap(got, q)) < ANGLE_TOL
    # joints 4 and 6 have several representations; the closest one to q is q itself
    np.testing.assert_allclose(got, q, atol=ANGLE_TOL)


def test_other_base_height():
    q = np.array([0.3, -0.4, 0.5, 1.0, -0.7, 2.0])
    X = flange_pose_in_mount(q, base_height=0.9)
    np.testing.assert_allclose(puma_ik(X, base_height=0.9, q_reference=q), q, atol=ANGLE_TOL)
    _assert_same_pose(flange_pose_in_mount(puma_ik(X, base_height=0.9), 0.9), X)
    assert np.max(np.abs(flange_pose_in_mount(puma_ik(X, base_height=0.9)) - X)) > 1e-3  # height matters


def test_full_turn_representation_closest_to_reference():
    q = np.array([0.2, -0.3, 0.4, math.radians(200), 0.6, math.radians(250)])
    X = flange_pose_in_mount(q)
    np.testing.assert_allclose(puma_ik(X, q_reference=q), q, atol=ANGLE_TOL)
    # the same posture one turn lower on joints 4 and 6 (-160 deg, -110 deg) is also inside the limits
    other_turn = q - [0, 0, 0, 2 * np.pi, 0, 2 * np.pi]
    np.testing.assert_allclose(puma_ik(X, q_reference=other_turn + 0.3), other_turn, atol=ANGLE_TOL)


def test_choice_is_the_brute_force_minimum():
    turns = 2 * np.pi * np.array(list(itertools.product((-1, 0, 1), repeat=2)))
    for q, q_ref in zip(_random_postures(30, seed=3), _random_postures(30, seed=4)):
        X = flange_pose_in_mount(q)
        feasible = [c for b in puma_ik_branches(X) for t in turns
                    if _within_limits(c := b + [0, 0, 0, t[0], 0, t[1]])]
        best = min(float(np.sum((c - q_ref) ** 2)) for c in feasible)
        got = puma_ik(X, q_reference=q_ref)
        assert _within_limits(got)
        _assert_same_pose(flange_pose_in_mount(got), X)
        assert float(np.sum((got - q_ref) ** 2)) == pytest.approx(best, abs=1e-9)


def test_default_reference_is_zeros():
    q = _random_postures(1, seed=7)[0]
    X = flange_pose_in_mount(q)
    np.testing.assert_array_equal(puma_ik(X), puma_ik(X, q_reference=np.zeros(6)))


def test_pose_three_metres_away_is_out_of_reach():
    X = np.eye(4)
    X[:3, 3] = (3.0, 0.0, DEFAULT_BASE_HEIGHT)
    assert puma_ik_branches(X).shape == (0, 6)
    with pytest.raises(DrakeGraspError, match=r"out of reach") as info:
        puma_ik(X)
    assert "[3.0, 0.0, 0.66]" in str(info.value)


def test_wrist_centre_inside_the_shoulder_offset_is_out_of_reach():
    # the wrist centre on the joint-1 axis: the shoulder offset d2 keeps it 0.19 m away
    X = np.eye(4)
    X[:3, 3] = (0.0, 0.0, DEFAULT_BASE_HEIGHT + 0.5 + PUMA_DH[5].d)
    assert len(puma_ik_branches(X)) == 0
    with pytest.raises(DrakeGraspError, match=r"out of reach"):
        puma_ik(X)


def test_pose_reachable_only_outside_the_limits_raises():
    # q3 = 170 deg with q5 = 150 deg: every branch breaks the elbow or the wrist limit
    q = np.array([0.0, 0.0, math.radians(170), 0.0, math.radians(150), 0.0])
    X = flange_pose_in_mount(q)
    branches = puma_ik_branches(X)
    assert len(branches) == 8 and not any(_within_limits(b) for b in branches)
    with pytest.raises(DrakeGraspError, match=r"outside the joint limits") as info:
        puma_ik(X)
    message = str(info.value)
    assert str(np.round(X[:3, 3], 4).tolist()) in message
    assert "joint 3" in message and "joint 5" in message


def test_wrist_singularity_puts_the_wrist_rotation_into_q6():
    q = np.array([0.4, -0.5, 0.3, 0.7, 0.0, -0.2])
    X = flange_pose_in_mount(q)
    branches = puma_ik_branches(X)
    assert len(branches) == 8
    for b in branches:
        _assert_same_pose(flange_pose_in_mount(b), X)
    # in the branches of the original arm, q4 = 0 and q6 = q4 + q6 of the original
    same_arm = branches[np.max(_angle_gap(branches[:, :3], q[:3]), axis=1) < ANGLE_TOL]
    assert len(same_arm) == 2
    np.testing.assert_allclose(same_arm[:, 3], 0.0)
    np.testing.assert_allclose(_angle_gap(same_arm[:, 4], 0.0), 0.0, atol=ANGLE_TOL)
    np.testing.assert_allclose(_angle_gap(same_arm[:, 5], q[3] + q[5]), 0.0, atol=ANGLE_TOL)
    got = puma_ik(X, q_reference=q)
    _assert_same_pose(flange_pose_in_mount(got), X)
    assert got[3] == 0.0


# --- the cell: the mount M 0.6 m above the table at (-0.5, 0), yawed by -90 deg -----------------------------
X_TM = np.eye(4)
X_TM[:3, 3] = (-0.5, 0.0, 0.6)
X_TM = X_TM @ _rz(-math.pi / 2)
#: R_TF of a flange whose z axis points down (turned half a turn about x).
FLIP_X = np.diag([1.0, -1.0, -1.0, 1.0])


def _flange_over_the_table_centre(height, yaw, z_up):
    X_TF = _rz(yaw) if z_up else _rz(yaw) @ FLIP_X
    X_TF[:3, 3] = (0.0, 0.0, height)
    return np.linalg.inv(X_TM) @ X_TF


@pytest.mark.parametrize("height", [1.0, 1.1, 1.2, 1.3, 1.4, 1.5])
@pytest.mark.parametrize("yaw_deg", [0, 90, -135])
def test_cell_flange_pointing_up_high_over_the_table(height, yaw_deg):
    X_MF = _flange_over_the_table_centre(height, math.radians(yaw_deg), z_up=True)
    q = puma_ik(X_MF)
    assert _within_limits(q)
    _assert_same_pose(flange_pose_in_mount(q), X_MF)
    X_TF = X_TM @ flange_pose_in_mount(q)
    np.testing.assert_allclose(X_TF[:3, 2], [0, 0, 1], atol=POSE_TOL)
    np.testing.assert_allclose(X_TF[:3, 3], [0, 0, height], atol=POSE_TOL)


def test_cell_flange_pointing_up_at_015_m_is_out_of_reach():
    # Finding: with the flange's z axis UP, the wrist centre sits d6 = 0.125 m below it, 1.32 m
    # from the shoulder (joint 1 is 1.26 m above the table): beyond the arm's 1.25 m reach.
    with pytest.raises(DrakeGraspError, match=r"out of reach"):
        puma_ik(_flange_over_the_table_centre(0.15, 0.0, z_up=True))


@pytest.mark.parametrize("height", [0.1, 0.15, 0.3, 1.1, 1.3, 1.5])
@pytest.mark.parametrize("yaw_deg", [0, 90, -135])
def test_cell_palm_looking_down_flange_pointing_down(height, yaw_deg):
    # The cell welds the palm H to the flange as X_FH = Rx(pi), and H's z points up when the
    # palm looks down: so the flange's z axis then points DOWN.
    X_MF = _flange_over_the_table_centre(height, math.radians(yaw_deg), z_up=False)
    q = puma_ik(X_MF)
    assert _within_limits(q)
    _assert_same_pose(flange_pose_in_mount(q), X_MF)
    X_TF = X_TM @ flange_pose_in_mount(q)
    np.testing.assert_allclose(X_TF[:3, 2], [0, 0, -1], atol=POSE_TOL)


@pytest.mark.parametrize("height", [0.8, 1.0])
def test_cell_flange_pointing_down_at_mid_height_breaks_the_limits(height):
    # Finding: between about 0.7 m and 1.0 m the wrist centre is near shoulder height and
    # every branch needs q3 or q5 past its limit.
    with pytest.raises(DrakeGraspError, match=r"outside the joint limits"):
        puma_ik(_flange_over_the_table_centre(height, 0.0, z_up=False))
