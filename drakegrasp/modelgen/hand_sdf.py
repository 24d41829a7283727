"""SDFormat text of the nine-axis hand and the groove meshes, from :mod:`drakegrasp.hardware.hand`."""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.hardware.fingertips import FINGERTIP_RADIUS, FINGERTIPS
from drakegrasp.hardware.hand import (CARRIAGE_MASS, CAMERA_FRAME, FINGER_EFFORT_LIMIT, FINGER_HOMES,
                                      FINGER_PD_GAINS, FINGER_VELOCITY_LIMIT, FINGERTIP_DISSIPATION,
                                      FINGERTIP_FRICTION, FINGERTIP_HYDROELASTIC_MODULUS, FINGERTIP_LENGTH,
                                      FINGERTIP_RESOLUTION_HINT, FRUSTUM_SIDES, GROOVE_DEPTH, GROOVE_LIP_HEIGHT,
                                      HAND_MODEL_NAME, MM, N_FINGERS, P_HC, PALM_BODY, PALM_MASS, PALM_SIZE,
                                      SLIDE_MASS, finger_joint_limits, finger_joint_names)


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


#: A finger carriage's box (m).
CARRIAGE_SIZE = (0.03, 0.03, 0.008)


def _carriage(name: str, xyz, friction: float) -> str:
    """A carriage link: a small box, visual and compliant collision (met by the part and table)."""
    box = f"<box><size>{' '.join(map(_f, CARRIAGE_SIZE))}</size></box>"
    return (f'<link name="{name}">{_pose(xyz)}{_box_inertia(CARRIAGE_MASS, CARRIAGE_SIZE)}'
            + _visual("visual", box, (0, 0, 0), SLIDE_RGBA) + _compliant("carriage", box, (0, 0, 0), friction)
            + "</link>")


def hand_sdf(fingertip: str) -> str:
    """SDFormat text of the hand with the given fingertips (``"grooved"`` or ``"plain"``)."""
    if fingertip not in FINGERTIP_RADIUS:
        raise ValueError(f"fingertip must be one of {FINGERTIPS}, got {fingertip!r}")
    px, py, pz = PALM_SIZE
    links = [f'<link name="{PALM_BODY}">{_pose((0, 0, 0))}'
             f'{_box_inertia(PALM_MASS, PALM_SIZE).replace("<inertial>", "<inertial>" + _pose((0, 0, -pz / 2)))}'
             + _visual("palm_visual", f"<box><size>{_f(px)} {_f(py)} {_f(pz)}</size></box>",
                       (0, 0, -pz / 2), PALM_RGBA)
             + _compliant("palm", f"<box><size>{_f(px)} {_f(py)} {_f(pz)}</size></box>", (0, 0, -pz / 2),
                          FINGERTIP_FRICTION[fingertip])
             + "</link>",
             f'<frame name="{CAMERA_FRAME}" attached_to="{PALM_BODY}">{_pose(P_HC, (math.pi, 0, 0))}</frame>']
    joints = []
    for i in range(1, N_FINGERS + 1):
        home = FINGER_HOMES[i - 1]
        carriage_z = -pz - 0.004
        names = finger_joint_names(i)
        bodies = (f"finger{i}_x_carriage", f"finger{i}_y_carriage", f"finger{i}")
        for body, z in ((bodies[0], carriage_z), (bodies[1], carriage_z - CARRIAGE_SIZE[2])):
            links.append(_carriage(body, (home[0], home[1], z), FINGERTIP_FRICTION[fingertip]))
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
