"""Writers of every generated file of the ``drakegrasp`` Drake package (``models/``), no pydrake.

``tools/generate_models.py`` writes :func:`generated_files` into ``models/``;
the output is deterministic, so the committed files are checked by
regenerating them (a test does). Hand-written files of the package
(:data:`HAND_WRITTEN`: the named scenarios) are not generated.
"""

from __future__ import annotations

from pathlib import Path

from drakegrasp.catalog import example_names
from drakegrasp.catalog.bodies import part_prisms
from drakegrasp.catalog.settings import default_fingertip
from drakegrasp.geometry import mesh
from drakegrasp.hardware import package
from drakegrasp.hardware.fingertips import FINGERTIPS
from drakegrasp.modelgen.arm_urdf import puma_urdf
from drakegrasp.modelgen.directives import base_cell_directives, cell_directives, part_directives
from drakegrasp.modelgen.hand_sdf import GROOVE_MESHES, frustum_mesh, hand_sdf
from drakegrasp.modelgen.part_sdf import collision_mesh, foot_mesh, part_sdf
from drakegrasp.modelgen.table_sdf import pedestal_sdf, table_sdf
from drakegrasp.hardware.hand import GROOVE_DEPTH

#: Files of the package written by hand, not by the generator.
HAND_WRITTEN = (package.SCENARIOS_YAML,)


def package_xml() -> str:
    return ('<?xml version="1.0"?>\n<package format="2">\n'
            f'  <name>{package.PACKAGE_NAME}</name>\n  <version>0.1.0</version>\n'
            '  <description>Models of the drakegrasp cell: Puma 762 arm, nine-axis hand, table, parts.'
            '</description>\n  <maintainer email="drakegrasp@example.com">drakegrasp</maintainer>\n'
            '  <license>BSD-3-Clause</license>\n</package>\n')


def generated_files() -> dict[str, str]:
    """Every generated file of the package: package-relative path -> text."""
    files = {"package.xml": package_xml(), package.ARM_URDF: puma_urdf(), package.PEDESTAL_SDF: pedestal_sdf(),
             package.TABLE_SDF: table_sdf()}
    for tip in FINGERTIPS:
        files[package.hand_sdf_path(tip)] = hand_sdf(tip)
        files[package.base_cell_directives_path(tip)] = base_cell_directives(tip)
    for file_name, (r0, r1) in GROOVE_MESHES.items():
        v, t = frustum_mesh(r0, r1, GROOVE_DEPTH)
        files[f"hand/{file_name}"] = mesh.obj_text(mesh.TriangleMesh(v, t), file_name[:-4])
    for name in example_names():
        prisms, density = part_prisms(name)
        surface = mesh.prisms_mesh(prisms)
        files[package.part_mesh_path(name)] = mesh.obj_text(surface, name)
        files[package.part_collision_path(name)] = mesh.obj_text(collision_mesh(name), f"{name}_collision")
        files[package.part_foot_path(name)] = mesh.obj_text(foot_mesh(name), f"{name}_foot")
        files[package.part_sdf_path(name)] = part_sdf(name, mesh.mesh_mass_properties(surface, density))
        files[package.part_directives_path(name)] = part_directives(name)
        files[package.cell_directives_path(name)] = cell_directives(name, default_fingertip(name))
    return files


def write_models(directory: Path) -> list[Path]:
    """Write every generated file under ``directory`` (the package folder)."""
    root = Path(directory)
    written = []
    for rel, text in generated_files().items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        written.append(path)
    return written
