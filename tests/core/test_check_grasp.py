"""Testing one grasp at given contacts on an analytic outline (what executing it gives)."""

import math

import numpy as np
import pytest

from core_support import example_model
from drakegrasp.errors import InvalidParameterError
from drakegrasp.planning import plan, prepare
from drakegrasp.planning.check_grasp import check_grasp, nearest_on_primitive
from drakegrasp.planning.evaluation import grasp_quality
from drakegrasp.planning.result import INSIDE_OUT
from drakegrasp.geometry.shapes import Arc, Line


def test_nearest_point_on_a_side_and_on_an_arc():
    side = Line((0.0, 0.0), (2.0, 0.0))
    assert nearest_on_primitive(side, np.array([0.5, 0.3])) == pytest.approx((0.5, 0.3))
    assert nearest_on_primitive(side, np.array([3.0, 0.0])) == pytest.approx((2.0, 1.0))  # past the end
    quarter = Arc((0.0, 0.0), 1.0, 0.0, math.pi / 2)  # (1, 0) to (0, 1), counter-clockwise
    s, d = nearest_on_primitive(quarter, np.array([2.0, 2.0]))
    assert (s, d) == pytest.approx((math.pi / 4, 2 * math.sqrt(2) - 1))
    s, d = nearest_on_primitive(quarter, np.array([1.0, -0.5]))  # beyond the start: the start point
    assert (s, d) == pytest.approx((0.0, 0.5))
    backwards = quarter.reversed()  # (0, 1) to (1, 0), clockwise
    s, _ = nearest_on_primitive(backwards, np.array([0.1, 2.0]))
    assert backwards.point_at(np.array([s]))[0][0] == pytest.approx(np.array([0.1, 2.0]) / math.hypot(0.1, 2.0))


@pytest.mark.parametrize("name", ["square-1", "triangle", "plate-holes"])
def test_the_planners_best_grasp_checks_out_at_its_own_contacts(name):
    _, model, params = example_model(name)
    result = plan(model, params, planner="fast")
    contacts = np.array([f.contact for f in result.best.fingers])
    check = check_grasp(prepare(model, params), contacts, result.best.type == INSIDE_OUT)
    assert check.immobilizing and check.failed_step is None
    assert check.offsets.max() < 1e-12
    assert check.lambda_mean == pytest.approx(result.best.lambda_mean, rel=1e-9)
    assert check.area == pytest.approx(result.best.area, rel=1e-9)
    assert check.ceva_residual == pytest.approx(result.best.ceva_residual, rel=1e-6, abs=1e-12)
    found = result.immobilizing
    q = grasp_quality(check.lambda_mean, check.area, found.lambda_mean.max(), found.area.max(), params)
    assert q == pytest.approx(result.best.quality, rel=1e-9)


def test_contacts_off_the_outline_are_carried_onto_it_and_a_bad_grasp_fails():
    _, model, params = example_model("square-1")
    ctx = prepare(model, params)
    result = plan(model, params, planner="fast")
    best = np.array([f.contact for f in result.best.fingers])
    normals = np.array([f.normal for f in result.best.fingers])
    moved = best + 1e-4 * normals  # 0.1 mm out of the material, along the normals
    check = check_grasp(ctx, moved, inside_out=False)
    assert check.offsets == pytest.approx(np.full(3, 1e-4), rel=1e-6)
    assert check.immobilizing
    # all three fingers on one side: not immobilizing (step 1 already)
    side = best[:1] + np.outer([0.0, 1e-3, 2e-3], [-normals[0][1], normals[0][0]])
    assert check_grasp(ctx, side, inside_out=False).failed_step in ("feasibility", "step1")


def test_check_grasp_wants_an_analytic_model_and_one_contact_per_finger():
    from drakegrasp.config import VisionParams
    from drakegrasp.vision import edge_model_from_image
    from drakegrasp.vision.render import render_shape

    ex, model, params = example_model("square-1")
    ctx = prepare(model, params)
    with pytest.raises(InvalidParameterError, match="got 2"):
        check_grasp(ctx, np.zeros((2, 2)), inside_out=False)
    img = render_shape(ex.shape, ex.render_pixel_size)
    image_model = edge_model_from_image(img.image, img.scale, VisionParams(spacing=ex.spacing))
    with pytest.raises(InvalidParameterError, match="analytic"):
        check_grasp(prepare(image_model, params), np.zeros((3, 2)), inside_out=False)
