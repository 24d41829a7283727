"""Touch localisation (drakegrasp.execution.touch, touch_plan): sites, the correction, the fingers' moves."""

from dataclasses import replace

import numpy as np
import pytest
import shapely

from drakegrasp.catalog import get_example
from drakegrasp.execution import touch
from drakegrasp.execution.params import ExecutionParams
from drakegrasp.geometry.edges import edge_model_from_shape

PARAMS = ExecutionParams()
R = 3.3e-3


def material(name: str):
    return edge_model_from_shape(get_example(name).shape, 0.8e-3).material


def true_part(believed, rng, xy=2e-3, yaw=0.01, scale=0.005):
    """A drawn similarity of the believed part (the camera's errors) and the part it puts there."""
    centre = tuple(np.asarray(believed.centroid.coords[0]))
    truth = touch.Correction(*rng.normal(0.0, xy, 2), rng.normal(0.0, yaw), rng.normal(0.0, scale), centre, 4, 0.0)
    return truth, touch.corrected_geometry(believed, truth)


def outline_error(believed, estimate, truth) -> float:
    """The largest distance (m) between the believed outline carried by the estimate and by the truth."""
    points = shapely.get_coordinates(believed.boundary)
    return float(np.max(np.linalg.norm(touch.corrected_points(points, estimate) -
                                       touch.corrected_points(points, truth), axis=1)))


@pytest.mark.parametrize("name", ["part1", "part2", "part3", "triangle"])
def test_four_touches_find_the_shift_turn_and_scale_that_the_camera_got_wrong(name):
    believed = material(name)
    sites, singular, model = touch.touch_sites(believed, R, PARAMS)
    assert len(sites) == 4 and model == "shift, turn and scale" and singular >= PARAMS.touch_min_singular
    rng = np.random.default_rng(8101)  # draws of 2 mm, 10 mrad and 0.5 % standard deviations
    found = 0
    for _ in range(12):
        truth, part = true_part(believed, rng)
        travels = [touch.touched_travel(part.buffer(R, quad_segs=32), s, PARAMS) for s in sites]
        localisation = touch.localisation_of(believed, R, sites, singular, model, travels, PARAMS)
        before = outline_error(believed, touch.Correction(0, 0, 0, 0, truth.centre, 0, 0), truth)
        if localisation.correction is None or localisation.correction.observed < 4:
            continue  # a touch failed (a 3-sigma error): checked below
        found += 1
        assert before > 1e-4
        assert outline_error(believed, localisation.correction, truth) < 2e-6
    assert found >= 10


def test_each_touch_starts_clear_of_the_believed_part_and_meets_it_at_its_site():
    believed = material("part1")
    grown = believed.buffer(R, quad_segs=32)
    sites, _, _ = touch.touch_sites(believed, R, PARAMS)
    for site in sites:
        start, n = np.asarray(site.start), np.asarray(site.normal)
        assert believed.distance(shapely.Point(start)) == pytest.approx(R + PARAMS.touch_standoff, abs=2e-4)
        assert touch.first_touch_travel(grown, start, -n, 1.0) == pytest.approx(PARAMS.touch_standoff, abs=2e-4)
        assert not believed.contains(shapely.Point(np.asarray(site.point) + 1e-4 * n))  # n points out


def test_without_a_fourth_touch_the_scale_is_kept_and_the_rest_corrected():
    believed = material("part2")
    sites, singular, model = touch.touch_sites(believed, R, PARAMS)
    rng = np.random.default_rng(77)
    truth, part = true_part(believed, rng, scale=0.0)
    travels = [touch.touched_travel(part.buffer(R, quad_segs=32), s, PARAMS) for s in sites]
    travels[2] = None  # this touch met nothing
    localisation = touch.localisation_of(believed, R, sites, singular, model, travels, PARAMS)
    assert localisation.reason.startswith("touch 3 met nothing")
    c = localisation.correction
    assert c.observed == 3 and c.dscale == 0.0
    assert outline_error(believed, c, truth) < 2e-6


def test_failed_touches_are_named_two_left_fix_the_shift_and_one_fixes_nothing():
    believed = material("part2")
    sites, singular, model = touch.touch_sites(believed, R, PARAMS)
    grown = believed.buffer(R, quad_segs=32)
    inside = replace(sites[0], start=tuple(np.asarray(sites[0].point) - 1e-3 * np.asarray(sites[0].normal)))
    assert touch.touched_travel(grown, inside, PARAMS) == 0.0
    shifted = touch.Correction(1e-3, -5e-4, 0.0, 0.0, (0.0, 0.0), 2, 0.0)
    part = touch.corrected_geometry(believed, shifted).buffer(R, quad_segs=32)
    travels = [0.0, None] + [touch.touched_travel(part, s, PARAMS) for s in sites[2:]]
    localisation = touch.localisation_of(believed, R, sites, singular, model, travels, PARAMS)
    assert localisation.reason == "touch 1 was lowered onto the part; touch 2 met nothing within 12 mm"
    c = localisation.correction
    normals = np.array([s.normal for s in sites[2:]])
    if abs(normals[0, 0] * normals[1, 1] - normals[0, 1] * normals[1, 0]) > PARAMS.touch_min_singular:  # two normals apart enough fix the shift
        assert c.observed == 2 and np.allclose([c.dx, c.dy], [1e-3, -5e-4], atol=1e-8)
    else:
        assert c is None
    alone = touch.localisation_of(believed, R, sites, singular, model, [0.0, None, None, travels[3]], PARAMS)
    assert alone.correction is None


def test_a_disc_has_no_straight_edge_to_touch_and_keeps_the_camera_pose():
    believed = material("disc")
    sites, singular, model = touch.touch_sites(believed, 1.5e-3, PARAMS)
    assert sites == [] and model == ""
    localisation = touch.localisation_of(believed, 1.5e-3, sites, singular, model, [], PARAMS)
    assert localisation.correction is None and "no straight places" in localisation.reason


def test_a_square_with_short_sides_is_corrected_in_shift_and_turn_only():
    """square-2's notched sides leave too little straight edge: its sites cannot see the scale."""
    believed = material("square-2")
    sites, singular, model = touch.touch_sites(believed, 1.5e-3, PARAMS)
    assert model == "shift and turn" and len(sites) == 4
    rng = np.random.default_rng(5150)
    truth, part = true_part(believed, rng, xy=1e-3, scale=0.0)
    travels = [touch.touched_travel(part.buffer(1.5e-3, quad_segs=32), s, PARAMS) for s in sites]
    c = touch.localisation_of(believed, 1.5e-3, sites, singular, model, travels, PARAMS).correction
    assert c.observed == 3 and outline_error(believed, c, truth) < 2e-6


def test_the_correction_moves_points_turns_directions_and_scales_about_its_centre():
    c = touch.Correction(1e-3, -2e-3, np.pi / 2, 0.5, (1.0, 1.0), 4, 0.0)
    assert np.allclose(touch.corrected_points([[1.0, 1.0], [2.0, 1.0]], c), [[1.001, 0.998], [1.001, 2.498]])
    assert np.allclose(touch.corrected_vectors([[1.0, 0.0]], c), [[0.0, 1.0]])  # no scale on a direction
    square = shapely.box(0.0, 0.0, 2.0, 2.0)
    assert touch.corrected_geometry(square, c).area == pytest.approx(4.0 * 1.5 ** 2)


def test_touch_parameters_are_validated():
    with pytest.raises(Exception, match="touch_count must be a whole number of at least 3, got 2"):
        ExecutionParams(touch_count=2)
    with pytest.raises(Exception, match="touch_standoff must be positive, got 0"):
        ExecutionParams(touch_standoff=0)
    with pytest.raises(Exception, match="localise_by_touch must be true or false"):
        ExecutionParams(localise_by_touch=1)


# --- the touches as finger moves (drakegrasp.execution.touch_plan) ---------------------------------


@pytest.fixture(scope="module", params=["part1", "part2", "part3"])
def executable(request):
    from test_execution import facts_for, planned, tip_for

    from drakegrasp.execution.plan import plan_execution

    name = request.param
    grasps, part_material, height_at = planned(name)
    plan = plan_execution(grasps, part_material, facts_for(name), tip_for(name), height_at, PARAMS)
    return name, plan, part_material, height_at


def test_every_site_is_touched_once_by_a_finger_in_reach_with_the_fingers_kept_apart(executable):
    from drakegrasp.execution.palm import to_palm
    from drakegrasp.hardware import hand

    name, plan, _, _ = executable
    touches = plan.touches
    assert plan.executable and touches.planned, touches.reason
    assert sorted(k for r in touches.rounds for k in r) == list(range(PARAMS.touch_count))
    assert len(touches.rounds[0]) == 3 and {touches.fingers[k].finger for k in touches.rounds[0]} == {1, 2, 3}
    assert all(len(r) == 1 for r in touches.rounds[1:])
    reach = np.asarray(hand.FINGER_REACH_XY) - PARAMS.joint_margin
    for site, f in zip(touches.sites, touches.fingers):
        p_H = to_palm(np.array(list(f.positions().values())), plan.palm.X_TH)
        assert np.all(np.abs(p_H[:, :2]) <= reach + 1e-12)
        assert np.allclose(f.drop[:2], site.start) and np.allclose(f.approach[:2], site.start)
        end = np.asarray(site.start) - 2 * PARAMS.touch_standoff * np.asarray(site.normal)
        assert np.allclose(f.grasp[:2], end)  # the guarded move's end, twice the standoff on
    gap = 2 * 3.3e-3 + PARAMS.fingertip_clearance if name != "part3" else 2 * 6.4e-3 + PARAMS.fingertip_clearance
    first = [touches.fingers[k] for k in touches.rounds[0]]
    moves = [shapely.LineString([f.drop[:2], f.grasp[:2]]) for f in first]
    assert min(a.distance(b) for i, a in enumerate(moves) for b in moves[i + 1:]) >= gap
    assert touches.return_order and sorted(f for g in touches.return_order for f in g) == [1, 2, 3]


def test_the_corrected_grasp_is_the_planned_one_carried_by_the_correction(executable):
    from test_execution import tip_for

    from drakegrasp.execution.touch_plan import corrected_plan

    name, plan, part_material, height_at = executable
    c = touch.Correction(1.2e-3, -0.8e-3, 0.004, 0.002, tuple(np.asarray(part_material.centroid.coords[0])), 4, 0.0)
    localisation = touch.Localisation([], [], 1.0, "shift, turn and scale", c)
    fingers, why = corrected_plan(plan.fingers, localisation, plan.palm.X_TH, tip_for(name), PARAMS)
    assert fingers is not None, why
    assert [f.finger for f in fingers] == [f.finger for f in plan.fingers]
    for before, after in zip(plan.fingers, fingers):
        assert np.allclose(after.contact_T, touch.corrected_points([before.contact_T], c)[0], atol=1e-12)
        assert np.allclose(after.normal_T, touch.corrected_vectors([before.normal_T], c)[0], atol=1e-12)
        for name in ("probe", "drop", "approach", "grasp"):
            assert np.allclose(getattr(after, name)[:2], touch.corrected_points([getattr(before, name)[:2]], c)[0])
            assert getattr(after, name)[2] == getattr(before, name)[2]
        assert after.height_estimate == before.height_estimate and after.push == before.push
    far = touch.Correction(0.2, 0.0, 0.0, 0.0, c.centre, 4, 0.0)  # 200 mm: out of the fingers' reach
    assert corrected_plan(plan.fingers, touch.Localisation([], [], 1.0, "shift", far), plan.palm.X_TH,
                          tip_for(name), PARAMS)[0] is None


def test_without_touch_localisation_the_plan_has_no_touches():
    from test_execution import facts_for, planned, tip_for

    from drakegrasp.execution.plan import plan_execution

    grasps, part_material, height_at = planned("part2")
    plan = plan_execution(grasps, part_material, facts_for("part2"), tip_for("part2"), height_at,
                          replace(PARAMS, localise_by_touch=False))
    assert plan.executable and plan.touches is None and plan.to_dict()["touches"] is None


def test_fingers_go_back_one_at_a_time_where_their_paths_would_cross():
    from drakegrasp.execution.touch_plan import return_order

    gap = 8e-3
    waiting = {1: np.array([0.0, 0.0]), 2: np.array([0.1, 0.0])}
    assert return_order(waiting, {1: np.array([0.0, 0.1]), 2: np.array([0.1, 0.1])}, gap) == [[1, 2]]
    crossing = {1: np.array([0.1, 0.1]), 2: np.array([0.0, 0.1])}
    assert return_order(waiting, crossing, gap) in ([[1], [2]], [[2], [1]])
    blocked = {1: np.array([0.2, 0.0]), 2: np.array([-0.1, 0.0])}  # each must pass where the other waits
    assert return_order(waiting, blocked, gap) is None


def _straight_places_one_by_one(ring, material, params):
    """The readable form of touch._straight_places: each place on its own."""
    margin, length = params.touch_edge_margin, ring.length
    coords = np.asarray(ring.coords)[:-1]
    points, normals = [], []
    for s in np.arange(0.0, length, params.touch_site_spacing):
        along = np.array([ring.interpolate((s + u) % length).coords[0]
                          for u in np.linspace(-margin, margin, touch.EDGE_SAMPLES)])
        p = along[touch.EDGE_SAMPLES // 2]
        mean = along.mean(axis=0)
        vt = np.linalg.svd(along - mean, full_matrices=False)[2]
        tangent = vt[0] if np.dot(vt[0], along[-1] - along[0]) > 0 else -vt[0]
        near = coords[np.linalg.norm(coords - p, axis=1) <= margin]
        offsets = np.concatenate([(along - mean) @ vt[1], (near - mean) @ vt[1]])
        normal = np.array([tangent[1], -tangent[0]])
        if np.ptp(offsets) <= params.touch_flatness and np.linalg.norm(along[-1] - along[0]) >= 1.5 * margin \
                and not material.contains(shapely.Point(p + 1e-4 * normal)):
            points.append(p)
            normals.append(normal)
    return np.array(points), np.array(normals)


@pytest.mark.parametrize("name", ["part1", "part3", "square-2", "plate-holes"])
def test_the_straight_places_are_those_found_one_by_one(name):
    believed = material(name)
    ring = touch._outer_ring(believed)
    fast, slow = touch._straight_places(ring, believed, PARAMS), _straight_places_one_by_one(ring, believed, PARAMS)
    assert len(fast[0]) == len(slow[0]) > 0
    assert np.allclose(fast[0], slow[0], atol=1e-12) and np.allclose(fast[1], slow[1], atol=1e-9)


def test_a_suite_takes_touch_as_a_switch_and_names_a_bad_value(tmp_path):
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.suites.report import describe_case
    from drakegrasp.suites.spec import load_suite

    path = tmp_path / "s.yaml"
    path.write_text("name: s\nseed: 1\ncases:\n  - part: part1\n    settings: {touch: false}\n")
    assert load_suite(str(path)).runs[0].settings == {"touch": False}
    assert describe_case({"part": "part1", "settings": {"touch": False}}).endswith("touches off")
    path.write_text("name: s\nseed: 1\ncases:\n  - part: part1\n    settings: {touch: 0}\n")
    with pytest.raises(InvalidParameterError, match="touch must be true or false, got 0"):
        load_suite(str(path))


def test_a_light_part_is_touched_more_lightly_and_slowly_and_one_too_light_is_not_touched():
    from drakegrasp.execution.touch_plan import GRAVITY, plan_touches, too_light_to_touch, touch_force_for, \
        touch_speed_for

    # a heavy part is touched at touch_force and touch_speed; square-2's 4.5 g at a fifth of its weight,
    # at the speed whose overshoot is that force again
    assert too_light_to_touch(0.6, PARAMS) == "" and touch_force_for(0.6, PARAMS) == PARAMS.touch_force
    assert touch_speed_for(PARAMS.touch_force, PARAMS) == PARAMS.touch_speed
    light = touch_force_for(0.0045, PARAMS)
    assert light == pytest.approx(0.2 * 0.0045 * GRAVITY) and too_light_to_touch(0.0045, PARAMS) == ""
    assert touch_speed_for(light, PARAMS) == pytest.approx(light / PARAMS.touch_overshoot)
    assert touch_speed_for(light, PARAMS) < PARAMS.touch_speed
    why = too_light_to_touch(0.0005, PARAMS)
    assert why == ("the part weighs 0.5 g: a touch at 0.2 of its weight would be under the least touch force "
                   "of 2 mN (touches need 1 g or more)")
    from test_execution import facts_for, planned, tip_for

    _, part_material, height_at = planned("square-1")
    touches = plan_touches(part_material, replace(facts_for("square-1"), mass=0.0045), tip_for("square-1"),
                           height_at, PARAMS)
    assert touches.fingers and not touches.reason, touches.reason
    assert touches.force == pytest.approx(light) and touches.speed == pytest.approx(light / 10.0)
    touches = plan_touches(part_material, replace(facts_for("square-1"), mass=0.0005), tip_for("square-1"),
                           height_at, PARAMS)
    assert not touches.planned and touches.reason == why
