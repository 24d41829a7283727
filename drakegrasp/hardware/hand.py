"""The nine-axis hand: palm, three X-Y-Z fingers, interchangeable fingertips, palm camera.

Frames (all in the palm frame H unless said otherwise):

- H, the palm frame: origin at the flange face, +Z pointing away from the
  fingers (up when the hand looks down at the table). The palm is a box below
  its origin, ``PALM_SIZE`` large.
- C, the palm camera frame ``palm_camera``: Drake's camera convention (+Z
  along the optical axis, +X right, +Y down in the image), with +Z_C = -Z_H,
  +X_C = +X_H; so the camera looks along -Z of the palm.
- F_i, fingertip i's frame (the body ``finger{i}``): origin at the centre of
  the fingertip's bottom face, axes parallel to H. With joint positions
  (x_i, y_i, z_i), p_HF_i = FINGER_HOMES[i] + (x_i, y_i, z_i).

Every finger has three prismatic joints ``finger{i}_x``, ``finger{i}_y``,
``finger{i}_z`` along +X, +Y, +Z of H (position controlled in the plant; gains
in :data:`FINGER_PD_GAINS`, written as ``drake:controller_gains``). Collision geometry is on the fingertips only,
compliant hydroelastic. The grooved fingertip (radius 3.3 mm) has a
circumferential V-groove ``GROOVE_DEPTH`` deep whose middle is
``GROOVE_CENTER_HEIGHT`` above the fingertip's bottom; its flanks are
convex frustum meshes (``fingertip_groove_lower.obj``/``_upper.obj``). The plain
fingertip is a cylinder of radius 6.4 mm.

Numbers only (no pydrake): the hand's model file is written from them by
:mod:`drakegrasp.modelgen.hand_sdf`.
"""

from __future__ import annotations

import math

import numpy as np


MM = 1e-3

#: Palm box size (m) along X, Y, Z of H; the box spans z in [-PALM_SIZE[2], 0].
PALM_SIZE = (0.40, 0.30, 0.05)
PALM_MASS = 6.0
#: Camera frame origin below the palm's bottom face (m).
CAMERA_OFFSET = 0.002
#: p_HC: the palm camera's position in H (m).
P_HC = (0.0, 0.0, -(PALM_SIZE[2] + CAMERA_OFFSET))
#: Fingertip home positions p_HF_i at zero joint positions (m): 120 degrees apart
#: around the palm centre, fully retracted.
FINGER_HOME_RADIUS = 0.10
FINGER_RETRACTED_DEPTH = 0.075
FINGER_HOMES = tuple((FINGER_HOME_RADIUS * math.cos(a), FINGER_HOME_RADIUS * math.sin(a), -FINGER_RETRACTED_DEPTH)
                     for a in (0.0, 2 * math.pi / 3, 4 * math.pi / 3))
#: How far (m) the retracted fingertips' bottoms hang below the camera frame.
RETRACTED_TIP_BELOW_CAMERA = FINGER_RETRACTED_DEPTH + P_HC[2]
#: Fingertip reach in H (m): every fingertip can reach |x| <= 0.17 m and
#: |y| <= 0.12 m (a 340 x 240 mm area, over a 300 x 200 mm part) and a Z
#: stroke of 100 mm below its retracted height.
FINGER_REACH_XY = (0.17, 0.12)
FINGER_Z_STROKE = 0.10
#: Parked fingertips (x, y in H, m) for the first image: the palm's corners, retracted, far
#: outside the camera's view of the part.
PARKED_XY = ((FINGER_REACH_XY[0], 0.0), (-FINGER_REACH_XY[0], FINGER_REACH_XY[1]),
             (-FINGER_REACH_XY[0], -FINGER_REACH_XY[1]))
#: Masses (kg) of an X carriage, a Y carriage and a Z slide with its fingertip.
CARRIAGE_MASS = 0.3
SLIDE_MASS = 0.2
#: Effort (N) and velocity (m/s) limits of each finger axis.
FINGER_EFFORT_LIMIT = 200.0
FINGER_VELOCITY_LIMIT = 0.5
#: Stiff in-plant PD gains of each finger axis: (p in N/m, d in N s/m).
FINGER_PD_GAINS = (1.0e5, 1.0e3)

#: Fingertip geometry (m). The grooved tip: a lip, the groove's two flanks
#: (45 degrees each, 90 degrees included), and the body above.
FINGERTIP_LENGTH = 16 * MM
GROOVE_DEPTH = 1.0 * MM
GROOVE_LIP_HEIGHT = 1.0 * MM
GROOVE_CENTER_HEIGHT = GROOVE_LIP_HEIGHT + GROOVE_DEPTH
#: Sides of the polygonal frustum meshes of the groove flanks. 24 sides sag 0.03 mm from the
#: circle (against a 0.8 mm grasp push); 48 gave part1's grasp 40 % more contact polygons and
#: cost 1.7 times the simulation time per step while it is held (13.8 against 8.2 ms).
FRUSTUM_SIDES = 24
#: Hydroelastic properties of the fingertips: modulus (Pa), Hunt-Crossley
#: dissipation (s/m), mesh resolution hint (m) and Coulomb friction.
FINGERTIP_HYDROELASTIC_MODULUS = 5.0e7
FINGERTIP_DISSIPATION = 5.0
FINGERTIP_RESOLUTION_HINT = 1.0 * MM
FINGERTIP_FRICTION = {"grooved": 0.3, "plain": 0.5}

N_FINGERS = 3
HAND_MODEL_NAME = "drakegrasp_hand"
PALM_BODY = "palm"
CAMERA_FRAME = "palm_camera"
AXES = ("x", "y", "z")


def finger_joint_names(i: int) -> tuple[str, str, str]:
    """Names of finger i's X, Y and Z joints (i = 1, 2, 3)."""
    return tuple(f"finger{i}_{a}" for a in AXES)


def hand_joint_names() -> tuple[str, ...]:
    """All nine finger joints, finger by finger, X, Y, Z."""
    return tuple(n for i in range(1, N_FINGERS + 1) for n in finger_joint_names(i))


def finger_joint_limits(i: int) -> tuple[tuple[float, float], ...]:
    """(lower, upper) of finger i's X, Y, Z joints (m)."""
    hx, hy, _ = FINGER_HOMES[i - 1]
    rx, ry = FINGER_REACH_XY
    return ((-rx - hx, rx - hx), (-ry - hy, ry - hy), (-FINGER_Z_STROKE, 0.0))


def fingertip_joint_positions(p_HF: np.ndarray) -> np.ndarray:
    """Joint positions (9,) that put fingertip i's frame at p_HF[i] (3 x 3 array, m)."""
    return (np.asarray(p_HF, float) - np.asarray(FINGER_HOMES)).reshape(-1)
