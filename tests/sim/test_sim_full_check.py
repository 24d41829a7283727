"""The full check: the executed grasp lifted, loaded in and out of the plane, and shaken.

The issue's targets: the best grasps of part1, part2 and part3 hold, part1 and part2 (sheet
parts in grooved fingertips) out of the plane with frictionless fingertips; a grasp loaded past
what it holds is found mobile. The runs are conftest's ``full_checked``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytestmark = pytest.mark.sim

PARTS = ("part1", "part2", "part3")


@pytest.mark.parametrize("part", PARTS)
def test_the_best_grasp_of_each_part_holds_when_lifted_loaded_and_shaken(full_checked, part):
    from drakegrasp.sim.full_check import part_kind
    from drakegrasp.verification.full import FullCheckParams

    checked = full_checked(part)
    v, p = checked.verdict, FullCheckParams()
    assert v.verdict == "immobilized", v.reasons
    assert v.lifted and v.fingertip_friction == (0.0 if part_kind(part) == "sheet" else None)
    kinds = [ph.kind for ph in v.phases]
    assert kinds.count("force") == p.n_force_directions and kinds.count("torque") == 2
    assert kinds.count("vertical force") == 2 and kinds.count("tilt") == 4 and kinds[-1] == "shake"
    for ph in v.phases:
        assert ph.peak_displacement <= p.max_displacement and ph.peak_tilt <= p.max_tilt, ph
        assert ph.kept_contact and not ph.escaped, ph
        assert ph.slip_displacement <= p.max_release_displacement, ph
    assert v.residual_displacement <= p.max_residual_displacement


@pytest.mark.parametrize("part", PARTS)
def test_every_load_moves_the_part_its_own_way(full_checked, part):
    """The loads are applied where and as they are meant: under each one the part gives way along
    it (a positive stiffness), and the in-plane forces move it in the plane more than out of it."""
    v = full_checked(part).verdict
    for ph in v.phases:
        if ph.kind != "shake":
            assert ph.stiffness > 0, ph
    in_plane = [ph for ph in v.phases if ph.kind == "force"]
    assert all(ph.peak_vertical < ph.peak_displacement for ph in in_plane)
    assert v.force == pytest.approx(v.mass * 2.5) and v.tilt_moment == pytest.approx(v.vertical_force * v.radius_of_gyration)


def test_the_json_has_the_out_of_plane_metrics(full_checked):
    d = json.loads(json.dumps(full_checked("part1").to_dict()))
    s = d["simulation"]
    assert s["verdict"] == "immobilized" and s["fingertip_friction"] == 0.0
    assert 0 < s["out_of_plane"]["peak_displacement"] <= d["check_params"]["max_displacement"]
    assert 0 < s["out_of_plane"]["peak_tilt"] <= d["check_params"]["max_tilt"]
    assert {p["name"] for p in s["phases"]} >= {"force up", "force down", "tilt about x", "tilt about -y", "shake"}
    assert d["execution"]["outcome"]["lifted"] is True


def test_a_grasp_loaded_past_what_it_holds_is_found_mobile():
    """The check can fail: part2's best grasp, one finger of which carries a sixth of the squeeze,
    holds the cell's handling loads but not four times as much in the plane (1 g): that finger
    lets go and the sheet leaves its grooves."""
    from drakegrasp.cell.scenario import Scenario
    from drakegrasp.sim.full_check import full_check
    from drakegrasp.verification.full import FullCheckParams

    v = full_check(Scenario(part="part2"), FullCheckParams(disturbance_acceleration=10.0)).verdict
    assert v.lifted and v.verdict == "mobile", v.reasons
    assert v.escaped_during is not None and v.escaped_during.startswith("force"), v.escaped_during
    assert not v.phases[-1].kept_contact


def test_out_of_plane_schedule_is_ramped_held_and_released():
    from drakegrasp.sim.disturbance import out_of_plane_schedule, spatial_wrench_at

    schedule = out_of_plane_schedule(1.0, 3.0, 0.2, ramp=0.1, hold=0.2, rest=0.1)
    assert [d.name for d in schedule] == ["force up", "force down", "tilt about x", "tilt about -x",
                                          "tilt about y", "tilt about -y"]
    held = lambda d: spatial_wrench_at(schedule, d.held_from + 0.01)  # noqa: E731
    np.testing.assert_allclose(held(schedule[0]), [0, 0, 0, 0, 0, 3.0])
    np.testing.assert_allclose(held(schedule[1]), [0, 0, 0, 0, 0, -3.0])
    np.testing.assert_allclose(held(schedule[3]), [-0.2, 0, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(held(schedule[4]), [0, 0.2, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(spatial_wrench_at(schedule, schedule[0].start + 0.05), [0, 0, 0, 0, 0, 1.5])
    assert not spatial_wrench_at(schedule, schedule[-1].end).any()
    assert all(a.end == pytest.approx(b.start) for a, b in zip(schedule, schedule[1:]))
    assert schedule[2].magnitude == pytest.approx(0.2) and math.isclose(schedule[0].magnitude, 3.0)


def test_a_scenario_sets_the_fingertips_friction(make_cached_station):
    from drakegrasp.cell.scenario import Scenario

    station = make_cached_station(Scenario(part="square-1", fingertip_friction=0.0))
    context = station.CreateDefaultContext()
    inspector = station.GetOutputPort("query_object").Eval(context).inspector()
    plant, cell = station.cell.plant, station.cell
    for i in (1, 2, 3):
        for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", cell.hand)):
            friction = inspector.GetProximityProperties(g).GetProperty("material", "coulomb_friction")
            assert friction.static_friction() == 0.0 and friction.dynamic_friction() == 0.0
    palm = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("palm", cell.hand))[0]
    assert inspector.GetProximityProperties(palm).GetProperty("material", "coulomb_friction").static_friction() > 0
