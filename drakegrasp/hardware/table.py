"""The black table of the cell, and the contact properties of the parts on it (numbers only).

T, the table frame, has its origin on the middle of the working area of the
top face, z up; the arm's pedestal stands at the table's -x edge.
"""

#: Table top size (m) along x and y of T, and the position (m) of its middle in T.
TABLE_SIZE = (0.9, 0.9)
TABLE_CENTER = (0.15, 0.0)
#: Thickness of the top (m) and height of its legs (m, visual only).
TABLE_THICKNESS = 0.04
TABLE_LEG_HEIGHT = 0.7
#: Hydroelastic modulus (Pa), Hunt-Crossley dissipation (s/m) and Coulomb friction of the compliant top.
TABLE_HYDROELASTIC_MODULUS = 1.0e7
TABLE_DISSIPATION = 5.0
TABLE_FRICTION = 0.4
#: Coulomb friction of every part (rigid hydroelastic).
PART_FRICTION = 0.4
#: Visual colour of the parts (RGBA): light grey, separated from the black table by a threshold.
PART_RGBA = (0.8, 0.8, 0.8, 1.0)
#: The arm's mount M in T: position (m) and yaw about z (rad). The mount stands on a
#: pedestal beside the table, 0.6 m above the table top, turned so that joint 1 stays
#: well inside its limits both for the first image (palm camera 1.3 m above the table)
#: and for grasps on the table (palm about 0.1 m above it).
ARM_MOUNT_XYZ = (-0.5, 0.0, 0.6)
ARM_MOUNT_YAW_DEG = -90.0
#: The arm's pedestal (visual only): radius (m) and colour (RGBA, dark).
PEDESTAL_RADIUS = 0.2
PEDESTAL_RGBA = (0.04, 0.04, 0.045, 1.0)
