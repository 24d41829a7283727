"""Render the palm camera and map its pixels to the table frame T.

:func:`render_palm_camera` returns a :class:`CameraImage`: colour and depth
images as numpy arrays, the pinhole intrinsics and the camera pose X_TC as a
4 x 4 matrix, so the core (which never imports pydrake) can use it.
Camera convention (Drake's): +Z_C along the optical axis, +X_C to the right of
the image (u grows), +Y_C down (v grows); pixel (u, v) is the pixel centre at
column u, row v.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakegrasp.vision.camera import NEAREST_SURFACE_WINDOW, nearest_depth


@dataclass(frozen=True)
class PinholeIntrinsics:
    """Image size (pixels), focal lengths and principal point (pixels)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def K(self) -> np.ndarray:
        """The 3 x 3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_dict(self) -> dict:
        return {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy,
                "cx": self.cx, "cy": self.cy}


@dataclass(frozen=True)
class CameraImage:
    """One palm camera image: colour (H x W x 3, uint8), depth (H x W, m; inf where
    nothing is in range), intrinsics and X_TC (4 x 4, the camera's pose in T)."""

    color: np.ndarray
    depth: np.ndarray
    intrinsics: PinholeIntrinsics
    X_TC: np.ndarray

    @property
    def gray(self) -> np.ndarray:
        """Grey-level image (H x W, uint8), as a black-and-white CCD camera would see it."""
        rgb = self.color[..., :3].astype(np.float64)
        return np.clip(np.rint(rgb @ np.array([0.299, 0.587, 0.114])), 0, 255).astype(np.uint8)

    def pixel_rays_T(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ray origins p_TC (3,) and unit directions in T (N x 3) through pixels uv (N x 2)."""
        uv = np.atleast_2d(np.asarray(uv, float))
        k = self.intrinsics
        d_C = np.column_stack([(uv[:, 0] - k.cx) / k.fx, (uv[:, 1] - k.cy) / k.fy, np.ones(len(uv))])
        d_T = d_C @ self.X_TC[:3, :3].T
        return self.X_TC[:3, 3].copy(), d_T / np.linalg.norm(d_T, axis=1, keepdims=True)

    def pixel_to_table_plane(self, uv: np.ndarray, z: float = 0.0) -> np.ndarray:
        """Points p_T (N x 3) where the rays through pixels uv (N x 2) meet the plane z_T = z (m)."""
        origin, d = self.pixel_rays_T(uv)
        t = (z - origin[2]) / d[:, 2]
        return origin + t[:, None] * d

    def pixel_to_table_depth(self, uv: np.ndarray) -> np.ndarray:
        """Points p_T (N x 3) seen at pixels uv (N x 2, integer pixel centres), from the depth image.

        Drake's depth is the distance along +Z_C. Pixels with no depth give NaN.
        """
        uv = np.atleast_2d(np.asarray(uv, float))
        cols, rows = np.rint(uv[:, 0]).astype(int), np.rint(uv[:, 1]).astype(int)
        z_C = self.depth[rows, cols].astype(float)
        z_C[~np.isfinite(z_C)] = np.nan
        k = self.intrinsics
        p_C = np.column_stack([(uv[:, 0] - k.cx) / k.fx * z_C, (uv[:, 1] - k.cy) / k.fy * z_C, z_C])
        return p_C @ self.X_TC[:3, :3].T + self.X_TC[:3, 3]

    def table_heights(self) -> np.ndarray:
        """The height z_T (m) seen at every pixel (rows x columns, NaN without depth): the z of
        :meth:`pixel_to_table_depth` at each pixel centre, computed for the whole image at once."""
        k = self.intrinsics
        rows, cols = self.depth.shape[:2]
        z_C = self.depth.astype(float)
        z_C[~np.isfinite(z_C)] = np.nan
        R = self.X_TC[:3, :3]
        x = (np.arange(cols, dtype=float) - k.cx) / k.fx  # per column
        y = (np.arange(rows, dtype=float) - k.cy) / k.fy  # per row
        return z_C * (R[2, 0] * x[None, :] + R[2, 1] * y[:, None] + R[2, 2]) + self.X_TC[2, 3]

    def plane_scale(self, z: float = 0.0) -> tuple[float, float, float, float, float]:
        """(fx, fy, cx, cy, distance): the pinhole mapping onto the plane z_T = z (m), for a
        camera looking straight down; ``distance`` is the camera's height above that plane."""
        k = self.intrinsics
        return k.fx, k.fy, k.cx, k.cy, float(self.X_TC[2, 3] - z)

    def plane_to_table(self, p_C: np.ndarray, z: float = 0.0) -> np.ndarray:
        """Points (N x 2) in camera coordinates on the plane z_T = z (x right, y down, metres
        from the principal point's foot) as points p_T (N x 3) in T."""
        p_C = np.atleast_2d(np.asarray(p_C, float))
        depth = self.X_TC[2, 3] - z
        p = np.column_stack([p_C[:, 0], p_C[:, 1], np.full(len(p_C), depth)])
        return p @ self.X_TC[:3, :3].T + self.X_TC[:3, 3]

    def save_png(self, filename: str, grey: bool = False) -> None:
        """Write the colour (or grey) image as a PNG file."""
        import cv2

        image = self.gray if grey else self.color[..., ::-1]
        if not cv2.imwrite(str(filename), image):
            raise OSError(f"could not write image file {filename!r}")

    def pixel_to_table_nearest_surface(self, uv: np.ndarray, window: int = NEAREST_SURFACE_WINDOW) -> np.ndarray:
        """Points p_T (N x 3) seen at pixels uv (N x 2), each with the nearest depth in a
        (2 window + 1)^2 neighbourhood.

        Meant for the border pixels of the part's mask: their own depth may be
        the table's, but the part's edge is the nearest surface next to them.
        Vertical walls make every border pixel, at any height, land on the
        outline in x and y (the top edge outside, the far wall inside a hole).
        """
        uv = np.atleast_2d(np.asarray(uv, float))
        nearest = nearest_depth(self.depth, uv, window)
        k = self.intrinsics
        p_C = np.column_stack([(uv[:, 0] - k.cx) / k.fx * nearest, (uv[:, 1] - k.cy) / k.fy * nearest, nearest])
        return p_C @ self.X_TC[:3, :3].T + self.X_TC[:3, 3]

    def pixel_footprint(self, z: float = 0.0) -> float:
        """Side (m) of one pixel's footprint on the plane z_T = z, for a camera looking straight down."""
        return (self.X_TC[2, 3] - z) / self.intrinsics.fy


def camera_intrinsics(config) -> PinholeIntrinsics:
    """The pinhole intrinsics of a Drake ``CameraConfig`` (pixels)."""
    cx, cy = config.principal_point()
    return PinholeIntrinsics(int(config.width), int(config.height), float(config.focal_x()),
                             float(config.focal_y()), float(cx), float(cy))


def render_palm_camera(station, context=None) -> CameraImage:
    """The palm camera's image from a :class:`~drakegrasp.cell.station.Station`'s exported ports.

    Without a ``context``, a default one with the position inputs held at the default posture.
    """
    cell = station.cell
    if context is None:
        context = station.CreateDefaultContext()
        station.hold_defaults(context)
    name = cell.scenario.palm_camera.name
    color = station.GetOutputPort(f"{name}.rgb_image").Eval(context)
    depth = station.GetOutputPort(f"{name}.depth_image").Eval(context)
    X_TC = cell.plant.CalcRelativeTransform(station.plant_context(context), cell.table_frame, cell.camera_frame)
    return CameraImage(np.array(color.data[:, :, :3], dtype=np.uint8, copy=True),
                       np.array(depth.data[:, :, 0], dtype=np.float32, copy=True),
                       camera_intrinsics(cell.scenario.palm_camera), X_TC.GetAsMatrix4())


@dataclass(frozen=True)
class FirstView:
    """The first palm camera image of a scenario and what the scene knows about it.

    ``X_TP`` (4 x 4) is the part's true pose on the table, ``part_height`` its
    highest top surface (m), ``finger_radius`` the radius of the scenario's
    fingertips (m) and ``planner_finger_radius`` the planner's R_f for this part and
    fingertip (m; :func:`~drakegrasp.catalog.settings.grasp_settings`).
    """

    image: CameraImage
    part: str
    fingertip: str
    finger_radius: float
    planner_finger_radius: float
    part_height: float
    X_TP: np.ndarray

    def to_dict(self) -> dict:
        return {"part": self.part, "fingertip": self.fingertip, "tip_radius": self.finger_radius,
                "finger_radius": self.planner_finger_radius, "part_height": self.part_height,
                "X_TP": self.X_TP.tolist(), "X_TC": self.image.X_TC.tolist(),
                "intrinsics": self.image.intrinsics.to_dict()}


def render_scenario(scenario) -> CameraImage:
    """Build the station of ``scenario`` and render its first palm camera image."""
    return first_view(scenario).image


def first_view(scenario) -> FirstView:
    """Build the station of ``scenario``, render its first palm camera image, and report the part's pose."""
    from drakegrasp.cell.station import make_station

    return view_of(make_station(scenario))


def view_of(station) -> FirstView:
    """The first palm camera image of a built station (default posture) and the part's pose."""
    cell = station.cell
    return FirstView(render_palm_camera(station), cell.scenario.part, cell.fingertip, cell.finger_radius,
                     cell.planner_finger_radius, cell.part_height, cell.X_TP.GetAsMatrix4())
