"""Helpers shared by the core tests."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, strategies as st

from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.catalog import get_example
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop

MM = 1e-3

#: The numerical examples of hardware-and-parts.md plus the plate with holes.
SMALL_EXAMPLES = ("triangle", "square-1", "square-2", "square-3", "square-plain", "disc", "plate-holes")


def example_model(name: str, scale: float = 1.0):
    """(Example, analytic EdgeModel, PlannerParams with the example's own settings)."""
    ex = get_example(name, scale=scale)
    model = edge_model_from_shape(ex.shape, ex.spacing)
    params = PlannerParams(finger_radius=ex.finger_radius, path_displacement=ex.path_displacement,
                           n_fingers=ex.n_fingers)
    return ex, model, params


def three_holes():
    """(EdgeModel, PlannerParams) of a plate with three round holes, where every potential
    grasp on the holes is also tried inside out."""
    shape = Shape("three-holes", (Line((0, 0), (60 * MM, 0)), Line((60 * MM, 0), (60 * MM, 50 * MM)),
                                  Line((60 * MM, 50 * MM), (0, 50 * MM)), Line((0, 50 * MM), (0, 0))),
                  (circle_loop((15 * MM, 15 * MM), 5 * MM), circle_loop((45 * MM, 15 * MM), 5 * MM),
                   circle_loop((30 * MM, 38 * MM), 5 * MM)))
    model = edge_model_from_shape(shape, 1 * MM)
    params = PlannerParams(finger_radius=1.5 * MM, path_displacement=1 * MM)
    return model, params


@st.composite
def random_parts(draw):
    """Rectangles with up to two semicircular notches and two circular holes (metres)."""
    w = draw(st.floats(15, 40)) * MM
    h = draw(st.floats(12, 30)) * MM
    bottom = []
    x = 0.0
    notches = sorted(draw(st.lists(st.floats(0.15, 0.85), max_size=2)))
    for f in notches:
        r = draw(st.floats(1.5, 5.0)) * MM
        cx = f * w
        assume(cx - r > x + 1 * MM and cx + r < w - 1 * MM and r < 0.45 * h)
        bottom += [Line((x, 0), (cx - r, 0)), Arc((cx, 0), r, math.pi, -math.pi)]
        x = cx + r
    loop = bottom + [Line((x, 0), (w, 0)), Line((w, 0), (w, h)), Line((w, h), (0, h)), Line((0, h), (0, 0))]
    holes = []
    for _ in range(draw(st.integers(0, 2))):
        r = draw(st.floats(0.8, 5.0)) * MM
        c = (draw(st.floats(0.2, 0.8)) * w, draw(st.floats(0.2, 0.8)) * h)
        holes.append((c, r))
    # holes well inside the outline and apart, decided before the shape is made (a Shape validates)
    outline = Shape("random", tuple(loop)).polygon()
    assume(all(outline.contains(shapely.Point(c)) and outline.exterior.distance(shapely.Point(c)) > r + 1 * MM
               for c, r in holes))
    assume(all(math.dist(a[0], b[0]) > a[1] + b[1] + 1 * MM for i, a in enumerate(holes) for b in holes[i + 1:]))
    shape = Shape("random", tuple(loop), tuple(circle_loop(c, r) for c, r in holes))
    s = draw(st.sampled_from([1.0, 1.5, 2.0])) * MM
    params = PlannerParams(finger_radius=draw(st.floats(0.8, 2.0)) * MM,
                           path_displacement=draw(st.floats(0.5, 1.5)) * MM,
                           segment_mode=draw(st.sampled_from(["concave-first", "all"])))
    return shape, s, params


def assert_same(a, b):
    """Two plan results are the same: counts, immobilizing set (keys and cyclically ordered rows),
    metrics, Ceva residuals and optimum."""
    assert (a.n_potential, a.n_trials, a.n_immobilizing) == (b.n_potential, b.n_trials, b.n_immobilizing)
    assert a.rejected == b.rejected
    assert np.array_equal(a.immobilizing.key, b.immobilizing.key)
    assert np.array_equal(a.immobilizing.points, b.immobilizing.points)
    np.testing.assert_allclose(a.immobilizing.lambda_mean, b.immobilizing.lambda_mean, rtol=1e-12)
    np.testing.assert_allclose(a.immobilizing.area, b.immobilizing.area, rtol=1e-12)
    np.testing.assert_allclose(a.immobilizing.ceva_residual, b.immobilizing.ceva_residual, rtol=1e-9, atol=1e-15)
    assert (a.best is None) == (b.best is None)
    if a.best is not None:
        assert a.best.type == b.best.type
        assert [f.contact for f in a.best.fingers] == [f.contact for f in b.best.fingers]
        assert a.best.quality == pytest.approx(b.best.quality, rel=1e-12)
