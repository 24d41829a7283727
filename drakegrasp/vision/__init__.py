"""Vision: a top-down image of a light part on a dark table -> an EdgeModel (method.md section 1).

Core layer, never Drake: numpy, OpenCV and shapely (and, for the readable implementation,
scipy and scikit-image).

Two implementations give the same edge model, to the last bit on the machines this was
measured on (the tests compare them on rendered examples at many poses and pixel sizes, and
on the palm camera's images in ``tests/data/vision``):

- ``"readable"`` (:mod:`.mask`, :mod:`.edges_from_mask`): the method step by step, edge by
  edge, with scipy and scikit-image;
- ``"fast"`` (the default; :mod:`.fast_mask`, :mod:`.fast_trace`, :mod:`.fast_edges`,
  :mod:`.fast_segments`, :mod:`.filters`): the same operations on a crop around the part,
  the sub-pixel tracing's smoothing computed exactly only where an isoline passes, and every
  edge's and piece's geometry in one pass; numpy and OpenCV only (scipy's import alone costs
  a command-line process about a quarter of a second). On the palm camera's 1280 x 960
  images of the real parts it takes 12 to 15 ms warm where the readable one takes 55 to 65
  ms (``drakegrasp.benchmarks.vision``, a quiet moment of the shared 2-core machine).
"""

from __future__ import annotations

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.errors import InvalidParameterError
from drakegrasp.geometry.edges import EdgeModel
from drakegrasp.vision.camera import ImageScale
from drakegrasp.vision.edges_from_mask import edge_model_from_mask
from drakegrasp.vision.mask import coverage, depth_mask, grey_mask, load_image

#: Implementations of :func:`edge_model_from_image`, all with the same result.
VISION_IMPLEMENTATIONS = ("fast", "readable")


def edge_model_from_image(image: np.ndarray | str, scale: ImageScale, params: VisionParams | None = None,
                          depth: bool = False, table_depth: float | None = None,
                          frame: str = "C", depth_ratio=None, implementation: str = "fast") -> EdgeModel:
    """The edge model of the part in a grey image (or, with ``depth``, a depth image in metres).

    ``image`` is an array or a file path. Coordinates are in the camera frame C at
    the table plane (see :mod:`drakegrasp.vision.camera`) unless ``frame`` says
    the caller maps them elsewhere. ``depth_ratio`` (grey images; see
    :func:`drakegrasp.vision.camera.edge_surface_ratio`) places each edge point at the
    depth of the edge it shows instead of on one plane. ``implementation`` is one of
    :data:`VISION_IMPLEMENTATIONS`; "fast" runs OpenCV on one thread while it works (see
    :func:`.fast_edges.single_threaded_opencv`).
    """
    params = params or VisionParams()
    if implementation not in VISION_IMPLEMENTATIONS:
        raise InvalidParameterError(f"implementation must be one of {VISION_IMPLEMENTATIONS}, got {implementation!r}")
    if isinstance(image, str):
        image = load_image(image, depth=depth)
    if implementation == "fast":
        from drakegrasp.vision.fast_edges import edge_model_fast, single_threaded_opencv
        from drakegrasp.vision.fast_mask import depth_part_mask, grey_part_mask

        with single_threaded_opencv():
            part = depth_part_mask(image, params, table_depth) if depth else grey_part_mask(image, params)
            return edge_model_fast(part, scale, params, frame=frame, depth_ratio=None if depth else depth_ratio)
    if depth:
        return edge_model_from_mask(depth_mask(image, params, table_depth), scale, params, frame=frame)
    mask = grey_mask(image, params)
    cover = coverage(image, mask) if params.subpixel_edges else None
    return edge_model_from_mask(mask, scale, params, frame=frame, cover=cover, depth_ratio=depth_ratio)


__all__ = ["edge_model_from_image", "ImageScale", "VisionParams", "VISION_IMPLEMENTATIONS", "load_image"]
