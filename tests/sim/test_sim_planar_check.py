"""The planar check in Drake: best grasps hold, a sliding grasp escapes, planner and simulation agree.

Each part's check (plant, scene graph, disturbance source) is built once per module and serves
every grasp of that part.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from drakegrasp.inputs import load_planning_input
from drakegrasp.planning import plan
from drakegrasp.verification.agreement import Agreement
from drakegrasp.verification.contacts import contacts_verdict
from drakegrasp.verification.planar_params import PlanarCheckParams
from drakegrasp.verification.ranking import ranked
from drakegrasp.verification.sampling import sample
from drakegrasp.verification.verdict import VerifiedGrasp

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def setups():
    """``get(name, scale=1.0)``: (planning input, plan result, PlanarCheck), built once."""
    from drakegrasp.sim.planar_check import PlanarCheck, part_body

    built = {}

    def get(name: str, scale: float = 1.0):
        if (name, scale) not in built:
            inp = load_planning_input(example=name, scale=scale)
            result = plan(inp.model, inp.planner_params)
            check = PlanarCheck(part_body(inp.model, inp.example), inp.planner_params.finger_radius,
                                inp.planner_params.n_fingers, PlanarCheckParams())
            built[(name, scale)] = (inp, result, check)
        return built[(name, scale)]

    return get


@pytest.mark.parametrize("name", ["square-1", "square-2", "square-3", "triangle"])
def test_the_best_grasp_is_immobilized(setups, name):
    inp, result, check = setups(name)
    geometry, planner = ranked(result, 1)[0]
    v = check.check(geometry)
    assert planner.immobilizing and v.verdict == "immobilized", v.reasons
    assert len(v.disturbances) == 10 and v.fingers_kept_contact and v.escaped_during is None
    r_g = v.scales.radius_of_gyration
    assert max(d.peak_displacement for d in v.disturbances) < 0.25 * r_g
    assert max(d.peak_rotation for d in v.disturbances) < 0.1
    assert v.residual_displacement < 0.01 * r_g
    assert all(d.stiffness > 0 for d in v.disturbances) and v.stiffness > 0
    # the fingers push with about the preloads they were commanded to (series servo and contact)
    assert np.allclose(v.settle.finger_forces, v.scales.preloads, rtol=0.35)
    assert v.scales.force == pytest.approx(v.scales.mass * 10.0)
    assert v.scales.torque == pytest.approx(v.scales.force * r_g)


def test_two_fingers_on_one_side_of_the_plain_square_slide_away(setups):
    inp, result, check = setups("square-plain")
    geometry, planner = contacts_verdict(result, [0.005, 0.0, 0.015, 0.0, 0.010, 0.020])
    assert planner.verdict == "not a candidate" and "segment" in planner.reason
    v = check.check(geometry)
    # in equilibrium: settling neither moves nor turns it, every finger pushes
    assert v.settle.displacement < 1e-5 and v.settle.rotation < 1e-3 and v.settle.fingers_in_contact
    assert v.verdict == "mobile"
    slide = v.disturbances[0]  # the force along the side, +x
    assert slide.name == "force 0 deg"
    assert slide.peak_displacement > 2e-3 and slide.peak_rotation < 0.01  # millimetres, without turning
    assert slide.residual_displacement > 2e-3 or slide.escaped
    assert any("force 0 deg" in r for r in v.reasons)


def test_planner_and_simulation_agree_on_a_small_sample(setups):
    verified = []
    for name in ("square-1", "triangle"):
        inp, result, check = setups(name)
        for label, geometry, planner in sample(result, 4, seed=5):
            verified.append(VerifiedGrasp(f"{name} {label}", geometry, planner, check.check(geometry)))
    agreement = Agreement.of(verified, PlanarCheckParams(), ceva_tolerance=0.2)
    assert agreement.total == 16 and agreement.immobilizing_held + agreement.immobilizing_escaped == 8
    assert agreement.rate >= 0.9, agreement.disagreements
    assert all(d["reason"] for d in agreement.disagreements)


def test_a_scaled_part_is_meshed_in_memory_and_checked_alike(setups, tmp_path, monkeypatch):
    from drakegrasp.sim.planar_check import PlanarCheck, part_body

    monkeypatch.chdir(tmp_path)
    inp1, result1, check1 = setups("square-1")
    inp2 = load_planning_input(example="square-1", scale=2.0)
    body = part_body(inp2.model, inp2.example)
    assert body.sdf_url is None and body.obj.startswith("# square-1")
    assert body.mass_properties.mass == pytest.approx(8 * check1.mass, rel=1e-6)
    check2 = PlanarCheck(body, inp2.planner_params.finger_radius, 3)
    assert check2.time_unit == pytest.approx(math.sqrt(2) * check1.time_unit, rel=1e-6)
    result2 = plan(inp2.model, inp2.planner_params)
    (g1, _), (g2, _) = ranked(result1, 1)[0], ranked(result2, 1)[0]
    assert np.allclose(np.array(g2.contacts), 2 * np.array(g1.contacts))
    v1, v2 = check1.check(g1), check2.check(g2)
    assert v1.held and v2.held
    # the check of the scaled part is the scaled check: rotations alike, lengths doubled
    rot1 = max(d.peak_rotation for d in v1.disturbances)
    rot2 = max(d.peak_rotation for d in v2.disturbances)
    assert rot2 == pytest.approx(rot1, rel=0.2)
    assert os.listdir(tmp_path) == []  # no mesh file written


def test_the_disturbance_source_ramps_holds_and_releases():
    from pydrake.multibody.tree import BodyIndex

    from drakegrasp.sim.disturbance import DisturbanceSource, disturbance_schedule, wrench_at

    schedule = disturbance_schedule(1.0, 2.0, 0.5, 8, ramp=0.1, hold=0.2, rest=0.3)
    assert [d.name for d in schedule][:3] == ["force 0 deg", "force 45 deg", "force 90 deg"]
    assert [d.name for d in schedule][-2:] == ["torque +", "torque -"]
    assert schedule[1].start == pytest.approx(schedule[0].end) and schedule[0].end == pytest.approx(1.7)
    assert wrench_at(schedule, 0.99) == (0.0, 0.0, 0.0)
    assert wrench_at(schedule, 1.05) == pytest.approx((1.0, 0.0, 0.0))  # half way up the ramp
    assert wrench_at(schedule, 1.2) == pytest.approx((2.0, 0.0, 0.0))
    held = schedule[1].held_from + 0.05
    assert wrench_at(schedule, held) == pytest.approx((math.sqrt(2), math.sqrt(2), 0.0))
    assert wrench_at(schedule, schedule[-1].held_from + 0.01) == pytest.approx((0.0, 0.0, -0.5))
    source = DisturbanceSource(BodyIndex(3), [0.01, 0.02, 0.0], schedule)
    context = source.CreateDefaultContext()
    context.SetTime(1.2)
    (applied,) = source.get_output_port().Eval(context)
    assert int(applied.body_index) == 3 and np.allclose(applied.p_BoBq_B, [0.01, 0.02, 0.0])
    assert np.allclose(applied.F_Bq_W.translational(), [2.0, 0.0, 0.0])
    assert np.allclose(applied.F_Bq_W.rotational(), 0.0)
    assert source.end == pytest.approx(1.0 + 10 * 0.7)
