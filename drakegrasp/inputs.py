"""What the front ends plan on: an image file or a built-in example, with its settings.

``load_planning_input`` turns the user's choices (the CLI's flags, or the same
keywords from Python) into an EdgeModel plus the planner and vision parameters,
applying an example's own defaults where the user gave none.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Optional

from drakegrasp.config import PlannerParams, VisionParams
from drakegrasp.geometry.edges import EdgeModel, edge_model_from_shape
from drakegrasp.errors import InvalidParameterError
from drakegrasp.catalog import Example, get_example


@dataclass(frozen=True)
class PlanningInput:
    model: EdgeModel
    planner_params: PlannerParams
    vision_params: Optional[VisionParams]
    example: Optional[Example]
    seconds: float


def _choose(value, default):
    return default if value is None else value


def load_planning_input(image: Optional[str] = None, example: Optional[str] = None, *,
                        pixel_size: Optional[float] = None, intrinsics: Optional[tuple] = None,
                        camera_height: Optional[float] = None, depth: bool = False,
                        finger_radius: Optional[float] = None, spacing: Optional[float] = None,
                        path_displacement: Optional[float] = None, n_fingers: Optional[int] = None,
                        weights: Optional[tuple] = None, scale: Optional[float] = None,
                        segment_mode: Optional[str] = None, threshold_level: Optional[float] = None,
                        planner_params: Optional[PlannerParams] = None,
                        vision_params: Optional[VisionParams] = None) -> PlanningInput:
    """Build the edge model and parameters for one planning run (lengths in metres)."""
    t0 = time.perf_counter()
    if (image is None) == (example is None):
        raise InvalidParameterError("give exactly one of an image file or an example name")
    for name, value in (("--pixel-size", pixel_size), ("--finger-radius", finger_radius),
                        ("--spacing", spacing), ("--delta-g", path_displacement), ("--scale", scale),
                        ("--camera-height", camera_height)):
        if value is not None and not value > 0:
            raise InvalidParameterError(f"{name} must be a positive length, got {value!r}")
    base = planner_params or PlannerParams()
    ex = None
    if example is not None:
        if pixel_size is not None or intrinsics is not None or depth:
            raise InvalidParameterError("--pixel-size, --intrinsics and --depth apply to image input only")
        ex = get_example(example, scale=_choose(scale, 1.0))
        default_s, default_r, default_dg, default_n = ex.spacing, ex.finger_radius, ex.path_displacement, ex.n_fingers
    else:
        if scale is not None:
            raise InvalidParameterError("--scale applies to --example (and --scene) input only")
        default_s = (vision_params or VisionParams()).spacing
        default_r, default_dg, default_n = base.finger_radius, base.path_displacement, base.n_fingers
    s = _choose(spacing, default_s)
    params = replace(base, finger_radius=_choose(finger_radius, default_r),
                     path_displacement=_choose(path_displacement, default_dg),
                     n_fingers=_choose(n_fingers, default_n),
                     weights=tuple(_choose(weights, base.weights)),
                     segment_mode=_choose(segment_mode, base.segment_mode))
    if ex is not None:
        return PlanningInput(edge_model_from_shape(ex.shape, s), params, None, ex, time.perf_counter() - t0)
    from drakegrasp.vision import edge_model_from_image
    from drakegrasp.vision.camera import ImageScale

    vparams = replace(vision_params or VisionParams(), spacing=s,
                      threshold_level=_choose(threshold_level, (vision_params or VisionParams()).threshold_level))
    if intrinsics is not None:
        if camera_height is None:
            raise InvalidParameterError("--intrinsics needs --camera-height (metres above the table)")
        img_scale = ImageScale.from_intrinsics(*intrinsics, camera_height=camera_height)
    elif pixel_size is not None:
        img_scale = ImageScale.from_pixel_size(pixel_size)
    else:
        raise InvalidParameterError("image input needs --pixel-size M or --intrinsics FX FY CX CY --camera-height Z")
    model = edge_model_from_image(image, img_scale, vparams, depth=depth,
                                  table_depth=camera_height if depth else None)
    return PlanningInput(model, params, vparams, None, time.perf_counter() - t0)
