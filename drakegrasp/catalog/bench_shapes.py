"""Larger built-in examples for benchmarks.

``bench-1m``: a stamped-sheet-like plate, 160 x 100 mm, with holes above and
below fingertip size and semicircular bays on its perimeter, planned at the
paper's settings for real parts (s = 0.8 mm, dg = 1.6 mm, R_f = 3.3 mm, three
fingers). Its hole and bay radii are chosen so that n_potential lies between
1.3 and 1.5 million.
"""

from __future__ import annotations

import math

from drakegrasp.catalog.example import MM, Example
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop

BENCH_HOLES_MM = ((30.0, 50.0, 8.0), (75.0, 35.0, 9.0), (120.0, 60.0, 2.0), (135.0, 25.0, 2.5),
                  (55.0, 75.0, 1.5), (140.0, 60.0, 6.5))
"""(x, y, radius) of the holes; the three smallest are below the 3.3 mm fingertip."""
BENCH_BAYS_MM = ((110.0, 12.0), (50.0, 10.0))
"""(x centre on the top side, radius) of the semicircular bays."""


def bench_plate(width_mm: float = 160.0, height_mm: float = 100.0) -> Shape:
    w, h = width_mm * MM, height_mm * MM
    loop = [Line((0, 0), (w, 0)), Line((w, 0), (w, h))]
    x = w
    for xb, rb in sorted(BENCH_BAYS_MM, reverse=True):
        xb, rb = xb * MM, rb * MM
        loop += [Line((x, h), (xb + rb, h)), Arc((xb, h), rb, 0.0, -math.pi)]
        x = xb - rb
    loop += [Line((x, h), (0, h)), Line((0, h), (0, 0))]
    holes = tuple(circle_loop((cx * MM, cy * MM), r * MM) for cx, cy, r in BENCH_HOLES_MM)
    return Shape("bench-1m", tuple(loop), holes)


def bench_example() -> Example:
    """bench-1m at the real parts' planner settings."""
    return Example("bench-1m", bench_plate(),
                   "160 x 100 mm plate, 6 holes (3 below fingertip size), 2 bays; 1.42 M grasps",
                   spacing=0.8 * MM, path_displacement=1.6 * MM, finger_radius=3.3 * MM, n_fingers=3,
                   height=1.5 * MM, render_pixel_size=0.2 * MM)
