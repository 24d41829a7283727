"""Built-in planar examples with their default planner settings.

The numerical examples follow docs/hardware-and-parts.md: s = dg = 1 mm,
R_f = 1.5 mm, three fingers. ``get_example(name, scale=k)`` scales the shape
and every length default together, which leaves n_pg, n_im and lambda_mean
unchanged and multiplies the grasp polygon area by k^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

from drakegrasp.errors import InvalidParameterError, UnknownExampleError
from drakegrasp.shapes import Arc, Line, Shape, circle_loop, polygon_loop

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


def _notch(center: tuple[float, float], start_angle: float, radius: float = 4.5 * MM) -> Arc:
    """A semicircular notch cut into the material: a clockwise half circle."""
    return Arc(center, radius, start_angle, -math.pi)


def _notched_square(sides: int) -> Shape:
    """20 mm square with semicircular notches (r 4.5 mm) on bottom, right, top, in that order."""
    a, r, m = 20 * MM, 4.5 * MM, 10 * MM
    loop = []
    # bottom side, left to right
    if sides >= 1:
        loop += [Line((0, 0), (m - r, 0)), _notch((m, 0), math.pi, r), Line((m + r, 0), (a, 0))]
    else:
        loop += [Line((0, 0), (a, 0))]
    # right side, bottom to top
    if sides >= 2:
        loop += [Line((a, 0), (a, m - r)), _notch((a, m), -math.pi / 2, r), Line((a, m + r), (a, a))]
    else:
        loop += [Line((a, 0), (a, a))]
    # top side, right to left
    if sides >= 3:
        loop += [Line((a, a), (m + r, a)), _notch((m, a), 0.0, r), Line((m - r, a), (0, a))]
    else:
        loop += [Line((a, a), (0, a))]
    loop += [Line((0, a), (0, 0))]
    return Shape(f"square-{sides}" if sides else "square-plain", tuple(loop))


def _plate_holes() -> Shape:
    """60 x 40 mm plate: holes r 6, 4, 1 mm and a semicircular bay (r 7 mm) on the top side."""
    w, h, rb, xb = 60 * MM, 40 * MM, 7 * MM, 42 * MM
    outside = (Line((0, 0), (w, 0)), Line((w, 0), (w, h)), Line((w, h), (xb + rb, h)),
               _notch((xb, h), 0.0, rb), Line((xb - rb, h), (0, h)), Line((0, h), (0, 0)))
    holes = (circle_loop((15 * MM, 20 * MM), 6 * MM), circle_loop((34 * MM, 15 * MM), 4 * MM),
             circle_loop((50 * MM, 24 * MM), 1 * MM))
    return Shape("plate-holes", outside, holes)


def _builders() -> dict[str, Callable[[], Example]]:
    return {
        "triangle": lambda: Example(
            "triangle", Shape("triangle", polygon_loop([(0, 0), (20 * MM, 0), (0, 12 * MM)])),
            "right triangle, legs 20 and 12 mm"),
        "square-1": lambda: Example("square-1", _notched_square(1),
                                    "20 mm square, one semicircular notch (r 4.5 mm)"),
        "square-2": lambda: Example("square-2", _notched_square(2),
                                    "20 mm square, two semicircular notches (r 4.5 mm)"),
        "square-3": lambda: Example("square-3", _notched_square(3),
                                    "20 mm square, three semicircular notches (r 4.5 mm)"),
        "square-plain": lambda: Example("square-plain", _notched_square(0),
                                        "20 mm square without notches (negative control)"),
        "disc": lambda: Example("disc", Shape("disc", circle_loop((0.0, 0.0), 10 * MM)),
                                "disc of radius 10 mm (negative control)"),
        "plate-holes": lambda: Example("plate-holes", _plate_holes(),
                                       "60 x 40 mm plate, holes r 6/4/1 mm, one bay r 7 mm"),
    }


_EXTRA: dict[str, Callable[[], Example]] = {}


def register_example(name: str, builder: Callable[[], Example]) -> None:
    """Add an example (used by modules that define larger parts)."""
    _EXTRA[name] = builder


def example_names() -> list[str]:
    _load_extras()
    return list(_builders()) + list(_EXTRA)


def _load_extras() -> None:
    # Larger built-in parts live in their own modules; importing registers them.
    from drakegrasp import bench_shapes, parts  # noqa: F401


def get_example(name: str, scale: float = 1.0) -> Example:
    """The built-in example ``name``, scaled by ``scale``."""
    _load_extras()
    builders = {**_builders(), **_EXTRA}
    if name not in builders:
        raise UnknownExampleError(f"unknown example {name!r}; known: {', '.join(builders)}")
    example = builders[name]()
    return example if scale == 1.0 else example.scaled(scale)
