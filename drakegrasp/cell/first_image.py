"""Where the part lies and where the palm camera looks from for the first image (numbers only).

The part's pose is the scenario's, or drawn from its seed near the camera;
the first image's camera height is the scenario's, or 1.3 m for the real parts
(the paper's palm starts about 1.3 m above the table), or low enough that a
smaller shape fills the image, never so low that the retracted fingertips
come near the part's top.
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.errors import InvalidParameterError

#: Camera height above the table (m) for the real parts.
REAL_PART_CAMERA_HEIGHT = 1.3
#: For other shapes the camera comes down until the part's bounding-box
#: diagonal spans this fraction of the image height.
IMAGE_FILL_FRACTION = 0.5
#: An automatic camera height keeps the whole part inside this central
#: fraction of the image (in x and in y).
IMAGE_CONTAIN_FRACTION = 0.9
#: Clearance (m) kept between the retracted fingertips and the part's top.
CAMERA_CLEARANCE = 0.01


def part_pose(pose, seed: int, camera_xy, diagonal: float, center_P=(0.0, 0.0),
              xy_fraction: float = 0.15, yaw_range: float = math.pi) -> tuple[float, float, float]:
    """(x, y, yaw) of P in T: ``pose`` (an object with x, y, yaw) when given, else drawn from ``seed``.

    ``diagonal`` (m) is the part's bounding-box diagonal and ``center_P`` (m)
    the middle of its bounding box in P. A drawn pose puts that middle within
    ``xy_fraction * diagonal`` of ``camera_xy`` in x and y, with a yaw within
    ``yaw_range`` (rad) either way.
    """
    if pose is not None:
        return float(pose.x), float(pose.y), float(pose.yaw)
    rng = np.random.default_rng(seed)
    half = xy_fraction * diagonal
    dx, dy = rng.uniform(-half, half, size=2)
    yaw = float(rng.uniform(-yaw_range, yaw_range))
    c, s = math.cos(yaw), math.sin(yaw)
    cx, cy = center_P
    return (camera_xy[0] + float(dx) - (c * cx - s * cy), camera_xy[1] + float(dy) - (s * cx + c * cy), yaw)


def first_image_height(camera_height, camera_xy, fov_y: float, aspect: float, diagonal: float,
                       part_height: float, fingertip_depth: float, is_real_part: bool, corners_T=None,
                       part: str = "the part") -> float:
    """Camera height above the table (m) for the first image.

    ``camera_height`` (m, or None for automatic), ``fov_y`` (rad) the vertical
    field of view and ``aspect`` the image's width over its height. The camera
    never comes closer than ``fingertip_depth`` (how far the retracted
    fingertips hang below the camera) plus ``CAMERA_CLEARANCE`` above the
    part's top. An automatic height also keeps every point of ``corners_T``
    (N x 2, m: the posed part's outline) inside the central
    ``IMAGE_CONTAIN_FRACTION`` of the image at the part's top.
    """
    lowest = part_height + fingertip_depth + CAMERA_CLEARANCE
    if camera_height is not None:
        if camera_height < lowest:
            raise InvalidParameterError(f"camera_height {camera_height!r} m is below the lowest "
                                        f"safe height {lowest:.4f} m for {part!r}")
        return float(camera_height)
    tan_half = math.tan(0.5 * fov_y)
    contain = lowest
    if corners_T is not None:
        d = np.abs(np.asarray(corners_T, float) - np.asarray(camera_xy, float))
        need = max(d[:, 0].max() / aspect, d[:, 1].max()) / (IMAGE_CONTAIN_FRACTION * tan_half)
        contain = max(contain, part_height + need)
    if is_real_part:
        return max(REAL_PART_CAMERA_HEIGHT, contain)
    return max(diagonal / (IMAGE_FILL_FRACTION * 2.0 * tan_half), contain)
