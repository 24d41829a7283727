"""Each immobilization step and metric on hand-made grasps (method.md sections 4 and 5).

Grasps are placed by hand on a 20 mm square (R_f = 1.5 mm, dg = 1 mm): grasp
points lie on the square grown by R_f, and each is moved along its side.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.catalog import get_example
from drakegrasp.planning.grasp_points import GrownObject, coordinates_by_axis
from drakegrasp.planning.reference import Trial
from drakegrasp.planning.vectorized import grasp_metrics, side_stretch_table, step1_mask, step2_mask, step4_mask

MM = 1e-3
R_F, DG = 1.5 * MM, 1.0 * MM
# (grasp point, tangent, outward normal) on the sides of the square-plain example
BOTTOM = lambda x: ((x, -R_F), (1, 0), (0, -1))
RIGHT = lambda y: ((20 * MM + R_F, y), (0, 1), (1, 0))
TOP = lambda x: ((x, 20 * MM + R_F), (-1, 0), (0, 1))
LEFT = lambda y: ((-R_F, y), (0, -1), (-1, 0))


def make_context(fingers, example="square-plain", sigma_offset=None):
    """A context of these fingers only; step 4 is Ceva's test of the paper (the settled test has
    its own tests, on whole planned parts, in test_settling.py)."""
    params = PlannerParams(finger_radius=R_F, path_displacement=DG, equilibrium_test="ceva")
    model = edge_model_from_shape(get_example(example).shape, 1 * MM)
    g = np.array([f[0] for f in fingers], float)
    t = np.array([f[1] for f in fingers], float)
    n = np.array([f[2] for f in fingers], float)
    pts = SimpleNamespace(g=g, g_plus=g + DG * t, g_minus=g - DG * t, tangents=t, normals=n,
                          contacts=g - R_F * n)
    pts.by_axis = coordinates_by_axis(pts)
    return SimpleNamespace(points=pts, params=params, length_tolerance=1e-9 * DG,
                           false_minimum_offset=2 * MM if sigma_offset is None else sigma_offset,
                           grown=GrownObject(model, params))


def both_planners(ctx, step):
    """The step's verdict from the reference Trial and from the vectorized masks."""
    rows = np.arange(len(ctx.points.g))[None, :]
    trial = Trial(ctx, list(range(rows.shape[1])), +1)
    table = side_stretch_table(ctx, rows, +1)
    vectorized = {"step1": lambda: step1_mask(table)[0],
                  "step2": lambda: step2_mask(table)[0],
                  "step4": lambda: step4_mask(ctx, ctx.points.g[rows], ctx.points.tangents[rows],
                                              ctx.points.normals[rows])[0]}[step]()
    return getattr(trial, step)(), bool(vectorized)


def test_step1_rejects_a_finger_that_can_slide_away_from_both_neighbours():
    # moving the bottom finger right shortens both its sides (to the right and the top finger)
    ctx = make_context([BOTTOM(10 * MM), RIGHT(5 * MM), TOP(18 * MM)])
    assert both_planners(ctx, "step1") == (False, False)


def test_three_sides_of_a_square_pass_step1_but_fail_step2():
    # bottom, top and left midpoints: every single motion stretches a side, but sliding the
    # bottom and top fingers together towards the open right side stretches none
    ctx = make_context([BOTTOM(10 * MM), TOP(10 * MM), LEFT(10 * MM)])
    assert both_planners(ctx, "step1") == (True, True)
    assert both_planners(ctx, "step2") == (False, False)


def test_step3_rejects_a_side_that_leaves_through_a_notch():
    notch_bottom = ((10 * MM, 3 * MM), (-1, 0), (0, -1))  # deepest grasp point in square-1's notch
    far_right = ((14.8 * MM, -R_F), (1, 0), (0, -1))
    top = ((10 * MM, 20 * MM + R_F), (-1, 0), (0, 1))
    bad = make_context([notch_bottom, far_right, top], example="square-1")
    # the test point 2 mm from the notch finger towards the bottom-right finger is 2 mm from the
    # notch centre: 2.5 mm from the material, outside the object grown by 1.5 mm
    assert Trial(bad, [0, 1, 2], +1).step3() is False
    good = make_context([notch_bottom, ((21.5 * MM, 10 * MM), (0, 1), (1, 0)), top], example="square-1")
    assert Trial(good, [0, 1, 2], +1).step3() is True


def _triangle_fingers(normal_angles_deg, radius=5 * MM):
    """Fingers at 0/120/240 degrees around a centre, with the given normal directions."""
    centre = np.array([10 * MM, 10 * MM])
    out = []
    for k, a in enumerate(normal_angles_deg):
        pos = centre + radius * np.array([math.cos(math.radians(120 * k)), math.sin(math.radians(120 * k))])
        n = np.array([math.cos(math.radians(a)), math.sin(math.radians(a))])
        out.append((tuple(pos), (-n[1], n[0]), tuple(n)))
    return out


def test_step4_accepts_concurrent_positively_spanning_normals():
    ctx = make_context(_triangle_fingers([0, 120, 240]))  # normals radial: all meet at the centre
    assert both_planners(ctx, "step4") == (True, True)


def test_step4_rejects_normals_that_do_not_meet():
    ctx = make_context(_triangle_fingers([40, 160, 280]))  # each rotated by 40 degrees
    assert both_planners(ctx, "step4") == (False, False)


def test_step4_rejects_concurrent_normals_that_cannot_push_in_balance():
    # a rectangle with one finger on three sides: normal lines meet at (10, 10) mm but no
    # finger pushes against the left one
    ctx = make_context([BOTTOM(10 * MM), TOP(10 * MM), LEFT(10 * MM)])
    g, n = ctx.points.g, ctx.points.normals
    # independent check of concurrency: the vertical lines coincide, the horizontal one meets them
    assert g[0][0] == g[1][0] and n[2][1] == 0
    assert both_planners(ctx, "step4") == (False, False)


def test_lambda_mean_and_area_of_a_hand_computed_grasp():
    # grasp points at (0,0), (3,0), (0,4) mm; every finger slides along x
    fingers = [((0.0, 0.0), (1, 0), (0, -1)), ((3 * MM, 0.0), (1, 0), (0, -1)), ((0.0, 4 * MM), (1, 0), (0, 1))]
    ctx = make_context(fingers)
    g = [np.array(f[0]) for f in fingers]
    expected = 0.0
    for i in range(3):
        for j in ((i + 1) % 3, (i - 1) % 3):
            base = math.dist(g[i], g[j])
            for v in (+1, -1):
                grad = (math.dist(g[i] + v * DG * np.array([1.0, 0.0]), g[j]) - base) / DG
                expected += grad if grad > 0 else 0.0
    expected /= 12
    lam, area = grasp_metrics(ctx, np.array([[0, 1, 2]]), +1)
    assert lam[0] == pytest.approx(expected, rel=1e-12)
    assert area[0] == pytest.approx(0.5 * 3 * MM * 4 * MM, rel=1e-12)
    trial = Trial(ctx, [0, 1, 2], +1)
    assert trial.lambda_mean() == pytest.approx(expected, rel=1e-12)
    assert trial.area() == pytest.approx(6e-6, rel=1e-12)
    # inside-out counts the negative gradients instead
    lam_io, _ = grasp_metrics(ctx, np.array([[0, 1, 2]]), -1)
    assert Trial(ctx, [0, 1, 2], -1).lambda_mean() == pytest.approx(lam_io[0], rel=1e-12)
    assert lam_io[0] > 0 and lam_io[0] != pytest.approx(lam[0])


def test_friction_equilibrium_accepts_the_three_sided_rectangle_that_ceva_rejects():
    from dataclasses import replace

    ctx = make_context([BOTTOM(10 * MM), TOP(10 * MM), LEFT(10 * MM)])
    ctx.params = replace(ctx.params, equilibrium_test="friction", friction_coefficient=0.1)
    # bottom and top fingers squeeze; their friction balances the left finger's push
    assert both_planners(ctx, "step4") == (True, True)
    # two fingers pushing the same way cannot be balanced by the third, whatever the friction
    one_side = make_context([BOTTOM(5 * MM), BOTTOM(15 * MM), RIGHT(10 * MM)])
    one_side.params = replace(one_side.params, equilibrium_test="friction", friction_coefficient=0.5)
    assert both_planners(one_side, "step4") == (False, False)
