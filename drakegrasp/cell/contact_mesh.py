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

import numpy as np

from drakegrasp.catalog.bodies import COLLISION_CHORD_ERROR_FRACTION, part_prisms
from drakegrasp.geometry import mesh

#: Grid cell (m) of the fingertips' contact mesh: the largest extent of any of its triangles'
#: sides along x or y (see the module docstring for the measurements).
CONTACT_MESH_CELL = 0.01
#: Name of the contact mesh's collision geometry on the part's body.
FINGERTIP_CONTACT_GEOMETRY = "fingertip_contact"
#: Pieces of a grid cell's footprint smaller than this area (m^2) are slivers of the polygon
#: operations, not material.
MIN_PIECE_AREA = 1e-12


def _gridded_faces(footprint, z_bottom: float, z_top: float, cell: float) -> list[mesh.TriangleMesh]:
    """The top (up) and bottom (down) faces of a prism, triangulated per grid cell."""
    import shapely

    x0, y0, x1, y1 = footprint.bounds
    xs = np.arange(x0, x1, cell)
    ys = np.arange(y0, y1, cell)
    boxes = [shapely.box(x, y, x + cell, y + cell) for x in xs for y in ys]
    faces = []
    for piece in shapely.intersection(footprint, np.array(boxes, dtype=object)):
        for polygon in getattr(piece, "geoms", [piece]):
            if polygon.geom_type != "Polygon" or polygon.area <= MIN_PIECE_AREA:
                continue
            v2, triangles, _ = mesh.triangulate_footprint(polygon)
            n = len(v2)
            vertices = np.concatenate([np.column_stack([v2, np.full(n, z_bottom)]),
                                       np.column_stack([v2, np.full(n, z_top)])])
            faces.append(mesh.TriangleMesh(vertices, np.concatenate([triangles + n, triangles[:, ::-1]])))
    return faces


def _side_walls(footprint, z_bottom: float, z_top: float) -> mesh.TriangleMesh:
    """The vertical walls of a prism, one quad (two triangles) per segment of its rings."""
    from shapely.geometry.polygon import orient

    polygon = orient(footprint, sign=1.0)
    vertices, triangles, offset = [], [], 0
    for ring in [polygon.exterior, *polygon.interiors]:
        pts = np.asarray(ring.coords, float)[:-1]
        n = len(pts)
        vertices += [np.column_stack([pts, np.full(n, z_bottom)]), np.column_stack([pts, np.full(n, z_top)])]
        a = offset + np.arange(n)
        b = offset + (np.arange(n) + 1) % n
        # Material lies to the left of each ring (exterior counter-clockwise, holes clockwise):
        # the walls face to the right.
        triangles += [np.column_stack([a, b, b + n]), np.column_stack([a, b + n, a + n])]
        offset += 2 * n
    return mesh.TriangleMesh(np.concatenate(vertices), np.concatenate(triangles).astype(np.int64))


@functools.lru_cache(maxsize=None)
def fingertip_contact_mesh(name: str, cell: float = CONTACT_MESH_CELL) -> mesh.TriangleMesh:
    """The surface of catalog shape ``name``'s collision body (m, in P) with no triangle wider
    than ``cell`` (m) along x or y (see the module docstring); computed once per shape and cell."""
    import shapely

    prisms, _ = part_prisms(name, COLLISION_CHORD_ERROR_FRACTION)
    pieces = []
    for prism in prisms:
        footprint = shapely.segmentize(prism.footprint, cell)
        pieces += _gridded_faces(footprint, prism.z_bottom, prism.z_top, cell)
        pieces.append(_side_walls(footprint, prism.z_bottom, prism.z_top))
    return mesh.merge(pieces)


def drake_mesh(name: str, cell: float = CONTACT_MESH_CELL):
    """:func:`fingertip_contact_mesh` as a Drake ``Mesh`` shape held in memory."""
    from pydrake.common import MemoryFile
    from pydrake.geometry import InMemoryMesh, Mesh

    text = mesh.obj_text(fingertip_contact_mesh(name, cell), f"{name}_{FINGERTIP_CONTACT_GEOMETRY}")
    return Mesh(InMemoryMesh(mesh_file=MemoryFile(text, ".obj", f"{name}_{FINGERTIP_CONTACT_GEOMETRY}.obj")))
