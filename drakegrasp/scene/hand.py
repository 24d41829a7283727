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
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.parts import FINGERTIP_RADIUS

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
#: Sides of the polygonal frustum meshes of the groove flanks.
FRUSTUM_SIDES = 48
#: Hydroelastic properties of the fingertips: modulus (Pa), Hunt-Crossley
#: dissipation (s/m), mesh resolution hint (m) and Coulomb friction.
FINGERTIP_HYDROELASTIC_MODULUS = 5.0e7
FINGERTIP_DISSIPATION = 5.0
FINGERTIP_RESOLUTION_HINT = 1.0 * MM
FINGERTIP_FRICTION = {"grooved": 0.3, "plain": 0.5}

FINGERTIPS = tuple(FINGERTIP_RADIUS)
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


def frustum_mesh(r_bottom: float, r_top: float, height: float, sides: int = FRUSTUM_SIDES):
    """Vertices and triangles of a closed convex frustum, bottom face at z = 0."""
    a = 2 * math.pi * np.arange(sides) / sides
    ring = np.column_stack([np.cos(a), np.sin(a)])
    vertices = np.concatenate([np.column_stack([r_bottom * ring, np.zeros(sides)]),
                               np.column_stack([r_top * ring, np.full(sides, height)]),
                               [[0.0, 0.0, 0.0], [0.0, 0.0, height]]])
    i = np.arange(sides)
    j = (i + 1) % sides
    bottom_c, top_c = 2 * sides, 2 * sides + 1
    tris = np.concatenate([np.column_stack([i, j, j + sides]), np.column_stack([i, j + sides, i + sides]),
                           np.column_stack([np.full(sides, bottom_c), j, i]),
                           np.column_stack([np.full(sides, top_c), i + sides, j + sides])])
    return vertices, tris


GROOVE_MESHES = {
    # file name: (bottom radius, top radius) with the grooved tip's radius R and root R - depth
    "fingertip_groove_lower.obj": (FINGERTIP_RADIUS["grooved"], FINGERTIP_RADIUS["grooved"] - GROOVE_DEPTH),
    "fingertip_groove_upper.obj": (FINGERTIP_RADIUS["grooved"] - GROOVE_DEPTH, FINGERTIP_RADIUS["grooved"]),
}


def _f(x: float) -> str:
    return f"{x:.15g}"


def _pose(xyz, rpy=(0.0, 0.0, 0.0), relative_to: str | None = None) -> str:
    rel = f' relative_to="{relative_to}"' if relative_to else ""
    return f"<pose{rel}>{' '.join(map(_f, list(xyz) + list(rpy)))}</pose>"


def _box_inertia(mass: float, size) -> str:
    x, y, z = size
    ixx, iyy, izz = (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
    return (f"<inertial><mass>{_f(mass)}</mass><inertia><ixx>{_f(ixx)}</ixx><ixy>0</ixy><ixz>0</ixz>"
            f"<iyy>{_f(iyy)}</iyy><iyz>0</iyz><izz>{_f(izz)}</izz></inertia></inertial>")


def _visual(name: str, geometry: str, xyz, rgba: str, rpy=(0.0, 0.0, 0.0)) -> str:
    return (f'<visual name="{name}">{_pose(xyz, rpy)}<geometry>{geometry}</geometry>'
            f"<material><diffuse>{rgba}</diffuse></material></visual>")


def _compliant(name: str, geometry: str, xyz, friction: float) -> str:
    return (f'<collision name="{name}">{_pose(xyz)}<geometry>{geometry}</geometry>'
            f"<drake:proximity_properties><drake:compliant_hydroelastic/>"
            f"<drake:hydroelastic_modulus>{_f(FINGERTIP_HYDROELASTIC_MODULUS)}</drake:hydroelastic_modulus>"
            f"<drake:mesh_resolution_hint>{_f(FINGERTIP_RESOLUTION_HINT)}</drake:mesh_resolution_hint>"
            f"<drake:hunt_crossley_dissipation>{_f(FINGERTIP_DISSIPATION)}</drake:hunt_crossley_dissipation>"
            f"<drake:mu_dynamic>{_f(friction)}</drake:mu_dynamic><drake:mu_static>{_f(friction)}</drake:mu_static>"
            f"</drake:proximity_properties></collision>")


def _cylinder(radius: float, length: float) -> str:
    return f"<cylinder><radius>{_f(radius)}</radius><length>{_f(length)}</length></cylinder>"


TIP_RGBA = "0.15 0.15 0.15 1"
SLIDE_RGBA = "0.1 0.1 0.1 1"
PALM_RGBA = "0.2 0.22 0.25 1"


def _fingertip_geometry(fingertip: str) -> str:
    """Visuals and collisions of a fingertip, in F (origin at its bottom centre)."""
    r = FINGERTIP_RADIUS[fingertip]
    mu = FINGERTIP_FRICTION[fingertip]
    if fingertip == "plain":
        c = (0, 0, FINGERTIP_LENGTH / 2)
        return (_visual("tip_visual", _cylinder(r, FINGERTIP_LENGTH), c, TIP_RGBA)
                + _compliant("tip", _cylinder(r, FINGERTIP_LENGTH), c, mu))
    lip, depth = GROOVE_LIP_HEIGHT, GROOVE_DEPTH
    body = FINGERTIP_LENGTH - lip - 2 * depth
    out = []
    for name, z0, height in (("lip", 0.0, lip), ("body", lip + 2 * depth, body)):
        c = (0, 0, z0 + height / 2)
        out.append(_visual(f"{name}_visual", _cylinder(r, height), c, TIP_RGBA))
        out.append(_compliant(name, _cylinder(r, height), c, mu))
    for name, z0 in (("groove_lower", lip), ("groove_upper", lip + depth)):
        mesh = (f'<mesh><uri>package://drakegrasp/hand/fingertip_{name}.obj</uri>'
                f"<drake:declare_convex/></mesh>")
        out.append(_visual(f"{name}_visual", mesh, (0, 0, z0), TIP_RGBA))
        out.append(_compliant(name, mesh, (0, 0, z0), mu))
    return "".join(out)


ROD_RADIUS = 4 * MM
ROD_LENGTH = 0.12


def hand_sdf(fingertip: str) -> str:
    """SDFormat text of the hand with the given fingertips (``"grooved"`` or ``"plain"``)."""
    if fingertip not in FINGERTIP_RADIUS:
        raise ValueError(f"fingertip must be one of {FINGERTIPS}, got {fingertip!r}")
    px, py, pz = PALM_SIZE
    links = [f'<link name="{PALM_BODY}">{_pose((0, 0, 0))}'
             f'{_box_inertia(PALM_MASS, PALM_SIZE).replace("<inertial>", "<inertial>" + _pose((0, 0, -pz / 2)))}'
             + _visual("palm_visual", f"<box><size>{_f(px)} {_f(py)} {_f(pz)}</size></box>",
                       (0, 0, -pz / 2), PALM_RGBA)
             + "</link>",
             f'<frame name="{CAMERA_FRAME}" attached_to="{PALM_BODY}">{_pose(P_HC, (math.pi, 0, 0))}</frame>']
    joints = []
    for i in range(1, N_FINGERS + 1):
        home = FINGER_HOMES[i - 1]
        carriage_z = -pz - 0.004
        names = finger_joint_names(i)
        bodies = (f"finger{i}_x_carriage", f"finger{i}_y_carriage", f"finger{i}")
        small = (0.03, 0.03, 0.008)
        links.append(f'<link name="{bodies[0]}">{_pose((home[0], home[1], carriage_z))}'
                     f"{_box_inertia(CARRIAGE_MASS, small)}"
                     + _visual("visual", f"<box><size>{' '.join(map(_f, small))}</size></box>", (0, 0, 0),
                               SLIDE_RGBA) + "</link>")
        links.append(f'<link name="{bodies[1]}">{_pose((home[0], home[1], carriage_z - 0.008))}'
                     f"{_box_inertia(CARRIAGE_MASS, small)}"
                     + _visual("visual", f"<box><size>{' '.join(map(_f, small))}</size></box>", (0, 0, 0),
                               SLIDE_RGBA) + "</link>")
        rod_center = (0, 0, FINGERTIP_LENGTH + ROD_LENGTH / 2)
        links.append(f'<link name="{bodies[2]}">{_pose(home)}'
                     f"<inertial>{_pose((0, 0, FINGERTIP_LENGTH))}<mass>{_f(SLIDE_MASS)}</mass><inertia>"
                     f"<ixx>1e-4</ixx><ixy>0</ixy><ixz>0</ixz><iyy>1e-4</iyy><iyz>0</iyz><izz>1e-5</izz>"
                     f"</inertia></inertial>"
                     + _visual("rod_visual", _cylinder(ROD_RADIUS, ROD_LENGTH), rod_center, SLIDE_RGBA)
                     + _fingertip_geometry(fingertip) + "</link>")
        parents = (PALM_BODY, bodies[0], bodies[1])
        for axis_index, (joint, parent, child, (lo, hi)) in enumerate(
                zip(names, parents, bodies, finger_joint_limits(i))):
            axis = ["0", "0", "0"]
            axis[axis_index] = "1"
            joints.append(f'<joint name="{joint}" type="prismatic"><parent>{parent}</parent>'
                          f"<child>{child}</child><axis><xyz expressed_in=\"__model__\">{' '.join(axis)}</xyz>"
                          f"<limit><lower>{_f(lo)}</lower><upper>{_f(hi)}</upper>"
                          f"<effort>{_f(FINGER_EFFORT_LIMIT)}</effort>"
                          f"<velocity>{_f(FINGER_VELOCITY_LIMIT)}</velocity></limit>"
                          f"<dynamics><damping>1.0</damping></dynamics></axis>"
                          f'<drake:controller_gains p="{_f(FINGER_PD_GAINS[0])}" d="{_f(FINGER_PD_GAINS[1])}"/>'
                          f"</joint>")
    body = "\n    ".join(links + joints)
    return (f'<?xml version="1.0"?>\n<!-- Nine-axis hand, {fingertip} fingertips; generated by '
            f'tools/generate_models.py. -->\n'
            f'<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n'
            f'  <model name="{HAND_MODEL_NAME}">\n    {body}\n  </model>\n</sdf>\n')
