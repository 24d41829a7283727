"""Draw the cell, an edge model and a grasp in Drake's Meshcat; export one static HTML file.

Everything is drawn in the world frame W, which is the table frame T. An
edge model or plan result in another frame F (the part frame P for a plan
from the part's outline) is placed with ``X_TF``. Plans are drawn slightly
above the part's top so they stay visible.

Typical use::

    meshcat = Meshcat()
    station = make_station(scenario, meshcat=meshcat)
    publish_default_state(station)                      # the cell, drawn once
    draw_edge_model(meshcat, model, z=station.cell.part_height, X_TF=X_TP)
    draw_grasp(meshcat, result.best, finger_radius, z=station.cell.part_height, X_TF=X_TP)
    look_at_part(meshcat, station.cell)                 # the camera on the part, kept in the page
    write_static_html(meshcat, "cell.html")

Every view of the cell opens framed on the part (:mod:`drakegrasp.sim.recording`): Meshcat's
default camera, 3 m off, shows the pedestal and the table, not the part.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, MeshcatParams, Rgba, Sphere
from pydrake.math import RigidTransform

#: Height (m) above the part's top at which edges and grasps are drawn.
DRAW_LIFT = 1e-3
#: Colours: concave segments, non-concave segments, grasp polygon, contacts, fingertips.
CONCAVE_RGBA = Rgba(0.9, 0.15, 0.1, 1.0)
NON_CONCAVE_RGBA = Rgba(0.1, 0.45, 0.95, 1.0)
POLYGON_RGBA = Rgba(0.1, 0.8, 0.2, 1.0)
CONTACT_RGBA = Rgba(1.0, 0.85, 0.0, 1.0)
FINGERTIP_RGBA = Rgba(0.95, 0.55, 0.1, 0.6)
#: Line width (pixels) of drawn edges and polygons.
LINE_WIDTH = 3.0
#: Fingertip disc thickness (m) and contact marker radius, as fractions of the finger radius.
DISC_THICKNESS_FRACTION = 0.3
CONTACT_MARKER_FRACTION = 0.25
#: Meshcat paths of the drawings. Their names are the legend of what they draw (Meshcat's controls
#: list them so): every line :func:`show_scenario` draws is under one of them.
EDGES_PATH = "/drakegrasp/edge segments (red concave, blue non-concave)"
GRASP_PATH = "/drakegrasp/best grasp (green polygon, orange fingertips, yellow contacts)"


def start_meshcat(port: Optional[int] = None) -> Meshcat:
    """A Meshcat server on ``port`` (or a free port from Drake's default range)."""
    params = MeshcatParams()
    if port is not None:
        params.port = port
    return Meshcat(params)


def _as_matrix(X_TF) -> np.ndarray:
    if X_TF is None:
        return np.eye(4)
    if isinstance(X_TF, RigidTransform):
        return X_TF.GetAsMatrix4()
    return np.asarray(X_TF, float)


def _to_T(points_F: np.ndarray, z: float, X_TF) -> np.ndarray:
    """Planar points (N x 2) of frame F at height z, as 3 x N points in T."""
    X = _as_matrix(X_TF)
    p = np.column_stack([np.asarray(points_F, float)[:, :2], np.full(len(points_F), 0.0)])
    p_T = p @ X[:3, :3].T + X[:3, 3]
    p_T[:, 2] = z
    return p_T.T


def draw_edge_model(meshcat: Meshcat, model, z: float = 0.0, X_TF=None, path: str = EDGES_PATH) -> None:
    """Draw every segment of an :class:`~drakegrasp.geometry.edges.EdgeModel`, concave ones in red."""
    from drakegrasp.geometry.edges import CONCAVE

    meshcat.Delete(path)
    for i, segment in enumerate(model.segments):
        if len(segment.contacts) < 2:
            continue
        rgba = CONCAVE_RGBA if segment.kind == CONCAVE else NON_CONCAVE_RGBA
        meshcat.SetLine(f"{path}/segment{i:04d}", _to_T(segment.contacts, z + DRAW_LIFT, X_TF),
                        LINE_WIDTH, rgba)


def draw_grasp(meshcat: Meshcat, grasp, finger_radius: float, z: float = 0.0, X_TF=None,
               path: str = GRASP_PATH) -> None:
    """Draw a :class:`~drakegrasp.planning.Grasp`: polygon through the grasp points, contacts and fingertip discs."""
    meshcat.Delete(path)
    if grasp is None:
        return
    g = np.array([f.grasp_point for f in grasp.fingers])
    c = np.array([f.contact for f in grasp.fingers])
    height = z + DRAW_LIFT
    polygon = _to_T(np.vstack([g, g[:1]]), height, X_TF)
    meshcat.SetLine(f"{path}/polygon", polygon, LINE_WIDTH, POLYGON_RGBA)
    disc = Cylinder(finger_radius, DISC_THICKNESS_FRACTION * finger_radius)
    marker = Sphere(CONTACT_MARKER_FRACTION * finger_radius)
    for i, (g_T, c_T) in enumerate(zip(_to_T(g, height, X_TF).T, _to_T(c, height, X_TF).T)):
        meshcat.SetObject(f"{path}/fingertip{i}", disc, FINGERTIP_RGBA)
        meshcat.SetTransform(f"{path}/fingertip{i}", RigidTransform(g_T))
        meshcat.SetObject(f"{path}/contact{i}", marker, CONTACT_RGBA)
        meshcat.SetTransform(f"{path}/contact{i}", RigidTransform(c_T))


def look_at_part(meshcat: Meshcat, cell, X_TH=None) -> None:
    """Point Meshcat's camera at the part (and, with the palm pose ``X_TH``, the fingers below the
    palm), away from the arm's pedestal; hide Meshcat's grid and axes
    (:func:`drakegrasp.sim.recording.frame_cell`, which every recording of the cell uses too)."""
    from drakegrasp.sim.recording import frame_cell

    frame_cell(meshcat, cell, X_TH)


def publish_default_state(station) -> None:
    """Draw a station's cell in its default state (the first image's posture) in its Meshcat."""
    context = station.CreateDefaultContext()
    station.hold_defaults(context)
    station.ForcedPublish(context)


def write_static_html(meshcat: Meshcat, filename: str | Path) -> Path:
    """Write Meshcat's current scene as one self-contained HTML file."""
    path = Path(filename)
    path.write_text(meshcat.StaticHtml())
    return path


def show_scenario(scenario, html: Optional[str | Path] = None, meshcat: Optional[Meshcat] = None,
                  source: str = "camera", plan=None):
    """Draw a scenario's cell with a plan (through the camera by default, or ``source="outline"``).

    Returns (meshcat, CameraPlan). With ``html`` the drawing is also written
    as one static HTML file; without, it stays live on Meshcat's port.
    """
    from drakegrasp.cell.camera import view_of
    from drakegrasp.cell.camera_planning import plan_through_camera
    from drakegrasp.cell.station import make_station

    if source not in ("camera", "outline"):
        raise ValueError(f"source must be 'camera' or 'outline', got {source!r}")
    meshcat = meshcat or start_meshcat()
    station = make_station(scenario, meshcat=meshcat)
    publish_default_state(station)
    plan = plan or plan_through_camera(scenario, view=view_of(station))
    z = station.cell.part_height
    if source == "camera":
        model, X_TF, result = plan.camera_model, plan.X_T_camera_model, plan.camera
    else:
        model, X_TF, result = plan.outline_model, plan.view.X_TP, plan.outline
    if model is not None:
        draw_edge_model(meshcat, model, z=z, X_TF=X_TF)
    radius = result.params.get("finger_radius", station.cell.finger_radius)
    draw_grasp(meshcat, result.best, radius, z=z)  # the result is already in T
    look_at_part(meshcat, station.cell)
    if html is not None:
        write_static_html(meshcat, html)
    return meshcat, plan
