"""Synthetic top-down images of analytic shapes (to test vision against the analytic path).

The camera looks straight down at the part: the camera frame C has x along the
part's x and y along the part's -y (a rotation of pi about x), so an image
rendered here is what the palm camera would see, without mirroring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drakegrasp.errors import InvalidParameterError
from drakegrasp.geometry.shapes import Shape
from drakegrasp.vision.camera import ImageScale

#: Supersampling factor per axis of the anti-aliased rendering.
SUPERSAMPLE = 4
#: Fixed-point bits for sub-pixel polygon vertices in OpenCV's fillPoly.
FILL_SHIFT_BITS = 8
#: Grey level of the part and of the table in rendered images.
PART_GREY, TABLE_GREY = 200, 10


@dataclass(frozen=True)
class RenderedImage:
    """A grey image, its pixel-to-table mapping, and p_C = R_CP p_P + p_CP (metres)."""

    image: np.ndarray
    scale: ImageScale
    R_CP: np.ndarray
    p_CP: np.ndarray

    def to_camera(self, p_P: np.ndarray) -> np.ndarray:
        return np.asarray(p_P, float) @ self.R_CP.T + self.p_CP


def render_shape(shape: Shape, pixel_size: float, margin: float | None = None,
                 noise_grey: float = 0.0, seed: int = 0) -> RenderedImage:
    """Render ``shape`` light on a dark table, anti-aliased, centred in the image."""
    import cv2

    if not pixel_size > 0:
        raise InvalidParameterError(f"pixel size must be positive, got {pixel_size!r}")
    xmin, ymin, xmax, ymax = shape.bounds()
    margin = 0.15 * max(xmax - xmin, ymax - ymin) if margin is None else margin
    width = int(math.ceil((xmax - xmin + 2 * margin) / pixel_size))
    height = int(math.ceil((ymax - ymin + 2 * margin) / pixel_size))
    R_CP = np.array([[1.0, 0.0], [0.0, -1.0]])
    p_CP = np.array([-(xmin + xmax) / 2, (ymin + ymax) / 2])
    scale = ImageScale.from_pixel_size(pixel_size)
    k = SUPERSAMPLE
    big = np.zeros((height * k, width * k), np.uint8)
    polygon = shape.polygon()

    def fixed(ring) -> np.ndarray:
        uv = scale.to_pixels(np.asarray(ring.coords)[:-1] @ R_CP.T + p_CP, (height, width))
        uv_big = (uv + 0.5) * k - 0.5
        return np.rint(uv_big * (1 << FILL_SHIFT_BITS)).astype(np.int32).reshape(-1, 1, 2)

    cv2.fillPoly(big, [fixed(polygon.exterior)], 255, lineType=cv2.LINE_8, shift=FILL_SHIFT_BITS)
    for ring in polygon.interiors:
        cv2.fillPoly(big, [fixed(ring)], 0, lineType=cv2.LINE_8, shift=FILL_SHIFT_BITS)
    coverage = cv2.resize(big, (width, height), interpolation=cv2.INTER_AREA).astype(float) / 255.0
    grey = TABLE_GREY + (PART_GREY - TABLE_GREY) * coverage
    if noise_grey > 0:
        grey = grey + np.random.default_rng(seed).normal(0.0, noise_grey, grey.shape)
    return RenderedImage(np.clip(np.rint(grey), 0, 255).astype(np.uint8), scale, R_CP, p_CP)
