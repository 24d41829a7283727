"""A built-in example: a named planar shape and the planner settings it is meant for.

Lengths in metres. ``Example.scaled(k)`` scales the shape and every length
default together, which leaves n_pg, n_im and lambda_mean unchanged and
multiplies the grasp polygon area by k^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from drakegrasp.errors import InvalidParameterError
from drakegrasp.geometry.shapes import Shape

MM = 1e-3


@dataclass(frozen=True)
class Example:
    """A named shape and the planner settings it is meant to be planned with.

    Lengths in metres. ``height`` is the extrusion height of the part when it is
    placed in a 3D scene; ``render_pixel_size`` the pixel footprint (m) used when
    the example is rendered to a synthetic top-down image.
    """

    name: str
    shape: Shape
    description: str
    spacing: float = 1.0 * MM
    path_displacement: float = 1.0 * MM
    finger_radius: float = 1.5 * MM
    n_fingers: int = 3
    height: float = 5.0 * MM
    render_pixel_size: float = 0.1 * MM

    def scaled(self, k: float) -> "Example":
        if not (isinstance(k, (int, float)) and math.isfinite(k) and k > 0):
            raise InvalidParameterError(f"--scale must be a positive number, got {k!r}")
        return replace(self, shape=self.shape.scaled(k), spacing=self.spacing * k,
                       path_displacement=self.path_displacement * k,
                       finger_radius=self.finger_radius * k, height=self.height * k,
                       render_pixel_size=self.render_pixel_size * k)
