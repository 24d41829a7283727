"""The numerical examples: small analytic shapes with their default planner settings.

They follow docs/hardware-and-parts.md: s = dg = 1 mm, R_f = 1.5 mm, three
fingers. The whole catalog (these, the real parts and the benchmark plate) is
:mod:`drakegrasp.catalog`.
"""

from __future__ import annotations

import math
from typing import Callable

from drakegrasp.catalog.example import MM, Example
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop, polygon_loop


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


#: The numerical examples of hardware-and-parts.md and plate-holes, by name: name -> builder.
BUILDERS: dict[str, Callable[[], Example]] = {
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
