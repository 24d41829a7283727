"""The full check's parameters and judgement (pure: no simulation)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from drakegrasp.errors import InvalidParameterError
from drakegrasp.verification.full import FullCheckParams, PhaseMetrics, judge_full

PARAMS = FullCheckParams()


def phase(name="force 0 deg", kind="force", **changes) -> PhaseMetrics:
    base = PhaseMetrics(name, kind, 0.0, 1.0, peak_displacement=0.1e-3, peak_rotation=1e-3, peak_tilt=1e-3,
                        peak_vertical=0.01e-3, residual_displacement=0.01e-3, residual_angle=1e-4,
                        stiffness=1e4, min_force_fractions=(0.9, 0.8, 0.95), kept_contact=True)
    return replace(base, **changes)


def phases(**changes):
    return [phase(**changes)] + [phase(f"force {k}", kind="force") for k in range(1, 4)]


def test_a_part_within_every_limit_is_immobilized():
    assert judge_full(0.01e-3, phases(), PARAMS, 4, (0.05e-3, 1e-3)) == ("immobilized", ())


@pytest.mark.parametrize("field, value, needle", [
    ("peak_displacement", 2.5e-3, "displacement 2.5 mm"),
    ("peak_rotation", 0.06, "rotation 0.06 rad"),
    ("peak_tilt", 0.07, "tilt 0.07 rad"),
    ("slip_displacement", 0.6e-3, "left the part 0.6 mm further away"),
    ("slip_angle", 0.02, "turned by 0.02 rad more"),
    ("kept_contact", False, "a finger lost contact"),
    ("escaped", True, "the part was lost"),
])
def test_each_limit_passed_makes_the_part_mobile_and_says_why(field, value, needle):
    verdict, reasons = judge_full(0.01e-3, phases(**{field: value}), PARAMS, 4, (0.05e-3, 1e-3))
    assert verdict == "mobile" and len(reasons) == 1 and needle in reasons[0] and "force 0 deg" in reasons[0]


def test_settling_drift_the_final_residual_and_missing_loads_are_judged():
    assert "drifted 0.4 mm" in judge_full(0.4e-3, phases(), PARAMS, 4, (0.0, 0.0))[1][0]
    assert "at the end the part stayed 1.2 mm" in judge_full(0.0, phases(), PARAMS, 4, (1.2e-3, 0.0))[1][0]
    assert judge_full(0.0, phases(residual_displacement=0.7e-3), PARAMS, 4, (0.7e-3, 0.0))[0] == "immobilized"
    assert judge_full(0.0, phases(), PARAMS, 5, (0.0, 0.0)) == ("mobile", ("the loads did not all run",))


@pytest.mark.parametrize("field, value", [("disturbance_acceleration", 0.0), ("load_hold", -1.0),
                                          ("max_tilt", float("nan")), ("shake_cycles", 1),
                                          ("n_force_directions", 3.0), ("min_contact_force", 1.0),
                                          ("sheet_fingertip_friction", -0.1), ("escape_displacement", True)])
def test_bad_parameters_are_refused_by_name(field, value):
    with pytest.raises(InvalidParameterError, match=field):
        FullCheckParams(**{field: value})


def test_the_fingertip_friction_follows_the_parts_kind():
    p = FullCheckParams(sheet_fingertip_friction=0.0, solid_fingertip_friction=0.4)
    assert p.fingertip_friction("sheet") == 0.0 and p.fingertip_friction("solid") == 0.4
    assert FullCheckParams().fingertip_friction("solid") is None


def test_phase_durations_scale_with_the_parts_period_above_their_floors():
    p = FullCheckParams()
    light = p.durations(0.009)  # a sheet part on the finger servos
    heavy = p.durations(0.025)  # part3
    assert light == (p.min_settle_time, p.min_load_ramp, p.min_load_hold, p.min_rest_time)
    assert heavy == pytest.approx((0.35, 0.075, 0.1, 0.1))  # 10 T_n of settling is below its floor
    assert p.durations(0.05)[0] == pytest.approx(0.5)


@pytest.mark.parametrize("field, value", [("held_model", "arm"), ("margins", 1), ("held_time_step", 0.02),
                                          ("margin_ceiling", 0.1), ("margin_doubling", 0.0),
                                          ("friction_held_time_step", 0.011), ("lift_height", 0.001),
                                          ("lift_height", 0.5), ("lift_hold", -0.1), ("lift_hold", True)])
def test_bad_held_and_margin_parameters_are_refused_by_name(field, value):
    with pytest.raises(InvalidParameterError, match=field):
        FullCheckParams(**{field: value})


def test_why_a_part_was_not_lifted_is_read_from_the_lifts_record():
    from drakegrasp.verification.full import not_lifted_reason

    slid = {"time": 8.3, "down": 2.05e-3, "in_plane": 5e-6, "force_fractions": [0.99, 0.98, 0.97]}
    why = not_lifted_reason("not lifted 0.0 mm", slid, "nominal friction", 0.0, PARAMS)
    assert "nothing holds it out of the plane (frictionless fingertips and no groove)" in why and "2.05 mm down" in why
    assert "the grooves did not keep the edges" in not_lifted_reason("m", slid, "groove", 0.0, PARAMS)
    assert "friction was too low" in not_lifted_reason("m", slid, "friction", 0.2, PARAMS)
    let_go = dict(slid, force_fractions=[0.99, 0.0, 0.97])
    assert "finger 2 lost contact" in not_lifted_reason("m", let_go, "friction", 0.2, PARAMS)
    sideways = dict(slid, down=1e-4, in_plane=2.1e-3)
    assert "gave way in the plane" in not_lifted_reason("m", sideways, "groove", 0.0, PARAMS)
    assert not_lifted_reason("not lifted 1.0 mm", None, "groove", 0.0, PARAMS) == "not lifted: not lifted 1.0 mm"


def test_a_margin_ramp_rises_smoothly_to_the_nominal_load_then_doubles_up_to_its_ceiling():
    from drakegrasp.sim.margins import RampLoad, family_ramps, unmeasured

    ramp = RampLoad("force 0 deg", "force", 0.0, (1.0, 0.0), 0.0, 0.0, (0.0, 0.0), start=1.0, rise=0.1,
                    initial=0.25, doubling=0.2, ceiling=4.0, hold=0.1)
    assert ramp.level(1.0) == 0.0 and ramp.level(1.05) == pytest.approx(0.125)
    assert ramp.level(1.1) == pytest.approx(0.25) and ramp.level(1.3) == pytest.approx(0.5)
    assert ramp.at_ceiling == pytest.approx(1.1 + 4 * 0.2) and ramp.level(ramp.at_ceiling + 0.05) == 4.0
    assert ramp.end == pytest.approx(ramp.at_ceiling + 0.1)
    ramps = family_ramps(PARAMS, 0.1, 0.02)
    assert [len(ramps[f]) for f in ("in_plane_force", "torque", "vertical_force", "tilting_moment", "shake")] == \
        [PARAMS.n_force_directions, 2, 2, 4, 1]
    down = {name: wrench for name, _, _, wrench in ramps["vertical_force"]}
    assert down["force down"]["force_z"] == pytest.approx(-0.1 * 9.81)
    off = unmeasured(PARAMS, "the part was not held up")
    assert off["torque"]["unit"] == "m g r_g" and off["shake"]["not_measured"] == "the part was not held up"
    assert off["vertical_force"]["nominal"] == pytest.approx(PARAMS.out_of_plane_acceleration / 9.81)
