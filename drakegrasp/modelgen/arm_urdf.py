"""URDF text of the Puma 762, from its DH table and joint data in :mod:`drakegrasp.hardware.puma`.

In the URDF, joint i+1's origin is ``xyz="a_i 0 d_i" rpy="alpha_i 0 0"`` in
link i and every joint turns about its z axis, so Drake's forward kinematics
equals the DH product (a test checks it).
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.hardware.puma import (ARM_JOINTS, ARM_LINKS, ARM_PD_GAINS, DEFAULT_BASE_HEIGHT, EFFORT_LIMITS,
                                      LINK_MASSES, LINK_RADII, MIN_INERTIA, PUMA_DH, VELOCITY_LIMITS, DHRow)


def _cylinder_inertia(mass: float, radius: float, length: float, axis: int) -> np.ndarray:
    """Principal inertia (kg m^2) of a solid cylinder about its centre, axis 0=x, 2=z."""
    axial = 0.5 * mass * radius ** 2
    transverse = mass * (3 * radius ** 2 + length ** 2) / 12.0
    diag = [transverse] * 3
    diag[axis] = axial
    return np.maximum(np.array(diag), MIN_INERTIA)


def _f(x: float) -> str:
    return f"{x:.15g}"


def _cylinder_visual(name: str, xyz, rpy, radius: float, length: float, rgba: str) -> str:
    return (f'    <visual name="{name}">\n'
            f'      <origin xyz="{" ".join(map(_f, xyz))}" rpy="{" ".join(map(_f, rpy))}"/>\n'
            f'      <geometry><cylinder radius="{_f(radius)}" length="{_f(length)}"/></geometry>\n'
            f'      <material name="puma_{"arm" if rgba == ARM_RGBA else "joint"}">'
            f'<color rgba="{rgba}"/></material>\n'
            f'    </visual>\n')


#: Visual colours: dark, so that the arm never passes the threshold that
#: separates the light part from the black table in the palm camera image.
ARM_RGBA = "0.05 0.05 0.055 1"
JOINT_RGBA = "0.03 0.03 0.03 1"


def _link_xml(i: int, row: DHRow) -> str:
    """Link i (1..6): a joint housing along z and cylinders along its DH offset d and length a."""
    mass, radius = LINK_MASSES[i - 1], LINK_RADII[i - 1]
    visuals = [_cylinder_visual(f"link{i}_housing", (0, 0, 0), (0, 0, 0), radius, 2 * radius, JOINT_RGBA)]
    pieces = []  # (centre, axis, length)
    if row.d > 0:
        pieces.append(((0.0, 0.0, row.d / 2), 2, row.d))
        visuals.append(_cylinder_visual(f"link{i}_offset", (0, 0, row.d / 2), (0, 0, 0),
                                        0.7 * radius, row.d, ARM_RGBA))
    if row.a > 0:
        pieces.append(((row.a / 2, 0.0, row.d), 0, row.a))
        visuals.append(_cylinder_visual(f"link{i}_length", (row.a / 2, 0, row.d), (0, math.pi / 2, 0),
                                        0.7 * radius, row.a, ARM_RGBA))
    if not pieces:
        pieces.append(((0.0, 0.0, 0.0), 2, 2 * radius))
    # Mass split over the pieces in proportion to their length; inertia about the link's COM.
    total = sum(p[2] for p in pieces)
    com = sum(np.array(p[0]) * p[2] for p in pieces) / total
    inertia = np.zeros((3, 3))
    for centre, axis, length in pieces:
        m = mass * length / total
        offset = np.array(centre) - com
        inertia += np.diag(_cylinder_inertia(m, 0.7 * radius, length, axis))
        inertia += m * (offset @ offset * np.eye(3) - np.outer(offset, offset))
    return (f'  <link name="{ARM_LINKS[i]}">\n'
            f'    <inertial>\n'
            f'      <origin xyz="{" ".join(map(_f, com))}" rpy="0 0 0"/>\n'
            f'      <mass value="{_f(mass)}"/>\n'
            f'      <inertia ixx="{_f(inertia[0, 0])}" ixy="{_f(inertia[0, 1])}" ixz="{_f(inertia[0, 2])}" '
            f'iyy="{_f(inertia[1, 1])}" iyz="{_f(inertia[1, 2])}" izz="{_f(inertia[2, 2])}"/>\n'
            f'    </inertial>\n' + "".join(visuals) + '  </link>\n')


def _joint_xml(i: int, origin_row: DHRow | None, base_height: float) -> str:
    row = PUMA_DH[i - 1]
    if origin_row is None:
        xyz, rpy = (0.0, 0.0, base_height), (0.0, 0.0, 0.0)
    else:
        xyz, rpy = (origin_row.a, 0.0, origin_row.d), (origin_row.alpha, 0.0, 0.0)
    return (f'  <joint name="{ARM_JOINTS[i - 1]}" type="revolute">\n'
            f'    <parent link="{ARM_LINKS[i - 1]}"/>\n'
            f'    <child link="{ARM_LINKS[i]}"/>\n'
            f'    <origin xyz="{" ".join(map(_f, xyz))}" rpy="{" ".join(map(_f, rpy))}"/>\n'
            f'    <axis xyz="0 0 1"/>\n'
            f'    <limit lower="{_f(-row.limit)}" upper="{_f(row.limit)}" '
            f'effort="{_f(EFFORT_LIMITS[i - 1])}" velocity="{_f(VELOCITY_LIMITS[i - 1])}"/>\n'
            f'    <dynamics damping="1.0"/>\n'
            f'  </joint>\n'
            f'  <transmission name="{ARM_JOINTS[i - 1]}_transmission">\n'
            f'    <type>transmission_interface/SimpleTransmission</type>\n'
            f'    <joint name="{ARM_JOINTS[i - 1]}"><hardwareInterface>PositionJointInterface'
            f'</hardwareInterface></joint>\n'
            f'    <actuator name="{ARM_JOINTS[i - 1]}_motor"><mechanicalReduction>1</mechanicalReduction>'
            f'<drake:controller_gains p="{_f(ARM_PD_GAINS[i - 1][0])}" d="{_f(ARM_PD_GAINS[i - 1][1])}"/>'
            f'</actuator>\n'
            f'  </transmission>\n')


def puma_urdf(base_height: float = DEFAULT_BASE_HEIGHT) -> str:
    """URDF text of the Puma 762 with joint 1 ``base_height`` (m) above the mount."""
    base_mass = 60.0
    base_inertia = _cylinder_inertia(base_mass, 0.18, base_height, 2)
    out = ['<?xml version="1.0"?>\n',
           f'<!-- Puma 762 from its DH table; generated by tools/generate_models.py, '
           f'base height {base_height} m. -->\n',
           '<robot name="puma762" xmlns:drake="http://drake.mit.edu">\n',
           f'  <link name="{ARM_LINKS[0]}">\n'
           f'    <inertial>\n'
           f'      <origin xyz="0 0 {_f(base_height / 2)}" rpy="0 0 0"/>\n'
           f'      <mass value="{_f(base_mass)}"/>\n'
           f'      <inertia ixx="{_f(base_inertia[0])}" ixy="0" ixz="0" iyy="{_f(base_inertia[1])}" '
           f'iyz="0" izz="{_f(base_inertia[2])}"/>\n'
           f'    </inertial>\n'
           + _cylinder_visual("base_column", (0, 0, (base_height - 0.14) / 2), (0, 0, 0), 0.18,
                              base_height - 0.14, ARM_RGBA)
           + '  </link>\n']
    for i in range(1, 7):
        out.append(_link_xml(i, PUMA_DH[i - 1]))
        out.append(_joint_xml(i, PUMA_DH[i - 2] if i > 1 else None, base_height))
    last = PUMA_DH[5]
    out.append(f'  <link name="{ARM_LINKS[7]}"/>\n'
               f'  <joint name="puma_flange_weld" type="fixed">\n'
               f'    <parent link="{ARM_LINKS[6]}"/>\n'
               f'    <child link="{ARM_LINKS[7]}"/>\n'
               f'    <origin xyz="{_f(last.a)} 0 {_f(last.d)}" rpy="{_f(last.alpha)} 0 0"/>\n'
               f'  </joint>\n')
    out.append('</robot>\n')
    return "".join(out)
