"""The typed scenario of a cell: which part, where, which fingertips, camera and arm placement.

A :class:`Scenario` is plain data, loadable from YAML with
:func:`load_scenario` (Drake's ``yaml_load_typed``; every field has a default,
so a YAML file names only what it changes)::

    part: part2
    seed: 3            # random pose on the table (pose left out)
    camera: {width: 1280, height: 960, fov_y: 0.785398}

The dataclasses are not frozen because Drake's YAML loader assigns fields one
by one; treat them as values. Lengths in metres, angles in radians, frames in
monogram notation (T: table top, P: part, C: palm camera, M: arm mount).
"""


import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from drakegrasp.errors import InvalidParameterError

#: Camera height above the table (m) for the real parts: the paper's palm
#: starts about 1.3 m above the table.
REAL_PART_CAMERA_HEIGHT = 1.3
#: For other shapes the camera comes down until the part's bounding-box
#: diagonal spans this fraction of the image height.
IMAGE_FILL_FRACTION = 0.5
#: An automatic camera height keeps the whole part inside this central
#: fraction of the image (in x and in y).
IMAGE_CONTAIN_FRACTION = 0.9
#: Clearance (m) kept between the retracted fingertips and the part's top.
CAMERA_CLEARANCE = 0.01
#: Half range of a random part position (fraction of the part's diagonal) and
#: of its yaw (rad) when the pose is drawn from the seed.
RANDOM_XY_FRACTION = 0.15
RANDOM_YAW_RANGE = math.pi


@dataclass
class CameraIntrinsics:
    """The palm camera: image size (pixels), vertical field of view (rad), clipping range (m).

    The default field of view matches the hand's workspace from the first image's
    1.3 m, as in the paper: 18 deg covers about 550 x 410 mm of table (a 280 x
    180 mm part at any yaw), 0.42 mm per pixel. ``supersampling`` k renders k x k
    samples per pixel and averages them, as a CCD pixel integrates the light over
    its area: edges come out anti-aliased, with the sub-pixel information the
    vision stage uses.
    """

    width: int = 1280
    height: int = 960
    fov_y: float = math.radians(18.0)
    near: float = 0.005
    far: float = 5.0
    supersampling: int = 3

    def validate(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise InvalidParameterError(f"camera size must be positive, got {self.width} x {self.height}")
        if not 0 < self.fov_y < math.pi:
            raise InvalidParameterError(f"camera fov_y must be in (0, pi) rad, got {self.fov_y!r}")
        if not isinstance(self.supersampling, int) or self.supersampling < 1:
            raise InvalidParameterError(f"camera supersampling must be an integer >= 1, got {self.supersampling!r}")
        if not 0 < self.near < self.far:
            raise InvalidParameterError(f"camera clipping needs 0 < near < far, got {self.near}, {self.far}")

    @property
    def focal_length(self) -> float:
        """Focal length in pixels (square pixels)."""
        return 0.5 * self.height / math.tan(0.5 * self.fov_y)


@dataclass
class PlanarPose:
    """A pose on the table: position x, y (m) of P's origin in T and yaw (rad) about z."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0


@dataclass
class ArmMount:
    """Where the arm's mount M sits in T (m, rad), and its shoulder height above M (m).

    The default mount stands on a pedestal beside the table, 0.6 m above the
    table top, turned so that joint 1 stays well inside its limits both for
    the first image (palm camera 1.3 m above the table) and for grasps on the
    table (palm about 0.1 m above it): with the Puma's elbow (+-135 deg) and
    wrist (+-100 deg) limits a downward-looking palm cannot rise much above the
    shoulder.
    """

    x: float = -0.5
    y: float = 0.0
    z: float = 0.6
    yaw: float = -math.pi / 2
    base_height: float = 0.66


@dataclass
class Scenario:
    """One cell: part, its pose, fingertips, palm camera and arm placement.

    - ``part``: a real part (``part1``...) or any built-in example name.
    - ``pose``: the part's pose in T; ``None`` draws one from ``seed``.
    - ``scale``: every length of the part multiplied by this.
    - ``fingertip``: ``"grooved"`` or ``"plain"``; ``None`` takes the part's default
      (grooved for sheet parts and planar examples, plain for solid parts).
    - ``camera_height``: height of the camera above the table for the first
      image (m); ``None`` chooses 1.3 m for the real parts (at any scale) and
      a height that makes smaller shapes fill the image, raised to the next
      reachable height when the arm cannot reach it.
    - ``camera_xy``: position over the table (m, in T) of the first image.
    - ``time_step``: the plant's discrete time step (s).
    """

    part: str = "part1"
    pose: Optional[PlanarPose] = None
    seed: int = 0
    scale: float = 1.0
    fingertip: Optional[str] = None
    camera: CameraIntrinsics = field(default_factory=CameraIntrinsics)
    camera_height: Optional[float] = None
    camera_xy: list[float] = field(default_factory=lambda: [0.0, 0.0])
    arm: ArmMount = field(default_factory=ArmMount)
    time_step: float = 1e-3


def load_scenario(text: Optional[str] = None, filename: Optional[str] = None) -> "Scenario":
    """A :class:`Scenario` from YAML text or a YAML file."""
    from pydrake.common.yaml import yaml_load_typed

    if filename is not None:
        return yaml_load_typed(schema=Scenario, filename=filename)
    return yaml_load_typed(schema=Scenario, data=text or "{}")


def part_pose(scenario: Scenario, diagonal: float, center_P=(0.0, 0.0)) -> PlanarPose:
    """The scenario's part pose, drawn from its seed when not given.

    ``diagonal`` (m) is the part's bounding-box diagonal after scaling and
    ``center_P`` (m) the middle of its bounding box in P. A drawn pose puts
    that middle within ``RANDOM_XY_FRACTION * diagonal`` of ``camera_xy`` in x
    and y, with a yaw within ``RANDOM_YAW_RANGE``.
    """
    if scenario.pose is not None:
        return scenario.pose
    rng = np.random.default_rng(scenario.seed)
    half = RANDOM_XY_FRACTION * diagonal
    dx, dy = rng.uniform(-half, half, size=2)
    yaw = float(rng.uniform(-RANDOM_YAW_RANGE, RANDOM_YAW_RANGE))
    c, s = math.cos(yaw), math.sin(yaw)
    cx, cy = center_P
    return PlanarPose(scenario.camera_xy[0] + float(dx) - (c * cx - s * cy),
                      scenario.camera_xy[1] + float(dy) - (s * cx + c * cy), yaw)


def first_image_height(scenario: Scenario, diagonal: float, part_height: float,
                       fingertip_depth: float, is_real_part: bool, corners_T=None) -> float:
    """Camera height above the table (m) for the first image.

    The camera never comes closer than ``fingertip_depth`` (how far the
    retracted fingertips hang below the camera) plus ``CAMERA_CLEARANCE`` above
    the part's top. An automatic height also keeps every point of
    ``corners_T`` (N x 2, m: the posed part's outline) inside the central
    ``IMAGE_CONTAIN_FRACTION`` of the image at the part's top.
    """
    lowest = part_height + fingertip_depth + CAMERA_CLEARANCE
    if scenario.camera_height is not None:
        if scenario.camera_height < lowest:
            raise InvalidParameterError(f"camera_height {scenario.camera_height!r} m is below the lowest "
                                        f"safe height {lowest:.4f} m for {scenario.part!r}")
        return float(scenario.camera_height)
    tan_half = math.tan(0.5 * scenario.camera.fov_y)
    aspect = scenario.camera.width / scenario.camera.height
    contain = lowest
    if corners_T is not None:
        d = np.abs(np.asarray(corners_T, float) - np.asarray(scenario.camera_xy, float))
        need = max(d[:, 0].max() / aspect, d[:, 1].max()) / (IMAGE_CONTAIN_FRACTION * tan_half)
        contain = max(contain, part_height + need)
    if is_real_part:
        return max(REAL_PART_CAMERA_HEIGHT, contain)
    return max(diagonal / (IMAGE_FILL_FRACTION * 2.0 * tan_half), contain)
