"""Execution planning, pure: six finger positions, palm placement, checks, fall-back to the next grasp."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.affinity

from drakegrasp.catalog import PARTS, get_example
from drakegrasp.catalog.bodies import part_prisms, top_height_at
from drakegrasp.execution.palm import PALM_ASSEMBLY_BOTTOM, X_FH, X_TM, finger_z_range, to_palm
from drakegrasp.execution.params import ExecutionParams, Fingertip, PartFacts
from drakegrasp.execution.plan import plan_execution
from drakegrasp.hardware import hand, puma
from drakegrasp.hardware.fingertips import FINGERTIP_RADIUS
from drakegrasp.inputs import load_planning_input
from drakegrasp.planning import plan, ranked_grasps

PARAMS = ExecutionParams()
#: Poses (x, y, yaw) of the parts on the table in these tests.
POSES = {"part1": (0.012, -0.004, 0.7), "part2": (-0.01, 0.006, -2.2), "part3": (0.0, 0.01, 2.9),
         "square-1": (0.004, -0.002, -0.9)}


def tip_for(name: str) -> Fingertip:
    tip = PARTS[name].fingertip if name in PARTS else "grooved"
    grooved = tip == "grooved"
    return Fingertip(tip, FINGERTIP_RADIUS[tip], hand.FINGERTIP_LENGTH,
                     hand.GROOVE_CENTER_HEIGHT if grooved else 0.0, hand.GROOVE_DEPTH if grooved else 0.0)


def facts_for(name: str) -> PartFacts:
    prisms, density = part_prisms(name)
    mass = density * sum(p.footprint.area * (p.z_top - p.z_bottom) for p in prisms)
    spec = PARTS.get(name)
    kind = spec.kind if spec is not None else "solid"
    return PartFacts(kind, spec.thickness if spec is not None else 0.0, mass, 0.35, get_example(name).height)


def planned(name: str):
    """The part's grasps (best first) in T at its test pose, its material in T and its true heights."""
    x, y, yaw = POSES[name]
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    t = np.array([x, y])
    inp = load_planning_input(example=name, finger_radius=tip_for(name).contact_radius(facts_for(name)))
    result = plan(inp.model, inp.planner_params)
    grasps = [(np.array([R @ f.contact + t for f in g.fingers]), np.array([R @ f.normal for f in g.fingers]))
              for g in ranked_grasps(result, 20)]
    material = shapely.affinity.translate(shapely.affinity.rotate(
        get_example(name).shape.polygon(1e-4), yaw, origin=(0, 0), use_radians=True), x, y)
    return grasps, material, (lambda p: top_height_at(name, R.T @ (np.asarray(p) - t)))


@pytest.fixture(scope="module", params=list(POSES))
def executed(request):
    name = request.param
    grasps, material, height_at = planned(name)
    tip, facts = tip_for(name), facts_for(name)
    return name, plan_execution(grasps, material, facts, tip, height_at, PARAMS), material, tip, facts, height_at


def test_a_grasp_of_every_part_can_be_executed(executed):
    name, ep, *_ = executed
    assert ep.executable, ep.reason
    assert len(ep.fingers) == 3 and sorted(f.finger for f in ep.fingers) == [1, 2, 3]
    assert ep.grasp_rank == len(ep.skipped)


def test_probe_points_lie_on_material_clear_of_edges_and_drop_points_beside_the_part(executed):
    name, ep, material, tip, facts, height_at = executed
    for f in ep.fingers:
        probe = shapely.Point(f.probe[:2])
        assert material.contains(probe.buffer(tip.radius + PARAMS.probe_margin - 1e-9))
        assert material.distance(shapely.Point(f.drop[:2])) >= tip.radius + PARAMS.drop_gap_min - 1e-9
        assert f.probe[2] == f.retract[2] == f.drop[2] >= facts.top + PARAMS.safe_clearance - 1e-12
        # the Grasp command: on the contact's normal, the contact radius minus the push from the edge
        offset = np.subtract(f.grasp[:2], f.contact_T)
        assert np.allclose(offset, (tip.contact_radius(facts) - f.push) * np.asarray(f.normal_T), atol=1e-12)
        assert f.approach[2] == f.grasp[2] >= PARAMS.table_clearance


def test_grasp_heights_follow_the_part_kind(executed):
    name, ep, material, tip, facts, height_at = executed
    for f in ep.fingers:
        if facts.kind == "sheet":  # the groove's middle on the sheet's middle, at the probe's level
            assert f.grasp[2] + tip.groove_center == pytest.approx(f.height_estimate - 0.5 * facts.thickness)
        else:
            assert f.grasp[2] == pytest.approx(max(PARAMS.table_clearance, 0.5 * f.height_estimate - 0.5 * tip.length))


def test_every_position_is_inside_the_joint_ranges_and_the_arm_reaches_the_palm(executed):
    name, ep, material, tip, facts, height_at = executed
    X_TH = ep.palm.X_TH
    lowest, highest = finger_z_range()
    for f in ep.fingers:
        for p in f.positions().values():
            p_H = to_palm(p, X_TH)[0]
            assert abs(p_H[0]) <= hand.FINGER_REACH_XY[0] - PARAMS.joint_margin + 1e-9
            assert abs(p_H[1]) <= hand.FINGER_REACH_XY[1] - PARAMS.joint_margin + 1e-9
        for name_ in ("probe", "approach"):
            z_H = to_palm(f.positions()[name_], X_TH)[0][2]
            assert lowest + PARAMS.joint_margin - 1e-9 <= z_H <= highest - PARAMS.joint_margin + 1e-9
    assert X_TH[2, 3] + PALM_ASSEMBLY_BOTTOM >= facts.top + PARAMS.palm_clearance - 1e-9
    X_MF = puma.flange_pose_in_mount(ep.palm.q_arm)
    np.testing.assert_allclose(X_TM() @ X_MF @ X_FH, X_TH, atol=1e-9)
    q = ep.hand_joint_positions("grasp")
    for i in range(1, 4):
        for value, (lo, hi) in zip(q[3 * (i - 1):3 * i], hand.finger_joint_limits(i)):
            assert lo <= value <= hi


def test_fingertips_stay_apart_at_the_grasp(executed):
    name, ep, material, tip, *_ = executed
    g = np.array([f.grasp[:2] for f in ep.fingers])
    gaps = [np.linalg.norm(g[i] - g[j]) for i in range(3) for j in range(i + 1, 3)]
    assert min(gaps) >= 2 * tip.radius + PARAMS.fingertip_clearance


def test_a_grasp_that_cannot_be_executed_gives_way_to_the_next_and_says_why():
    grasps, material, height_at = planned("part1")
    tip, facts = tip_for("part1"), facts_for("part1")
    # a contact on the edge of a hole narrower than the tip: no room for the tip beside it
    for hole in get_example("part1").shape.holes:
        radius = hole[0].radius
        if radius < tip.radius:
            center = np.asarray(hole[0].center)
            break
    x, y, yaw = POSES["part1"]
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    c = R @ (center + [radius, 0.0]) + [x, y]
    bad = (np.vstack([c, grasps[0][0][1:]]), np.vstack([R @ [-1.0, 0.0], grasps[0][1][1:]]))
    ep = plan_execution([bad] + grasps, material, facts, tip, height_at, PARAMS)
    assert ep.executable and ep.grasp_rank >= 1
    assert "contact 1" in ep.skipped[0]["reason"]


def test_no_executable_grasp_is_a_result_with_a_reason():
    grasps, material, height_at = planned("square-1")
    far = [(g[0] * 20.0, g[1]) for g in grasps[:3]]  # contacts spread wider than the hand reaches
    big = shapely.affinity.scale(material, 20.0, 20.0, origin=(0, 0))
    ep = plan_execution(far, big, facts_for("square-1"), tip_for("square-1"), lambda p: 0.005, PARAMS)
    assert not ep.executable and ep.palm is None and ep.fingers == []
    assert len(ep.skipped) == 3 and "reach" in ep.reason
    assert ep.to_dict()["executable"] is False


def test_bad_execution_parameters_are_refused():
    from drakegrasp.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="probe_speed"):
        ExecutionParams(probe_speed=0.0)
    with pytest.raises(InvalidParameterError, match="push_sheet"):
        ExecutionParams(push_sheet=float("nan"))
    with pytest.raises(InvalidParameterError, match="kind"):
        PartFacts("liquid", 0.0, 1.0, 0.3, 0.01)
    with pytest.raises(InvalidParameterError, match="probe_together"):
        ExecutionParams(probe_together=1)
    with pytest.raises(InvalidParameterError, match="lift_hold"):
        ExecutionParams(lift_hold=-0.1)


def test_fingers_probe_together_only_where_no_two_paths_come_close():
    """Paths from where each finger waits, to its probe point, to its Drop point: apart by at
    least 2 R + clearance allows probing together; a path that passes another finger's does not."""
    from types import SimpleNamespace

    from drakegrasp.sim.probing import can_probe_together

    R, clearance = 3e-3, 2e-3

    def finger(i, probe, drop):
        return SimpleNamespace(finger=i, probe=(*probe, 0.05), drop=(*drop, 0.05))

    start = {1: (-0.1, 0.0), 2: (0.1, 0.0), 3: (0.0, 0.1)}
    apart = [finger(1, (-0.05, 0.0), (-0.06, 0.0)), finger(2, (0.05, 0.0), (0.06, 0.0)),
             finger(3, (0.0, 0.05), (0.0, 0.06))]
    assert can_probe_together(apart, start, R, clearance)
    # finger 3's path straight down the table passes 7.9 mm from finger 1's probe point, just
    # inside the 8 mm gap; 8.1 mm is clear
    crossing = apart[:2] + [finger(3, (-0.05 + 0.0079, -0.02), (-0.05 + 0.0079, -0.03))]
    assert not can_probe_together(crossing, {**start, 3: (-0.05 + 0.0079, 0.1)}, R, clearance)
    clear = apart[:2] + [finger(3, (-0.05 + 0.0081, -0.02), (-0.05 + 0.0081, -0.03))]
    assert can_probe_together(clear, {**start, 3: (-0.05 + 0.0081, 0.1)}, R, clearance)


def test_a_grip_is_planned_at_the_fingertips_friction_or_the_hardwares_when_that_is_nearly_nil():
    """A negative control runs with the push of the real grasp: frictionless fingertips on a
    solid part plan the grip at the hardware's friction (not a push of metres), and say so."""
    from dataclasses import replace

    from drakegrasp.execution.positions import (GRIP_FRICTION, GRIP_GROOVE, GRIP_NOMINAL_FRICTION, grip_friction,
                                                push_and_force)

    solid, tip = facts_for("part3"), tip_for("part3")
    nominal = replace(solid, nominal_friction=0.4)
    assert grip_friction(nominal, tip, PARAMS) == (0.35, GRIP_FRICTION)
    frictionless = replace(nominal, friction=0.0)
    assert grip_friction(frictionless, tip, PARAMS) == (0.4, GRIP_NOMINAL_FRICTION)
    assert push_and_force(frictionless, tip, 3, PARAMS) == push_and_force(replace(nominal, friction=0.4), tip, 3, PARAMS)
    # with no nominal friction known, the documented minimum
    assert grip_friction(replace(solid, friction=0.0), tip, PARAMS) == (PARAMS.min_grip_friction,
                                                                        GRIP_NOMINAL_FRICTION)
    push, _ = push_and_force(replace(solid, friction=0.0), tip, 3, PARAMS)
    assert push < 0.05  # centimetres, not the metres dividing by a nil friction gives
    # a sheet in a grooved tip is held by the groove whatever the friction; in a plain tip by friction
    sheet = replace(facts_for("part2"), friction=0.0, nominal_friction=0.4)
    assert grip_friction(sheet, tip_for("part2"), PARAMS) == (None, GRIP_GROOVE)
    assert grip_friction(sheet, tip, PARAMS) == (0.4, GRIP_NOMINAL_FRICTION)


def test_frictionless_fingertips_on_a_solid_part_still_give_an_executable_plan_that_says_how_it_grips():
    grasps, material, height_at = planned("part3")
    from dataclasses import replace

    facts = replace(facts_for("part3"), friction=0.0, nominal_friction=0.4)
    ep = plan_execution(grasps, material, facts, tip_for("part3"), height_at, PARAMS)
    assert ep.executable, ep.reason
    grip = ep.to_dict()["grip"]
    assert grip == {"basis": "nominal friction", "friction": 0.4, "fingertip_friction": 0.0}
    normal = plan_execution(grasps, material, facts_for("part3"), tip_for("part3"), height_at, PARAMS)
    assert [f.to_dict() for f in ep.fingers] != [] and ep.grasp_rank == normal.grasp_rank
