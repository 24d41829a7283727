"""The small systems inside the station: gravity compensation and the palm camera's pixel binning."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U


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


class PixelBinning(LeafSystem):
    """The palm camera's image at its own resolution from a render k times as fine.

    ``rgb_image``: the mean of each k x k block of samples (a CCD pixel
    integrates the light over its area). ``depth_image``: the sample at each
    pixel's centre (k odd), or the block's nearest (k even).
    """

    def __init__(self, width: int, height: int, k: int):
        super().__init__()
        self._k = k
        self._size = (width, height)
        self.DeclareAbstractInputPort("rgb_image", Value(ImageRgba8U(k * width, k * height)))
        self.DeclareAbstractInputPort("depth_image", Value(ImageDepth32F(k * width, k * height)))
        self.DeclareAbstractOutputPort("rgb_image", lambda: Value(ImageRgba8U(width, height)), self._rgb)
        self.DeclareAbstractOutputPort("depth_image", lambda: Value(ImageDepth32F(width, height)), self._depth)

    def _rgb(self, context, output) -> None:
        k, (w, h) = self._k, self._size
        samples = self.GetInputPort("rgb_image").Eval(context).data
        means = samples[:h * k, :w * k].reshape(h, k, w, k, 4).mean(axis=(1, 3))
        output.get_mutable_value().mutable_data[:] = np.clip(np.rint(means), 0, 255).astype(np.uint8)

    def _depth(self, context, output) -> None:
        k, (w, h) = self._k, self._size
        samples = self.GetInputPort("depth_image").Eval(context).data[:, :, 0]
        if k % 2:
            depth = samples[k // 2::k, k // 2::k][:h, :w]
        else:
            depth = samples[:h * k, :w * k].reshape(h, k, w, k).min(axis=(1, 3))
        output.get_mutable_value().mutable_data[:, :, 0] = depth
