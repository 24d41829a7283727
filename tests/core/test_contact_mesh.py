"""The fingertips' contact mesh (drakegrasp.cell.contact_mesh): the collision body's surface on a grid."""

from __future__ import annotations

import numpy as np
import pytest

from drakegrasp.cell.contact_mesh import CONTACT_MESH_CELL, fingertip_contact_mesh
from drakegrasp.geometry.mesh import mesh_mass_properties
from drakegrasp.modelgen.part_sdf import collision_mesh


@pytest.mark.parametrize("name", ["part1", "part2", "part3"])
def test_the_contact_mesh_is_the_collision_body_with_no_triangle_wider_than_a_cell(name):
    full, gridded = collision_mesh(name), fingertip_contact_mesh(name)
    a, b = mesh_mass_properties(full, 1.0), mesh_mass_properties(gridded, 1.0)
    # the same solid: volume, centre and inertia agree (a wrongly oriented or missing face would not)
    assert b.mass == pytest.approx(a.mass, rel=1e-9)
    np.testing.assert_allclose(b.p_PScm, a.p_PScm, atol=1e-9)
    np.testing.assert_allclose(b.I_SScm_P, a.I_SScm_P, rtol=1e-6, atol=1e-15)
    np.testing.assert_allclose(gridded.vertices.min(axis=0), full.vertices.min(axis=0), atol=1e-12)
    np.testing.assert_allclose(gridded.vertices.max(axis=0), full.vertices.max(axis=0), atol=1e-12)
    # the same surface, only cut finer (its cells' vertices are not shared: Drake's rigid
    # hydroelastic mesh needs no watertight topology)
    def area(m):
        a_, b_, c_ = (m.vertices[m.triangles[:, k]] for k in range(3))
        return float(0.5 * np.linalg.norm(np.cross(b_ - a_, c_ - a_), axis=1).sum())

    assert area(gridded) == pytest.approx(area(full), rel=1e-9)
    assert len(gridded.triangles) > len(full.triangles)
    # no triangle spans more than a cell along x or y; the model's mesh has some that do
    def widest(m):
        xy = m.vertices[m.triangles][:, :, :2]
        return float((xy.max(axis=1) - xy.min(axis=1)).max())

    assert widest(gridded) <= CONTACT_MESH_CELL + 1e-9 < widest(full)
