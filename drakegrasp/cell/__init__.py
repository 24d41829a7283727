"""The Drake layer's cell: scenario, station, palm camera, planning through the camera.

Public names load lazily, so ``import drakegrasp.cell`` stays cheap until one is used.

- :class:`Scenario`, :class:`PlanarPose`, :func:`load_scenario` (YAML, named
  scenarios in ``models/scenarios.yaml``)
- :func:`make_station` -> :class:`Station`, a Diagram with named ports
  (``puma.position``, ``hand.position`` in; states, palm camera images, contact
  results, body poses, query object out); ``station.cell`` is its
  :class:`CellLayout`
- :func:`render_palm_camera`, :func:`render_scenario`, :func:`first_view` ->
  :class:`CameraImage` (colour, depth, intrinsics, X_TC), :class:`FirstView`
- :func:`plan_through_camera` -> :class:`CameraPlan`: plans on the first
  image and on the outline, both in T, and how they agree
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Scenario": "scenario", "PlanarPose": "scenario", "load_scenario": "scenario_loading",
    "named_scenarios": "scenario_loading",
    "make_station": "station", "Station": "station", "CellLayout": "station", "make_parser": "station",
    "render_palm_camera": "camera", "render_scenario": "camera", "first_view": "camera",
    "CameraImage": "camera", "FirstView": "camera", "PinholeIntrinsics": "camera",
    "plan_through_camera": "camera_planning", "CameraPlan": "camera_planning",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"drakegrasp.cell.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'drakegrasp.cell' has no attribute {name!r}")
