"""Vision: a top-down image of a light part on a dark table -> an EdgeModel (method.md section 1).

Core layer: numpy, scipy, OpenCV, scikit-image and shapely only, never Drake.
"""

from __future__ import annotations

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.geometry.edges import EdgeModel
from drakegrasp.vision.camera import ImageScale
from drakegrasp.vision.edges_from_mask import edge_model_from_mask
from drakegrasp.vision.mask import coverage, depth_mask, grey_mask, load_image


def edge_model_from_image(image: np.ndarray | str, scale: ImageScale, params: VisionParams | None = None,
                          depth: bool = False, table_depth: float | None = None,
                          frame: str = "C", depth_ratio=None) -> EdgeModel:
    """The edge model of the part in a grey image (or, with ``depth``, a depth image in metres).

    ``image`` is an array or a file path. Coordinates are in the camera frame at
    the table plane (see :mod:`drakegrasp.vision.camera`) unless ``frame`` says
    the caller maps them elsewhere. ``depth_ratio`` (grey images; see
    :func:`drakegrasp.vision.camera.edge_surface_ratio`) places each edge point at the
    depth of the edge it shows instead of on one plane.
    """
    params = params or VisionParams()
    if isinstance(image, str):
        image = load_image(image, depth=depth)
    if depth:
        return edge_model_from_mask(depth_mask(image, params, table_depth), scale, params, frame=frame)
    mask = grey_mask(image, params)
    cover = coverage(image, mask) if params.subpixel_edges else None
    return edge_model_from_mask(mask, scale, params, frame=frame, cover=cover, depth_ratio=depth_ratio)


__all__ = ["edge_model_from_image", "ImageScale", "VisionParams", "load_image"]
