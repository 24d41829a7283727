"""Plan through the palm camera, and compare with the plan from the part's own outline.

The palm camera looks straight down with +X_C = +X_T and +Y_C = -Y_T. Its
image turned upside down (rows reversed) therefore has pixel axes along +x
and +y of T, so the vision stage's camera-plane coordinates of that image
are table coordinates shifted by the camera's position: the plan found on it
needs only a translation to be a plan in T. The plane is the part's top
(exact for a solid part; for a stepped sheet part, edges on lower levels
come out up to (z_top - z_edge) / H of their distance from the optical axis
too far in, H the camera height).

The reference plan is the part's analytic outline, planned in P and moved to
T with the part's true pose X_TP. :func:`compare_plans` reports how far the
two agree (the goal: same segments, n_potential and best-grasp metrics within a
few percent, contacts within about one pixel's footprint).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from drakegrasp.scene.camera import FirstView, first_view


@dataclass(frozen=True)
class CameraPlan:
    """A plan through the camera and the plan from the outline, both in T, with their comparison."""

    view: FirstView
    camera: object  # PlanResult, frame "T"
    outline: object  # PlanResult, frame "T"
    comparison: dict
    camera_model: object = None  # EdgeModel, T shifted by -p_TC (see X_T_camera_model)
    outline_model: object = None  # EdgeModel in P (see view.X_TP)

    @property
    def X_T_camera_model(self) -> np.ndarray:
        """Pose (4 x 4) in T of the camera edge model's frame: a translation by the camera's x, y."""
        X = np.eye(4)
        X[:2, 3] = self.view.image.X_TC[:2, 3]
        return X

    def to_dict(self) -> dict:
        return {"scene": self.view.to_dict(), "camera": self.camera.to_dict(), "outline": self.outline.to_dict(),
                "comparison": self.comparison}


def planner_params_for(view: FirstView, base=None, finger_radius: Optional[float] = None,
                       path_displacement: Optional[float] = None, spacing: Optional[float] = None,
                       n_fingers: Optional[int] = None):
    """Planner parameters (and the edge point spacing) of the scenario's part: its own settings,
    the scenario's fingertip radius for a real part (an example keeps its own R_f), lengths
    scaled with the part; any length given here (m) or finger count wins."""
    from drakegrasp import parts
    from drakegrasp.config import PlannerParams
    from drakegrasp.examples import get_example

    example = get_example(view.part, view.scale)
    radius = view.finger_radius * view.scale if view.part in parts.PARTS else example.finger_radius
    base = base or PlannerParams()
    pick = lambda given, default: default if given is None else given
    params = replace(base, finger_radius=pick(finger_radius, radius),
                     path_displacement=pick(path_displacement, example.path_displacement),
                     n_fingers=pick(n_fingers, example.n_fingers))
    return params, pick(spacing, example.spacing)


def _moved(result, R: np.ndarray, t: np.ndarray, frame: str):
    """A PlanResult with its best grasp's points and normals moved by p -> R p + t (2D)."""
    if result.best is None:
        return replace(result, frame=frame)
    fingers = tuple(replace(f, contact=tuple(map(float, R @ f.contact + t)),
                            grasp_point=tuple(map(float, R @ f.grasp_point + t)),
                            normal=tuple(map(float, R @ f.normal))) for f in result.best.fingers)
    return replace(result, frame=frame, best=replace(result.best, fingers=fingers))


def plan_camera_image(view: FirstView, planner_params, spacing: float, vision_params=None, planner: str = "fast"):
    """Plan on the view's grey image: the result in T, and the edge model (see :class:`CameraPlan`)."""
    from drakegrasp.planning import plan
    from drakegrasp.vision import ImageScale, VisionParams, edge_model_from_image

    image = view.image
    fx, fy, cx, cy, distance = image.plane_scale(view.part_height)
    height = image.gray.shape[0]
    scale = ImageScale.from_intrinsics(fx, fy, cx, height - 1 - cy, camera_height=distance)
    vparams = replace(vision_params or VisionParams(), spacing=spacing)
    model = edge_model_from_image(np.ascontiguousarray(image.gray[::-1]), scale, vparams, frame="T")
    result = plan(model, planner_params, planner=planner)
    return _moved(result, np.eye(2), image.X_TC[:2, 3].copy(), "T"), model


def plan_outline(view: FirstView, planner_params, spacing: float, planner: str = "fast"):
    """Plan on the part's analytic outline: the result moved to T with X_TP, and the edge model in P."""
    from drakegrasp.edges import edge_model_from_shape
    from drakegrasp.examples import get_example
    from drakegrasp.planning import plan

    shape = get_example(view.part, view.scale).shape
    model = edge_model_from_shape(shape, spacing)
    result = plan(model, planner_params, planner=planner)
    return _moved(result, view.X_TP[:2, :2].copy(), view.X_TP[:2, 3].copy(), "T"), model


def compare_plans(camera, outline, pixel_footprint: float) -> dict:
    """How a plan through the camera agrees with the plan from the outline (both in T)."""
    out = {"pixel_footprint": pixel_footprint,
           "segments": {"camera": {k: camera.edge_summary.get(k) for k in ("n_concave_segments",
                                                                            "n_non_concave_segments")},
                        "outline": {k: outline.edge_summary.get(k) for k in ("n_concave_segments",
                                                                              "n_non_concave_segments")}},
           "segments_used": {"camera": camera.segments_used, "outline": outline.segments_used},
           "n_potential_ratio": camera.n_potential / outline.n_potential if outline.n_potential else None,
           "n_immobilizing": {"camera": camera.n_immobilizing, "outline": outline.n_immobilizing}}
    if camera.best is None or outline.best is None:
        out["best"] = None
        return out
    out["best"] = {name: {"camera": getattr(camera.best, name), "outline": getattr(outline.best, name),
                          "relative_difference": getattr(camera.best, name) / getattr(outline.best, name) - 1.0}
                   for name in ("lambda_mean", "area")}
    c_cam = np.array([f.contact for f in camera.best.fingers])
    c_out = np.array([f.contact for f in outline.best.fingers])
    # Contacts matched to the nearest outline contact: the two planners may list fingers in other orders.
    distance = np.linalg.norm(c_cam[:, None, :] - c_out[None, :, :], axis=2).min(axis=1)
    out["contact_distance"] = {"max": float(distance.max()), "max_pixels": float(distance.max() / pixel_footprint)}
    return out


def plan_through_camera(scenario, planner_params=None, vision_params=None, planner: str = "fast",
                        view: Optional[FirstView] = None, **overrides) -> CameraPlan:
    """Render the scenario's first palm image, plan on it and on the outline, and compare (all in T).

    ``overrides`` (finger_radius, path_displacement, spacing in m; n_fingers) replace the
    part's own settings, see :func:`planner_params_for`.
    """
    view = view or first_view(scenario)
    params, spacing = planner_params_for(view, planner_params, **overrides)
    camera, camera_model = plan_camera_image(view, params, spacing, vision_params, planner)
    outline, outline_model = plan_outline(view, params, spacing, planner)
    comparison = compare_plans(camera, outline, view.image.pixel_footprint(view.part_height))
    return CameraPlan(view, camera, outline, comparison, camera_model, outline_model)
