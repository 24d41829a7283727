"""The small systems inside the station: gravity compensation and the palm camera's pixel binning."""

from __future__ import annotations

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
        self._plant_context = plant.CreateDefaultContext()
        self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._rows = []
        for model in models:
            rows = [plant.get_joint_actuator(i).joint().velocity_start() for i in plant.GetJointActuatorIndices(model)]
            self._rows.append(np.array(rows, dtype=int))
            self.DeclareVectorOutputPort(f"{plant.GetModelInstanceName(model)}.actuation", len(rows),
                                         lambda context, output, r=self._rows[-1]: self._calc(context, output, r))

    def _calc(self, context, output, rows) -> None:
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


class PixelBinning(LeafSystem):
    """The palm camera's colour image at its own resolution from a render k times as fine: the
    mean of each k x k block of samples (a CCD pixel integrates the light over its area). The
    depth image is rendered at the camera's own resolution (a sample at each pixel's centre)."""

    def __init__(self, width: int, height: int, k: int):
        super().__init__()
        self._k = k
        self.DeclareAbstractInputPort("rgb_image", Value(ImageRgba8U(k * width, k * height)))
        self.DeclareAbstractOutputPort("rgb_image", lambda: Value(ImageRgba8U(width, height)), self._rgb)

    def _rgb(self, context, output) -> None:
        samples = self.GetInputPort("rgb_image").Eval(context).data
        output.get_mutable_value().mutable_data[:] = block_means(samples, self._k)
