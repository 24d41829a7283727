"""Generated shapes for suites, drawn from a seed: ``random-notched``.

A rectangle 20 to 40 mm by 15 to 30 mm with one to three semicircular notches (radius 2.5 to
5 mm) cut into its sides and up to two round holes (radius 1 to 5 mm) well inside it, planned
at the numerical examples' settings (s = dg = 1 mm, R_f = 1.5 mm). The same seed gives the same
shape on any machine.
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.catalog.example import MM, Example
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop

#: Draws tried for a shape whose notches and holes fit, before the plain rectangle is used.
MAX_DRAWS = 50
#: Gap (m) kept between notches, holes and the corners.
GAP = 1.5 * MM
#: Ranges drawn from (mm): width, height, notch radius, hole radius; and the counts (inclusive)
#: of notched sides and of holes.
WIDTH_MM, HEIGHT_MM, NOTCH_RADIUS_MM, HOLE_RADIUS_MM = (20, 40), (15, 30), (2.5, 5.0), (1.0, 5.0)
NOTCHES, HOLES = (1, 3), (0, 2)


def random_notched(seed: int) -> Example:
    """The ``random-notched`` shape of ``seed``."""
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(*WIDTH_MM) * MM, rng.uniform(*HEIGHT_MM) * MM
    corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
    for _ in range(MAX_DRAWS):
        sides = rng.choice(4, size=int(rng.integers(NOTCHES[0], NOTCHES[1] + 1)), replace=False)
        notches = {int(s): (rng.uniform(0.3, 0.7), rng.uniform(*NOTCH_RADIUS_MM) * MM) for s in sides}
        holes = [((rng.uniform(0.25, 0.75) * w, rng.uniform(0.25, 0.75) * h), rng.uniform(*HOLE_RADIUS_MM) * MM)
                 for _ in range(int(rng.integers(HOLES[0], HOLES[1] + 1)))]
        if _fits(w, h, notches, holes):
            break
    else:
        notches, holes = {}, []
    loop = []
    for side, (a, b) in enumerate(zip(corners, corners[1:] + corners[:1])):
        if side not in notches:
            loop.append(Line(a, b))
            continue
        f, r = notches[side]
        length = math.dist(a, b)
        u = ((b[0] - a[0]) / length, (b[1] - a[1]) / length)
        c = (a[0] + f * length * u[0], a[1] + f * length * u[1])
        p0, p1 = (c[0] - r * u[0], c[1] - r * u[1]), (c[0] + r * u[0], c[1] + r * u[1])
        start = math.atan2(p0[1] - c[1], p0[0] - c[0])
        loop += [Line(a, p0), Arc(c, r, start, -math.pi), Line(p1, b)]
    shape = Shape(f"random-notched-{seed}", tuple(loop), tuple(circle_loop(c, r) for c, r in holes))
    return Example(shape.name, shape, "random notched rectangle")


def _fits(w: float, h: float, notches: dict, holes: list) -> bool:
    lengths = (w, h, w, h)
    for side, (f, r) in notches.items():
        if f * lengths[side] - r < GAP or (1 - f) * lengths[side] - r < GAP or r > 0.4 * lengths[(side + 1) % 4]:
            return False
    centres = {0: lambda f: (f * w, 0.0), 1: lambda f: (w, f * h), 2: lambda f: ((1 - f) * w, h),
               3: lambda f: (0.0, (1 - f) * h)}
    for (x, y), r in holes:
        if min(x, y, w - x, h - y) < r + GAP:
            return False
        for side, (f, rn) in notches.items():
            if math.dist((x, y), centres[side](f)) < r + rn + GAP:
                return False
    for i, (a, ra) in enumerate(holes):
        for b, rb in holes[i + 1:]:
            if math.dist(a, b) < ra + rb + GAP:
                return False
    return True


def random_notched_bounds(spacing: float) -> list[list[tuple[int, bool]]]:
    """Upper bounds of the (points, concave) counts (:func:`~drakegrasp.geometry.edges.shape_point_counts`)
    of every ``random-notched`` shape at ``spacing``, one list per structure it can draw (notched
    sides, holes; none: the plain rectangle): every side as long as the longest, every notch and
    hole of the largest radius. The work bounds grow with every count, so a structure's bound
    holds for each of its shapes: a suite checks its shapes cases without drawing them."""
    from drakegrasp.geometry.edges import point_count

    side = point_count(max(WIDTH_MM[1], HEIGHT_MM[1]) * MM, spacing)
    notch = point_count(math.pi * NOTCH_RADIUS_MM[1] * MM, spacing)
    hole = point_count(2 * math.pi * HOLE_RADIUS_MM[1] * MM, spacing)
    structures = [(0, 0)] + [(n, h) for n in range(NOTCHES[0], NOTCHES[1] + 1) for h in range(HOLES[0], HOLES[1] + 1)]
    return [[(side, False)] * (4 + n) + [(notch, True)] * n + [(hole, True)] * h for n, h in structures]


GENERATORS = {"random-notched": random_notched}
#: The count bounds of each generator (:func:`random_notched_bounds`), by name.
GENERATOR_BOUNDS = {"random-notched": random_notched_bounds}
