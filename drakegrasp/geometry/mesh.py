"""Surface meshes of extruded parts and their mass properties (numpy and shapely only).

A part's body is a union of vertical prisms (:class:`drakegrasp.catalog.parts.Prism`);
each prism becomes a closed, outward-oriented triangle surface: its footprint
triangulated (shapely's constrained Delaunay triangulation, which adds no
vertices) for the top and bottom faces, and one quad per footprint edge for
the sides. The output is deterministic: the same prisms give byte-identical
OBJ text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

#: Digits after the decimal point of OBJ coordinates (metres): 1e-8 m.
OBJ_DECIMALS = 8
#: Vertices of a footprint closer than this (m) are merged before meshing.
VERTEX_MERGE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class TriangleMesh:
    """Vertices (N x 3, metres) and triangles (M x 3 vertex indices, counter-clockwise seen from outside)."""

    vertices: np.ndarray
    triangles: np.ndarray


def _ring(coords) -> np.ndarray:
    """A closed shapely ring as an array without the repeated last vertex, near-duplicates dropped."""
    pts = np.asarray(coords, float)[:-1]
    keep = np.linalg.norm(pts - np.roll(pts, 1, axis=0), axis=1) > VERTEX_MERGE_TOLERANCE
    return pts[keep]


def triangulate_footprint(polygon) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Triangles of a shapely polygon (with holes) over its own vertices.

    Returns (vertices 2D, triangles counter-clockwise, rings as vertex-index
    arrays: the exterior counter-clockwise, holes clockwise).
    """
    import shapely
    from shapely.geometry.polygon import orient

    polygon = orient(polygon, sign=1.0)
    rings = [_ring(polygon.exterior.coords)] + [_ring(r.coords) for r in polygon.interiors]
    clean = shapely.Polygon(rings[0], rings[1:])
    vertices = np.concatenate(rings, axis=0)
    index = {(float(x), float(y)): i for i, (x, y) in enumerate(vertices)}
    ring_indices, start = [], 0
    for ring in rings:
        ring_indices.append(np.arange(start, start + len(ring)))
        start += len(ring)
    triangles = []
    for tri in shapely.constrained_delaunay_triangles(clean).geoms:
        corners = np.asarray(tri.exterior.coords, float)[:3]
        ids = [index[(float(x), float(y))] for x, y in corners]
        a, b, c = vertices[ids]
        if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) < 0:
            ids = [ids[0], ids[2], ids[1]]
        triangles.append(ids)
    return vertices, np.asarray(triangles, dtype=np.int64).reshape(-1, 3), ring_indices


def extrude(polygon, z_bottom: float, z_top: float) -> TriangleMesh:
    """A closed surface: the polygon extruded between two heights (m)."""
    v2, tris, rings = triangulate_footprint(polygon)
    n = len(v2)
    vertices = np.concatenate([np.column_stack([v2, np.full(n, z_bottom)]),
                               np.column_stack([v2, np.full(n, z_top)])])
    faces = [tris + n, tris[:, ::-1]]
    for ring in rings:
        a, b = ring, np.roll(ring, -1)
        # Material lies to the left of each ring: the side faces point to the right.
        faces.append(np.column_stack([a, b, b + n]))
        faces.append(np.column_stack([a, b + n, a + n]))
    return TriangleMesh(vertices, np.concatenate(faces).astype(np.int64))


def merge(meshes: Iterable[TriangleMesh]) -> TriangleMesh:
    """One mesh holding several closed surfaces."""
    vertices, triangles, offset = [], [], 0
    for mesh in meshes:
        vertices.append(mesh.vertices)
        triangles.append(mesh.triangles + offset)
        offset += len(mesh.vertices)
    return TriangleMesh(np.concatenate(vertices), np.concatenate(triangles))


#: Pieces of a grid cell's footprint smaller than this area (m^2) are slivers of the polygon
#: operations, not material.
MIN_PIECE_AREA = 1e-12


def _gridded_faces(footprint, z_bottom: float, z_top: float, cell: float) -> list[TriangleMesh]:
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
            v2, triangles, _ = triangulate_footprint(polygon)
            n = len(v2)
            vertices = np.concatenate([np.column_stack([v2, np.full(n, z_bottom)]),
                                       np.column_stack([v2, np.full(n, z_top)])])
            faces.append(TriangleMesh(vertices, np.concatenate([triangles + n, triangles[:, ::-1]])))
    return faces


def _side_walls(footprint, z_bottom: float, z_top: float) -> TriangleMesh:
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
    return TriangleMesh(np.concatenate(vertices), np.concatenate(triangles).astype(np.int64))


def gridded_prism(footprint, z_bottom: float, z_top: float, cell: float) -> TriangleMesh:
    """The closed surface of a prism (a shapely polygon between two heights, m) with no triangle
    wider than ``cell`` (m) along x or y: the rings split into segments of at most ``cell``, the
    top and bottom faces triangulated cell by cell of a ``cell`` x ``cell`` grid."""
    import shapely

    footprint = shapely.segmentize(footprint, cell)
    return merge([*_gridded_faces(footprint, z_bottom, z_top, cell), _side_walls(footprint, z_bottom, z_top)])


def prisms_mesh(prisms: Sequence, scale: float = 1.0) -> TriangleMesh:
    """The surface of a union of :class:`~drakegrasp.catalog.parts.Prism`, lengths multiplied by ``scale``."""
    mesh = merge(extrude(p.footprint, p.z_bottom, p.z_top) for p in prisms)
    return TriangleMesh(mesh.vertices * scale, mesh.triangles)


def face_normals(mesh: TriangleMesh) -> np.ndarray:
    """Unit outward normals of the triangles (M x 3)."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def obj_text(mesh: TriangleMesh, name: str) -> str:
    """Wavefront OBJ text of a mesh (metres, 1-based indices, flat face normals), deterministic."""
    lines = [f"# {name}: generated by tools/generate_models.py; units: metres", f"o {name}"]
    fmt = f"{{:.{OBJ_DECIMALS}f}}"

    def row(tag, values):
        return tag + " " + " ".join(fmt.format(v + 0.0).replace("-0.00000000", "0.00000000") for v in values)

    lines += [row("v", v) for v in mesh.vertices]
    normals = np.round(face_normals(mesh), OBJ_DECIMALS)
    unique, normal_index = np.unique(normals, axis=0, return_inverse=True)
    lines += [row("vn", n) for n in unique]
    lines += [f"f {a + 1}//{k + 1} {b + 1}//{k + 1} {c + 1}//{k + 1}"
              for (a, b, c), k in zip(mesh.triangles, normal_index.reshape(-1))]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), centre of mass p_PScm (m) and rotational inertia about it, in P (kg m^2)."""

    mass: float
    p_PScm: np.ndarray
    I_SScm_P: np.ndarray


def mesh_mass_properties(mesh: TriangleMesh, density: float) -> MassProperties:
    """Mass properties of the solid bounded by a closed, outward-oriented mesh.

    Sums signed tetrahedra (origin, a, b, c); internal faces shared by two
    prisms cancel out.
    """
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    volume = det.sum() / 6.0
    mass = density * volume
    center = (det[:, None] * (a + b + c)).sum(axis=0) / 24.0 / volume
    # Second moments of the tetrahedra about the origin: integral of r r^T.
    s = a + b + c
    second = np.einsum("i,ij,ik->jk", det, s, s) + sum(np.einsum("i,ij,ik->jk", det, v, v) for v in (a, b, c))
    second *= density / 120.0
    inertia_origin = np.trace(second) * np.eye(3) - second
    d = center
    inertia_com = inertia_origin - mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return MassProperties(float(mass), center, inertia_com)


def area_moments(polygon) -> tuple[float, tuple[float, float], float]:
    """(area m^2, centroid (x, y) m, radius of gyration about the centroid m) of a planar region of
    uniform density: a shapely Polygon or MultiPolygon, holes subtracted (Green's theorem over every
    ring, holes wound the other way)."""
    import shapely

    area = sx = sy = sxx = syy = 0.0
    for part in shapely.get_parts(polygon):
        part = shapely.geometry.polygon.orient(part, 1.0)  # exterior counter-clockwise, holes clockwise
        for ring in [part.exterior, *part.interiors]:
            xy = np.asarray(ring.coords)
            x0, y0, x1, y1 = xy[:-1, 0], xy[:-1, 1], xy[1:, 0], xy[1:, 1]
            cross = x0 * y1 - x1 * y0
            area += 0.5 * float(cross.sum())
            sx += float(((x0 + x1) * cross).sum()) / 6.0
            sy += float(((y0 + y1) * cross).sum()) / 6.0
            sxx += float(((x0 * x0 + x0 * x1 + x1 * x1) * cross).sum()) / 12.0
            syy += float(((y0 * y0 + y0 * y1 + y1 * y1) * cross).sum()) / 12.0
    if not area > 0:
        return 0.0, (0.0, 0.0), 0.0
    cx, cy = sx / area, sy / area
    polar = (sxx + syy) / area - (cx * cx + cy * cy)
    return area, (cx, cy), math.sqrt(max(polar, 0.0))
