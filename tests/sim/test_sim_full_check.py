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
    # the cell lifts the part clear of the table, the check's own lift, not the execution's 80 mm
    from drakegrasp.verification.full import FullCheckParams

    assert d["execution"]["outcome"]["lift_height_m"] == pytest.approx(FullCheckParams().lift_height, rel=0.15)


def test_a_grasp_loaded_past_what_it_holds_is_found_mobile():
    """The check can fail: part2's best grasp holds the cell's handling loads (0.25 g) and, by its
    margins, 5.7 g in the plane before a finger lets go; at 10 g in the plane that finger lets go
    and the sheet leaves its grooves."""
    from drakegrasp.cell.scenario import Scenario
    from drakegrasp.sim.full_check import full_check
    from drakegrasp.verification.full import FullCheckParams

    v = full_check(Scenario(part="part2"), FullCheckParams(disturbance_acceleration=100.0, margins=False)).verdict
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


def test_the_margins_of_each_part_are_measured_and_the_grooves_hold_far_above_the_nominal_load(full_checked):
    """Every load family ramped up from the settled grasp: a capacity or above the ceiling, never
    below the nominal load the grasp held; part1's grooves hold it vertically at least ten times
    the nominal load (the sheet held at 60 m/s^2 and let go at 200 m/s^2 when tried by hand)."""
    from drakegrasp.verification.full import MARGIN_FAMILIES

    for part in PARTS:
        d = json.loads(json.dumps(full_checked(part).to_dict()))
        margins = d["simulation"]["margins"]
        assert set(margins) == set(MARGIN_FAMILIES), part
        for family, m in margins.items():
            assert m["unit"] == MARGIN_FAMILIES[family] and "not_measured" not in m, (part, family, m)
            if m["above_ceiling"]:
                assert m["capacity"] is None and all(r["failed_because"] is None for r in m["ramps"])
            else:
                assert math.isfinite(m["capacity"]) and m["failed_because"], (part, family, m)
                assert m["nominal"] <= m["capacity"] <= m["ceiling"], (part, family, m)
    vertical = full_checked("part1").verdict.margins["vertical_force"]
    assert vertical["above_ceiling"] or vertical["capacity"] >= 10 * vertical["nominal"], vertical


@pytest.mark.parametrize("part, fingertip", [("part3", None), ("part2", "plain")])
def test_frictionless_fingertips_with_nothing_to_hold_the_part_out_of_the_plane_drop_it(tmp_path, capsys, part,
                                                                                          fingertip):
    """The negative controls, from the command line: a solid part, or a sheet in plain tips, with
    frictionless fingertips is executed with the grip of the real grasp and falls out of the
    fingers as they lift, and the verdict says why."""
    from drakegrasp.cli import main

    scenario = tmp_path / "frictionless.yaml"
    scenario.write_text(f"part: {part}\nfingertip_friction: 0\n")
    argv = ["verify", "--scene", part, "--scenario", str(scenario), "--pose", "0.004", "-0.006", "1.1",
            "--check", "full", "--json"] + (["--fingertip", fingertip] if fingertip else [])
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    (v,) = out["verdicts"]
    s = v["simulation"]
    assert s["verdict"] == "mobile" and s["fingertip_friction"] == 0.0 and not s["lift"]["slip"] < 0.01, s
    assert s["grip"]["basis"] == "nominal friction" and s["grip"]["friction"] > 0.1
    assert "nothing holds it out of the plane" in s["reasons"][0], s["reasons"]
    assert out["execution"]["execution"]["grip"]["fingertip_friction"] == 0.0
