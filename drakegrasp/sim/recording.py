"""Where a Meshcat view of the cell or of a planar check opens: framed on the hand and the part.

Meshcat's own default camera looks at the world origin from about 3 m away, so a recording of
the cell opens on a side view of the pedestal and the table in which the part (a few cm) and the
fingers cannot be seen. Every view this package makes sets the camera itself:

- :func:`frame_cell`: the part on the table and, once a palm pose is known, the fingers between
  the palm's underside and the part, seen from the side away from the arm's pedestal (with a
  palm pose low enough to look under the palm; without, steeper, onto the part's top face)
  (``execute``, ``verify --depth full``, a suite's full runs, ``show``). The camera is set on the Meshcat itself (``SetCameraPose``), so
  ``Meshcat.StaticHtml()`` holds it (a ``set_target`` command and the camera's ``position``).
- :func:`frame_planar_check`: a planar check's recording, framed on the grasp.

What the cell's drawing holds besides the models: Drake's contact visualizer draws each contact's
force as a red arrow (and its moment in blue) under ``/drake/contact_forces``, one metre per
``CONTACT_FORCE_NEWTONS_PER_METRE`` newtons: a grasp force of 5 N is an arrow 0.5 m long, twice
the part, and the recording showed it as a long red line across the scene. :func:`frame_cell`
hides that folder from the recording's first frame (``SHOW_CONTACT_FORCES`` keeps it): the
recording's own track sets it, so the Meshcat controls list the folder by that name but their
checkbox does not bring the arrows back while the recording plays. It also hides Meshcat's grid
and world axes (``HIDDEN_HELPERS``). Frames and units: the world frame W is the table frame T; metres.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

#: Meshcat's default camera: its vertical field of view (rad, three.js PerspectiveCamera ``fov``).
MESHCAT_FIELD_OF_VIEW = math.radians(75.0)
#: The framed box fills this fraction of the view's height (1: touching its top and bottom).
VIEW_FILL = 0.7
#: The camera's elevation (rad) above the table with a palm pose: low, so that it looks under the
#: palm (0.40 x 0.30 m, about 45 mm above the part when probing) at the fingers.
VIEW_ELEVATION_UNDER_PALM = math.radians(8.0)
#: The camera's elevation (rad) without a palm pose (the hand parked high, for the first image):
#: steep enough to see a plan drawn on the part's top face.
VIEW_ELEVATION_OVER_PART = math.radians(35.0)
#: The camera's azimuth (rad) from the line from the arm's mount to the part (0: straight away
#: from the pedestal, so the arm is behind the hand), turned so the fingers do not hide each other.
VIEW_AZIMUTH_OFFSET = math.radians(30.0)
#: Margin (m) around the part's outline in the framed box (the fingertips stand just outside it).
PART_MARGIN = 0.01
#: Height (m) above the palm's underside that the framed box keeps, so that the palm's edge shows.
PALM_MARGIN = 0.01
#: Meshcat path of Drake's contact visualizer (ContactVisualizerParams.prefix under /drake).
CONTACT_FORCES_PATH = "/drake/contact_forces"
#: The contact visualizer's default scale (N per metre of arrow), as Drake draws it.
CONTACT_FORCE_NEWTONS_PER_METRE = 10.0
#: Whether a framed recording shows the contact force arrows (see the module docstring).
SHOW_CONTACT_FORCES = False
#: Meshcat's own helpers, hidden in a framed view: the grid lies in the world's z = 0, which is
#: the table's top, and shows through it; the world axes (x red, y green, z blue) stand at the
#: table's centre, under the part, and would be one more unexplained red line.
HIDDEN_HELPERS = ("/Grid", "/Axes")

#: The planar check's recording: at this multiple of the grasp's extent (the grasp points'
#: largest distance from their centre plus the finger radius) from the grasp's centre, this
#: elevation (rad) above the plane, from -y.
PLANAR_VIEW_DISTANCE_FACTOR = 3.0
PLANAR_VIEW_ELEVATION = 0.9
#: Colour (RGBA) of the fingertips in the planar recording (the part has the visualizer's default).
PLANAR_FINGERTIP_RGBA = [1.0, 0.55, 0.1, 1.0]


def part_bounds_T(cell) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) of the part's outline on the table (frame T, m)."""
    from drakegrasp.catalog import get_example

    shape = get_example(cell.scenario.part).shape
    corners = np.array(shape.polygon(1e-3).exterior.coords)
    X_TP = cell.X_TP.GetAsMatrix4() if hasattr(cell.X_TP, "GetAsMatrix4") else np.asarray(cell.X_TP, float)
    p_T = corners @ X_TP[:2, :2].T + X_TP[:2, 3]
    return float(p_T[:, 0].min()), float(p_T[:, 1].min()), float(p_T[:, 0].max()), float(p_T[:, 1].max())


def cell_view(cell, X_TH: Optional[np.ndarray] = None) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) in T that frame the part and, with the palm pose ``X_TH``
    (4 x 4), the fingers below the palm: the box over the part's outline (``PART_MARGIN``
    around it) from the table up to the part's top or to the palm's underside, seen from
    ``VIEW_ELEVATION_UNDER_PALM`` (with ``X_TH``; else ``VIEW_ELEVATION_OVER_PART``) and
    ``VIEW_AZIMUTH_OFFSET`` at the distance where it fills ``VIEW_FILL`` of the view."""
    from drakegrasp.hardware.hand import PALM_SIZE
    from drakegrasp.hardware.table import ARM_MOUNT_XYZ

    x0, y0, x1, y1 = part_bounds_T(cell)
    top = cell.part_height
    if X_TH is not None:
        top = max(top, float(np.asarray(X_TH, float)[2, 3]) - PALM_SIZE[2] + PALM_MARGIN)
    lo = np.array([x0 - PART_MARGIN, y0 - PART_MARGIN, 0.0])
    hi = np.array([x1 + PART_MARGIN, y1 + PART_MARGIN, top])
    target = 0.5 * (lo + hi)
    radius = 0.5 * float(np.linalg.norm(hi - lo))
    distance = radius / (VIEW_FILL * math.tan(0.5 * MESHCAT_FIELD_OF_VIEW))
    away = target[:2] - np.asarray(ARM_MOUNT_XYZ[:2], float)
    azimuth = math.atan2(away[1], away[0]) + VIEW_AZIMUTH_OFFSET
    e = VIEW_ELEVATION_OVER_PART if X_TH is None else VIEW_ELEVATION_UNDER_PALM
    direction = np.array([math.cos(e) * math.cos(azimuth), math.cos(e) * math.sin(azimuth), math.sin(e)])
    return target + distance * direction, target


def frame_cell(meshcat, cell, X_TH: Optional[np.ndarray] = None, recording: bool = False) -> None:
    """Set ``meshcat``'s camera on the part and the hand (:func:`cell_view`). With
    ``recording`` (called after ``meshcat.StartRecording()``), also hide the contact force
    arrows from the recording's first frame on, unless ``SHOW_CONTACT_FORCES``: the contact
    visualizer deletes its folder, and what was set on it, when the simulation starts, so the
    recording is what keeps the setting."""
    eye, target = cell_view(cell, X_TH)
    meshcat.SetCameraPose(eye, target)
    for path in HIDDEN_HELPERS:
        meshcat.SetProperty(path, "visible", False)
    if recording and not SHOW_CONTACT_FORCES:
        meshcat.get_mutable_recording().SetProperty(0, CONTACT_FORCES_PATH, "visible", False)


def frame_planar_check(meshcat, body, geometry, finger_radius: float) -> None:
    """Point a planar check's recording at the grasp, colour the fingertips, hide the grid and axes."""
    from drakegrasp.sim.planar_check import RECORDING_VISUALIZER

    g = np.asarray(geometry.grasp_points, float)
    centre = g.mean(axis=0)
    extent = float(np.max(np.linalg.norm(g - centre, axis=1))) + finger_radius
    target = np.array([centre[0], centre[1], 0.5 * (body.z_range[0] + body.z_range[1])])
    d = PLANAR_VIEW_DISTANCE_FACTOR * extent
    e = PLANAR_VIEW_ELEVATION
    meshcat.SetCameraPose(target + d * np.array([0.0, -np.cos(e), np.sin(e)]), target)
    for i in range(len(g)):  # the visualizer's path of fingertip i: prefix/instance/body/instance/geometry
        meshcat.SetProperty(f"{RECORDING_VISUALIZER.prefix}/fingertips/finger{i}_tip/fingertips/finger{i}_tip",
                            "color", PLANAR_FINGERTIP_RGBA)
    for path in HIDDEN_HELPERS:
        meshcat.SetProperty(path, "visible", False)
