"""The part's surface as the fingertips meet it: its collision body triangulated on a grid.

The part's collision mesh (``models/parts/NAME_collision.obj``) triangulates every flat face over
the outline's own vertices (a constrained Delaunay triangulation that adds none): a sheet's top
and bottom faces become slivers that span the part, and a straight edge's side wall two
triangles as long as the edge. A fingertip pressed on an edge overlaps the bounding volumes of
all of them, and Drake clips each against the tip's tetrahedra: part1's grasp cost 8 ms of
contact geometry per 1 ms step, most of the step.

:func:`fingertip_contact_mesh` is the same closed surface (the same prisms, the outline's
vertices, the same collision chord error) with no triangle larger than a grid cell: the outline
is split into segments of at most ``cell`` and every flat face is triangulated cell by cell of
a ``cell`` x ``cell`` grid. The surface is the same point set; only its triangles (and so the
contact's polygons) differ. The station gives it to the fingertips in place of the model
file's mesh (``drakegrasp.cell.station``). Measured on part1's held grasp (CPU time
per 1 ms step in the cell): the model's mesh 9.5 ms, grids of 40, 20, 10 and 5 mm 6.3, 5.5,
5.4 and 5.6 ms; hence ``CONTACT_MESH_CELL``.
"""

from __future__ import annotations

import functools

from drakegrasp.catalog.bodies import COLLISION_CHORD_ERROR_FRACTION, part_prisms
from drakegrasp.geometry import mesh

#: Grid cell (m) of the fingertips' contact mesh: the largest extent of any of its triangles'
#: sides along x or y (see the module docstring for the measurements).
CONTACT_MESH_CELL = 0.01
#: Name of the contact mesh's collision geometry on the part's body.
FINGERTIP_CONTACT_GEOMETRY = "fingertip_contact"


@functools.lru_cache(maxsize=None)
def fingertip_contact_mesh(name: str, cell: float = CONTACT_MESH_CELL) -> mesh.TriangleMesh:
    """The surface of catalog shape ``name``'s collision body (m, in P) with no triangle wider
    than ``cell`` (m) along x or y (see the module docstring); computed once per shape and cell."""
    prisms, _ = part_prisms(name, COLLISION_CHORD_ERROR_FRACTION)
    return mesh.merge(mesh.gridded_prism(prism.footprint, prism.z_bottom, prism.z_top, cell) for prism in prisms)


def drake_mesh(name: str, cell: float = CONTACT_MESH_CELL):
    """:func:`fingertip_contact_mesh` as a Drake ``Mesh`` shape held in memory."""
    from pydrake.common import MemoryFile
    from pydrake.geometry import InMemoryMesh, Mesh

    text = mesh.obj_text(fingertip_contact_mesh(name, cell), f"{name}_{FINGERTIP_CONTACT_GEOMETRY}")
    return Mesh(InMemoryMesh(mesh_file=MemoryFile(text, ".obj", f"{name}_{FINGERTIP_CONTACT_GEOMETRY}.obj")))
