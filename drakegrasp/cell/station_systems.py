"""The small systems inside the station: gravity compensation and the palm camera's supersampling."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageRgba8U


class GravityCompensation(LeafSystem):
    """Feed-forward actuation that cancels gravity on the joints of some model instances.

    Input ``state``: the whole plant's state. Output i: the actuation of
    ``models[i]`` (one entry per actuator, in the plant's actuator order of that
    instance) equal to minus the generalized gravity force on its joint. The
    plant adds it to its in-plant PD output, so a position-controlled arm holds
    its commanded posture instead of sagging by the gravity torque over the gain.
    """

    def __init__(self, plant, models):
        super().__init__()
        self._plant = plant
        self._plant_context = None  # made at the first evaluation: a station that is only rendered needs none
        self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._rows = []
        for model in models:
            rows = [plant.get_joint_actuator(i).joint().velocity_start() for i in plant.GetJointActuatorIndices(model)]
            self._rows.append(np.array(rows, dtype=int))
            self.DeclareVectorOutputPort(f"{plant.GetModelInstanceName(model)}.actuation", len(rows),
                                         lambda context, output, r=self._rows[-1]: self._calc(context, output, r))

    def _calc(self, context, output, rows) -> None:
        if self._plant_context is None:
            self._plant_context = self._plant.CreateDefaultContext()
        self._plant.SetPositionsAndVelocities(self._plant_context, self.get_input_port().Eval(context))
        tau_g = self._plant.CalcGravityGeneralizedForces(self._plant_context)
        output.SetFromVector(-tau_g[rows])


def block_means(samples: np.ndarray, k: int) -> np.ndarray:
    """The mean of every k x k block of an (H k, W k, C) uint8 image, rounded half to even as
    ``np.rint`` does, in integers (exact, and about three times faster than in floats).

    For odd k a mean never falls half-way between two levels, and OpenCV's area resampling gives
    the same image five times faster still; it is used then (a test compares the two)."""
    h, w = samples.shape[0] // k, samples.shape[1] // k
    if k % 2:
        import cv2

        return cv2.resize(np.ascontiguousarray(samples[:h * k, :w * k]), (w, h), interpolation=cv2.INTER_AREA)
    return block_means_exact(samples, k)


def block_means_exact(samples: np.ndarray, k: int) -> np.ndarray:
    """:func:`block_means` in numpy integers, for any k (the readable version)."""
    h, w = samples.shape[0] // k, samples.shape[1] // k
    sums = samples[:h * k, :w * k].reshape(h, k, w, k, -1).sum(axis=(1, 3), dtype=np.uint32)
    n = k * k
    q, r = np.divmod(sums, n)
    up = (2 * r > n) | ((2 * r == n) & (q % 2 == 1))
    return (q + up).astype(np.uint8)


#: Pixels added on every side of the supersampled window (see :func:`supersampling_window`): a
#: feature that changes a pixel's k x k mean lies inside that pixel, so one pixel already covers an
#: edge that the single-sample image shows; the second covers an edge that falls between two
#: pixels' centres and shows in neither (a line thinner than a pixel).
SUPERSAMPLE_WINDOW_MARGIN = 2


def supersampling_window(samples: np.ndarray, principal_point: tuple[float, float],
                         margin: int = SUPERSAMPLE_WINDOW_MARGIN) -> tuple[int, int, int, int] | None:
    """The window (u0, v0, u1, v1: columns u0 to u1 - 1, rows v0 to v1 - 1) of a single-sample
    colour image (H x W x C) outside which supersampling cannot change a pixel, or None when the
    image is uniform.

    Where a pixel and all its eight neighbours have the same colour, the scene around the
    pixel's centre is uniform (up to features thinner than the sample spacing), and the mean of
    k x k samples is that colour: the single sample already is the supersampled pixel. The window
    is the bounding box of the pixels that differ from a neighbour, grown by ``margin`` pixels,
    and it always contains the principal point ``(cx, cy)`` (pixels), which a render camera must
    have inside its image. A scene lit with smooth shading everywhere gives the whole image.
    """
    h, w = samples.shape[:2]
    if samples.ndim == 3 and samples.shape[2] == 4 and samples.dtype == np.uint8:
        pixels = np.ascontiguousarray(samples).view(np.uint32)[..., 0]  # RGBA as one word: one comparison
        across = pixels[:, 1:] != pixels[:, :-1]  # H x (W - 1): a pixel differs from its right neighbour
        down = pixels[1:] != pixels[:-1]  # (H - 1) x W: from the one below
    else:
        across = (samples[:, 1:] != samples[:, :-1]).reshape(h, w - 1, -1).any(axis=2)
        down = (samples[1:] != samples[:-1]).reshape(h - 1, w, -1).any(axis=2)
    rows, cols = np.zeros(h, dtype=bool), np.zeros(w, dtype=bool)
    rows |= across.any(axis=1)
    cols[:-1] |= across.any(axis=0)
    cols[1:] |= across.any(axis=0)
    rows[:-1] |= down.any(axis=1)
    rows[1:] |= down.any(axis=1)
    cols |= down.any(axis=0)
    # A pixel that differs from a diagonal neighbour differs from a horizontal or a vertical one
    # too, or that neighbour does (a colour change along two steps changes along one of them):
    # these two directions give the bounding box of the non-uniform pixels to within one pixel,
    # which the margin covers.
    if not rows.any():
        return None
    r, c = np.flatnonzero(rows), np.flatnonzero(cols)
    cx, cy = principal_point
    u0, u1 = min(int(c[0]) - margin, math.floor(cx)), max(int(c[-1]) + 1 + margin, math.floor(cx) + 1)
    v0, v1 = min(int(r[0]) - margin, math.floor(cy)), max(int(r[-1]) + 1 + margin, math.floor(cy) + 1)
    return max(u0, 0), max(v0, 0), min(u1, w), min(v1, h)


def window_camera(camera, k: int, window: tuple[int, int, int, int]):
    """The ColorRenderCamera that renders ``window`` (see :func:`supersampling_window`) of
    ``camera``'s image with k x k samples per pixel: the same rays as the k times finer image
    of the whole field of view, restricted to the window."""
    from pydrake.geometry import ColorRenderCamera, RenderCameraCore
    from pydrake.systems.sensors import CameraInfo

    core = camera.core()
    info = core.intrinsics()
    u0, v0, u1, v1 = window
    fine = CameraInfo(k * (u1 - u0), k * (v1 - v0), k * info.focal_x(), k * info.focal_y(),
                      k * (info.center_x() - u0) + 0.5 * (k - 1), k * (info.center_y() - v0) + 0.5 * (k - 1))
    return ColorRenderCamera(RenderCameraCore(core.renderer_name(), fine, core.clipping(),
                                              core.sensor_pose_in_camera_body()), camera.show_window())


class SupersampledColor(LeafSystem):
    """The palm camera's colour image with k x k samples averaged per pixel, rendered only where
    that can change a pixel.

    Input ``rgb_image``: the camera's single-sample colour image (one sample at each pixel's
    centre); input ``query_object``: the scene graph's. Output ``rgb_image``: that image with the
    window of :func:`supersampling_window` replaced by the mean of each pixel's k x k samples
    (:func:`block_means`), rendered by the same renderer with the same rays as the k times finer
    image of the whole view. Outside the window the scene is uniform and the sample is the mean.
    Measured (``drakegrasp bench --scene-planning``, one run): the window is 0.38 of part1's first image
    and 0.15 of the squares', rendered 1.5 to 3.3 times faster than the whole view; against the
    whole view's render 5 to 115 pixels differ (the renderer's single-precision projection moves
    a few samples on edges), the edge models keep their segments with points within 14 um
    (0.03 px), and the best grasps are the same edge points. ``camera``
    (the single-sample ColorRenderCamera), ``parent_frame_id`` and ``X_PB`` are the sensor's.
    """

    def __init__(self, camera, parent_frame_id, X_PB, k: int, margin: int = SUPERSAMPLE_WINDOW_MARGIN):
        super().__init__()
        from pydrake.geometry import QueryObject

        info = camera.core().intrinsics()
        width, height = info.width(), info.height()
        self.camera, self.parent_frame_id, self.X_PB = camera, parent_frame_id, X_PB
        self._k, self._margin = k, margin
        self._principal_point = (info.center_x(), info.center_y())
        self.DeclareAbstractInputPort("rgb_image", Value(ImageRgba8U(width, height)))
        self.DeclareAbstractInputPort("query_object", Value(QueryObject()))
        self.DeclareAbstractOutputPort("rgb_image", lambda: Value(ImageRgba8U(width, height)), self._rgb)

    def window(self, samples: np.ndarray):
        """The window of a single-sample image (see :func:`supersampling_window`)."""
        return supersampling_window(samples, self._principal_point, self._margin)

    def render(self, query, window) -> np.ndarray:
        """The k x k means of ``window`` (rows v0:v1, columns u0:u1; H x W x 4 uint8)."""
        image = query.RenderColorImage(window_camera(self.camera, self._k, window), self.parent_frame_id, self.X_PB)
        return block_means(image.data, self._k)

    def _rgb(self, context, output) -> None:
        samples = self.GetInputPort("rgb_image").Eval(context).data
        out = output.get_mutable_value().mutable_data
        out[:] = samples
        window = self.window(samples)
        if window is not None:
            u0, v0, u1, v1 = window
            out[v0:v1, u0:u1] = self.render(self.GetInputPort("query_object").Eval(context), window)
