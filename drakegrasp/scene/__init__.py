"""The Drake world: models, scenario, scene builder, palm camera and Meshcat views.

Public names load lazily, so ``import drakegrasp.scene`` stays cheap and the
model generator can use the pure-numpy modules (:mod:`.mesh`, :mod:`.puma`,
:mod:`.hand`, :mod:`.model_files`) without importing pydrake.

- :class:`Scenario` (YAML: :func:`load_scenario`), :class:`PlanarPose`,
  :class:`CameraIntrinsics`, :class:`ArmMount`
- :func:`make_scene` / :func:`add_cell` -> :class:`Scene` / :class:`Cell`
- :func:`render_palm_camera`, :func:`render_scenario`, :func:`first_view` ->
  :class:`CameraImage` (colour, depth, intrinsics, X_TC), :class:`FirstView`
- :func:`plan_through_camera` -> :class:`CameraPlan`: plans on the first
  image and on the outline, both in T, and how they agree
- :mod:`drakegrasp.scene.meshcat_view`: draw edges and grasps, static HTML
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Scenario": "scenario", "PlanarPose": "scenario", "CameraIntrinsics": "scenario", "ArmMount": "scenario",
    "load_scenario": "scenario",
    "make_scene": "cell", "add_cell": "cell", "Scene": "cell", "Cell": "cell", "resolve_part": "cell",
    "render_palm_camera": "camera", "render_scenario": "camera", "first_view": "camera",
    "CameraImage": "camera", "FirstView": "camera", "PinholeIntrinsics": "camera",
    "plan_through_camera": "camera_planning", "CameraPlan": "camera_planning",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"drakegrasp.scene.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'drakegrasp.scene' has no attribute {name!r}")
