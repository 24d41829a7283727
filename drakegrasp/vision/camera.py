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


#: Half size (pixels) of the neighbourhood searched for the nearest surface next to an edge point.
NEAREST_SURFACE_WINDOW = 1


def nearest_depth(depth: np.ndarray, uv: np.ndarray, window: int = NEAREST_SURFACE_WINDOW) -> np.ndarray:
    """The smallest depth (m) in the (2 window + 1)^2 pixels around each point uv (N x 2, pixel
    coordinates, rounded to the nearest pixel); NaN where none has a finite depth.

    At a border of the part's mask the nearest surface is the part's edge: the top edge where
    the wall beyond it is hidden, the foot of a wall the camera sees (a vertical wall's foot
    lies under its top edge), or a lower level's edge.
    """
    uv = np.atleast_2d(np.asarray(uv, float))
    z = np.where(np.isfinite(depth), depth, np.inf).astype(float)
    h, w = z.shape
    cols, rows = np.rint(uv[:, 0]).astype(int), np.rint(uv[:, 1]).astype(int)
    nearest = np.full(len(uv), np.inf)
    for dr in range(-window, window + 1):
        for dc in range(-window, window + 1):
            nearest = np.minimum(nearest, z[np.clip(rows + dr, 0, h - 1), np.clip(cols + dc, 0, w - 1)])
    nearest[~np.isfinite(nearest)] = np.nan
    return nearest


#: Pixels inside the part, along the border's normal, where the depth of the border's own
#: surface is read: the first pixel clear of the border. There the depth is that of the level
#: whose top edge the border is; where the camera sees a lit wall that faces the optical axis,
#: the border is the wall's foot and the depth read is near the surface below it, which is
#: where the edge's x, y are seen from. Measured (seed 1): at 1 px part3's n_potential is
#: 0.961 of the outline's (0.950 at 2 px, which reads half-way up such walls), and square-1
#: in a pose with a lit 5 mm wall near the camera keeps its contacts within 0.25 px of the
#: true outline (2.2 px at 2 px).
EDGE_DEPTH_OFFSET_PX = 1.0
#: Traced border points in the running median of the depth factor along a border.
EDGE_DEPTH_MEDIAN_POINTS = 9
#: Standard deviation (traced border points) of the Gaussian that then spreads each step of
#: the factor along the border. A sharp step moves the border by a fraction of a pixel over
#: one point, a kink sharp enough to split a bay where two levels meet in it (part2), or
#: where a lit wall begins (part3); spread over a few points the curvature it adds stays
#: below the concave threshold. Measured (seed 1): no bay split of any part or example at 8;
#: at 4 one of part3's bays splits. Where part3's bays begin is sensitive to it: n_potential
#: 1.001, 0.961, 1.013, 0.945 of the outline's at 4, 8, 12, 16.
EDGE_DEPTH_SMOOTHING_POINTS = 8.0


def edge_surface_ratio(depth: np.ndarray, plane_distance: float, offset_px: float = EDGE_DEPTH_OFFSET_PX):
    """(uv, outward) -> depth of the surface a traced border point belongs to, over
    ``plane_distance``: the factor that moves a point mapped onto the plane at that distance
    (see :meth:`ImageScale.to_table`, a camera looking straight down) to where the edge is in
    x and y. ``outward`` are the border's normals in pixel coordinates, pointing away from the
    part; the depth is read ``offset_px`` inside.

    This places each edge of a stepped part at the height of its own level (the walls between
    levels are dark from above, so the border is the lit top edge of a level). Where the camera
    sees a wall lit enough to pass the threshold (a tall part's walls that face the optical
    axis), the border is that wall's foot, and the depth read just inside is near the foot's,
    which moves the point out to the wall (see ``EDGE_DEPTH_OFFSET_PX``). Points without a
    depth keep factor 1.
    """
    from drakegrasp.vision.filters import gaussian_filter1d

    if not (math.isfinite(plane_distance) and plane_distance > 0):
        raise InvalidParameterError(f"plane distance must be positive, got {plane_distance!r}")
    z = np.where(np.isfinite(depth), depth, np.nan).astype(float)
    h, w = z.shape

    def ratio(uv: np.ndarray, outward: np.ndarray) -> np.ndarray:
        inside = np.atleast_2d(uv) - offset_px * np.atleast_2d(outward)
        cols = np.clip(np.rint(inside[:, 0]).astype(int), 0, w - 1)
        rows = np.clip(np.rint(inside[:, 1]).astype(int), 0, h - 1)
        edge = np.where(np.isfinite(z[rows, cols]), z[rows, cols] / plane_distance, 1.0)
        # a closed border: a running median keeps the steps between levels and drops the
        # single samples that land on a wall or on the table; a Gaussian then spreads each
        # step over a few points
        steps = running_median(edge, EDGE_DEPTH_MEDIAN_POINTS)
        return gaussian_filter1d(steps, EDGE_DEPTH_SMOOTHING_POINTS, mode="wrap")

    return ratio


def running_median(values: np.ndarray, size: int) -> np.ndarray:
    """scipy.ndimage.median_filter(values, size, mode="wrap") of a closed sequence (numpy only):
    at each sample, the element of rank size // 2 of the ``size`` samples from size // 2
    before it on."""
    n = len(values)
    if n == 0:
        return np.asarray(values, float).copy()
    window = np.mod(np.arange(n)[:, None] + (np.arange(size) - size // 2)[None, :], n)
    return np.partition(np.asarray(values, float)[window], size // 2, axis=1)[:, size // 2]
