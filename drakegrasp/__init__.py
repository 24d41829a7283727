"""drakegrasp: optimal immobilizing grasps of 2.5D parts from a top-down image, verified in Drake.

Pipeline: image or analytic shape -> vision (EdgeModel) -> planning (PlanResult)
-> execution -> verification. The core (``vision``, ``planning``, ``shapes``,
``examples``, ``config``) never imports pydrake; the Drake layer builds on it.

Frames (Drake's monogram notation: ``X_TC`` is the pose of C in T, ``p_TG`` a
point G measured in T):

- T: table frame, origin on the table top, z up.
- C: camera frame, x right and y down in the image, z along the optical axis.
  Image input is expressed in C at the table plane:
  p = ((u - cx) * pixel_size, (v - cy) * pixel_size).
- H: palm (hand) frame.
- P: part frame (analytic shapes and built-in examples are given in P).
- F_i: fingertip i.
- W: world.

Units are SI throughout: metres, radians, seconds, newtons.
"""

__version__ = "0.1.0"

#: The public functions and types, each loaded from its module on first use (``import drakegrasp``
#: stays light and imports no Drake): see :mod:`drakegrasp.api`.
_PUBLIC = {"plan": "drakegrasp.api", "verify": "drakegrasp.api", "plan_scene": "drakegrasp.api",
           "execute": "drakegrasp.api", "run_suite": "drakegrasp.api",
           "load_scenario": "drakegrasp.cell.scenario_loading", "Scenario": "drakegrasp.cell.scenario",
           "make_station": "drakegrasp.cell.station",
           "PlannerParams": "drakegrasp.config"}
__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str):
    if name in _PUBLIC:
        import importlib

        return getattr(importlib.import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'drakegrasp' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
