"""Where the cell's model files live: the Drake package ``drakegrasp`` and its file names.

The package is the repository's top-level ``models/`` folder (``package.xml``
names it ``drakegrasp``; files refer to each other as
``package://drakegrasp/...``). A wheel carries it inside the Python package
as ``drakegrasp/models``; an editable install uses the source tree's folder.
Model instance names are fixed here, so that code and directives agree.
"""

from __future__ import annotations

from pathlib import Path

from drakegrasp.errors import DrakeGraspError

PACKAGE_NAME = "drakegrasp"
ARM_URDF = "arm/puma762.urdf"
PEDESTAL_SDF = "arm/pedestal.sdf"
TABLE_SDF = "table/table.sdf"
#: Model instance names in the cell (the part's instance is named after the part).
TABLE_MODEL = "table"
ARM_MODEL = "puma762"
PEDESTAL_MODEL = "pedestal"
HAND_MODEL = "drakegrasp_hand"
#: The part's body, its two collision geometries (the full mesh, met by the fingertips; the
#: coarse foot, met by the table), and the table-top frame T, in their model files.
PART_BODY = "part"
PART_MESH_COLLISION = "collision"
PART_FOOT_COLLISION = "table_contact"
TABLE_TOP_FRAME = "table_top"
#: Frames the cell directives add: the arm's mount M and the hand's mount on the flange.
ARM_MOUNT_FRAME = "arm_mount"
HAND_MOUNT_FRAME = "hand_mount"
#: The named scenarios shipped with the models.
SCENARIOS_YAML = "scenarios.yaml"


def package_dir() -> Path:
    """The folder of the ``drakegrasp`` Drake package (the one holding ``package.xml``)."""
    here = Path(__file__).resolve().parents[1]
    for candidate in (here / "models", here.parent / "models"):  # wheel, then source tree
        if (candidate / "package.xml").is_file():
            return candidate
    raise DrakeGraspError(f"the drakegrasp model package is missing: no package.xml in {here / 'models'} "
                          f"or {here.parent / 'models'}; reinstall drakegrasp")


def package_xml_path() -> Path:
    return package_dir() / "package.xml"


def url(relative: str) -> str:
    """``package://drakegrasp/<relative>``."""
    return f"package://{PACKAGE_NAME}/{relative}"


def hand_sdf_path(fingertip: str) -> str:
    """Package-relative path of the hand model with the given fingertips."""
    return f"hand/hand_{fingertip}.sdf"


def part_mesh_path(name: str) -> str:
    return f"parts/{name}.obj"


def part_collision_path(name: str) -> str:
    """The part's collision mesh (coarser than its visual mesh): met by the fingertips."""
    return f"parts/{name}_collision.obj"


def part_foot_path(name: str) -> str:
    """The part's coarse foot mesh: the only geometry of the part that touches the table."""
    return f"parts/{name}_foot.obj"


def part_sdf_path(name: str) -> str:
    return f"parts/{name}.sdf"


def part_directives_path(name: str) -> str:
    """Directives that add the part ``name`` alone."""
    return f"parts/{name}.dmd.yaml"


def base_cell_directives_path(fingertip: str) -> str:
    """Directives of the cell without a part: table, pedestal, arm on its mount, hand with ``fingertip``."""
    return f"cell_{fingertip}.dmd.yaml"


def cell_directives_path(name: str) -> str:
    """Directives of the whole cell holding part ``name``, with the part's own fingertips."""
    return f"cells/{name}.dmd.yaml"
