"""The pixel-to-table mapping of a top-down camera (Drake's camera convention).

Coordinates of image input are in the camera frame C at the table plane:
x right, y down, origin at the principal point,
p_C = ((u - cx) * pixel_size_x, (v - cy) * pixel_size_y), metres.
Pixel centres are at integer (u, v); with only a pixel size given the principal
point is the image centre, cx = (width - 1) / 2, cy = (height - 1) / 2, as in
Drake's ``CameraInfo(width, height, fov_y)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from drakegrasp.errors import InvalidParameterError


@dataclass(frozen=True)
class ImageScale:
    """Metres per pixel on the table plane and the principal point (pixels)."""

    pixel_size_x: float
    pixel_size_y: float
    cx: Optional[float] = None
    cy: Optional[float] = None

    def __post_init__(self):
        for name in ("pixel_size_x", "pixel_size_y"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"pixel size must be a positive number of metres, got {value!r}")

    @staticmethod
    def from_pixel_size(pixel_size: float) -> "ImageScale":
        return ImageScale(pixel_size, pixel_size)

    @staticmethod
    def from_intrinsics(fx: float, fy: float, cx: float, cy: float, camera_height: float) -> "ImageScale":
        """Pinhole intrinsics (pixels) and the height of the camera above the table (m)."""
        for name, value in (("fx", fx), ("fy", fy), ("camera height", camera_height)):
            if not (math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"{name} must be positive, got {value!r}")
        return ImageScale(camera_height / fx, camera_height / fy, cx, cy)

    @property
    def pixel_size(self) -> float:
        """Geometric mean pixel footprint, metres."""
        return math.sqrt(self.pixel_size_x * self.pixel_size_y)

    def principal_point(self, shape: tuple[int, ...]) -> tuple[float, float]:
        height, width = shape[:2]
        cx = (width - 1) / 2 if self.cx is None else self.cx
        cy = (height - 1) / 2 if self.cy is None else self.cy
        return cx, cy

    def to_table(self, uv: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        """Pixel coordinates (u, v) -> p_C on the table plane, metres."""
        cx, cy = self.principal_point(shape)
        uv = np.asarray(uv, float)
        return np.stack([(uv[..., 0] - cx) * self.pixel_size_x, (uv[..., 1] - cy) * self.pixel_size_y], axis=-1)

    def to_pixels(self, p: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        """p_C on the table plane (m) -> pixel coordinates (u, v)."""
        cx, cy = self.principal_point(shape)
        p = np.asarray(p, float)
        return np.stack([p[..., 0] / self.pixel_size_x + cx, p[..., 1] / self.pixel_size_y + cy], axis=-1)
