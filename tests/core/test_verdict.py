"""The verification core: verdict rules, agreement counts, and what the planner says of given grasps.

No Drake here: the planar check's measurements are made up, so that each threshold is seen to
decide; the planner-side helpers run on the small examples.
"""

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from drakegrasp.errors import InvalidParameterError
from drakegrasp.inputs import load_planning_input
from drakegrasp.planning import plan
from drakegrasp.verification.agreement import Agreement
from drakegrasp.verification.contacts import contacts_verdict
from drakegrasp.verification.planar_params import PlanarCheckParams
from drakegrasp.verification.ranking import ranked
from drakegrasp.verification.sampling import sample
from drakegrasp.verification.verdict import (IMMOBILIZED, MOBILE, DisturbanceMetrics, GraspGeometry, LoadScales,
                                             PlanarVerdict, PlannerVerdict, SettleMetrics, VerifiedGrasp, judge)

R_G = 8e-3
SCALES = LoadScales(mass=5e-3, inertia_zz=3.2e-7, radius_of_gyration=R_G, force=0.05, torque=4e-4,
                    time_unit=0.028, time_step=0.0028, preloads=(0.5, 0.2, 0.5), modulus=1e6,
                    servo_stiffness=1e4, equilibrium_residual=0.01)


def _load(name="force 0 deg", kind="force", **changes) -> DisturbanceMetrics:
    base = DisturbanceMetrics(name=name, kind=kind, direction=0.0, magnitude=0.05, peak_displacement=0.05 * R_G,
                              peak_rotation=0.02, residual_displacement=0.001 * R_G, residual_rotation=0.001,
                              stiffness=1e3 if kind == "force" else 0.02, min_force_fractions=(0.9, 0.8, 0.9),
                              kept_contact=True)
    return replace(base, **changes)


def _loads(**changes):
    forces = [_load(f"force {45 * k} deg", direction=math.radians(45 * k)) for k in range(8)]
    torques = [_load("torque +", "torque", direction=1.0), _load("torque -", "torque", direction=-1.0)]
    out = forces + torques
    out[3] = replace(out[3], **changes)
    return out


SETTLED = SettleMetrics(displacement=0.005 * R_G, rotation=0.003, finger_forces=(0.5, 0.2, 0.5),
                        fingers_in_contact=True)


def test_default_params_are_valid_and_say_their_units():
    p = PlanarCheckParams()
    d = p.to_dict()
    assert d["disturbance_acceleration"] == 10.0 and d["n_force_directions"] >= 8
    json.dumps(d)
    import inspect

    source = inspect.getsource(PlanarCheckParams)
    for name in d:  # every field has a docstring right after it
        assert f"{name}:" in source and source.split(f"    {name}:")[1].split("\n")[1].strip().startswith('"""'), name


@pytest.mark.parametrize("field, value", [("grip_ratio", 0.0), ("time_step", -1.0), ("max_rotation", math.nan),
                                          ("n_force_directions", 3), ("density", -2.0), ("part_damping", -1.0),
                                          ("time_step", 0.9)])
def test_bad_params_name_the_field(field, value):
    with pytest.raises(InvalidParameterError, match=field):
        PlanarCheckParams(**{field: value})


def test_within_every_threshold_is_immobilized():
    verdict, reasons = judge(SETTLED, _loads(), SCALES, PlanarCheckParams(), n_expected=10, residual=(1e-6, 1e-4))
    assert verdict == IMMOBILIZED and reasons == ()


@pytest.mark.parametrize("changes, needle", [
    ({"peak_displacement": 0.3 * R_G}, "displacement"),
    ({"peak_rotation": 0.2}, "rotation"),
    ({"residual_displacement": 0.06 * R_G}, "after the release"),
    ({"kept_contact": False}, "lost contact"),
    ({"escaped": True}, "escaped"),
])
def test_each_disturbance_threshold_decides(changes, needle):
    verdict, reasons = judge(SETTLED, _loads(**changes), SCALES, PlanarCheckParams(), n_expected=10,
                             residual=(0.0, 0.0))
    assert verdict == MOBILE and any(needle in r for r in reasons), reasons


def test_settling_and_final_residual_decide():
    p = PlanarCheckParams()
    moved = replace(SETTLED, displacement=0.04 * R_G)
    assert judge(moved, _loads(), SCALES, p, residual=(0.0, 0.0))[0] == MOBILE
    turned = replace(SETTLED, rotation=0.03)
    assert judge(turned, _loads(), SCALES, p, residual=(0.0, 0.0))[0] == MOBILE
    no_contact = replace(SETTLED, fingers_in_contact=False)
    assert "no contact" in judge(no_contact, _loads(), SCALES, p)[1][0]
    assert judge(no_contact, _loads(), SCALES, replace(p, require_contact=False))[0] == IMMOBILIZED
    verdict, reasons = judge(SETTLED, _loads(), SCALES, p, residual=(0.02 * R_G, 0.0))
    assert verdict == MOBILE and "last release" in reasons[0]
    verdict, reasons = judge(SETTLED, [], SCALES, p, escaped_settling=True)
    assert verdict == MOBILE and "escaped while settling" in reasons[0]
    assert judge(SETTLED, _loads()[:4], SCALES, p, n_expected=10)[0] == MOBILE


def _verdict(held: bool, stiffness: float = 1e3) -> PlanarVerdict:
    loads = [replace(d, stiffness=stiffness if d.kind == "force" else stiffness * R_G ** 2) for d in _loads()]
    return PlanarVerdict(IMMOBILIZED if held else MOBILE, () if held else ("force 0 deg: a finger lost contact",),
                         SETTLED, tuple(loads), SCALES, 0.0, 0.0, None, 0.1, 0.2)


GEOMETRY = GraspGeometry.of([[0, 0], [1e-2, 0], [0, 1e-2]], [[0, -1e-3], [1e-2, -1e-3], [-1e-3, 1e-2]],
                            [[0, -1], [0, -1], [-1, 0]], [0, 0, 1])


def test_agreement_counts_rate_matrix_and_correlation():
    imm = lambda lam: PlannerVerdict("immobilizing", type="outside-in", lambda_mean=lam, ceva_residual=0.1)
    rej = PlannerVerdict("rejected", failed_step="step4", ceva_residual=0.21)
    verified = [VerifiedGrasp(f"imm {i}", GEOMETRY, imm(0.1 * (i + 1)), _verdict(True, 1e3 * (i + 1)))
                for i in range(4)]
    verified += [VerifiedGrasp("imm escaped", GEOMETRY, imm(0.3), _verdict(False)),
                 VerifiedGrasp("rej held", GEOMETRY, rej, _verdict(True)),
                 VerifiedGrasp("rej escaped", GEOMETRY, rej, _verdict(False))]
    a = Agreement.of(verified, PlanarCheckParams(), ceva_tolerance=0.2)
    assert (a.immobilizing_held, a.immobilizing_escaped, a.rejected_held, a.rejected_escaped) == (4, 1, 1, 1)
    assert a.rate == pytest.approx(5 / 7)
    assert a.confusion_matrix().tolist() == [[4, 1], [1, 1]]
    assert [d["label"] for d in a.disagreements] == ["imm escaped", "rej held"]
    assert "near the tolerance" in a.disagreements[1]["reason"] and a.disagreements[0]["reason"]
    assert a.stiffness_rank_correlation == pytest.approx(1.0) and a.n_correlated == 4
    out = json.loads(json.dumps(a.to_dict()))
    assert out["rate"] == pytest.approx(5 / 7) and out["confusion_matrix"] == [[4, 1], [1, 1]]
    assert Agreement.of([]).rate is None


def test_verdicts_are_json_that_carries_every_measurement_and_the_derived_figures():
    """The JSON of a verified grasp holds each disturbance's own measurements (not a default or a
    neighbour's), the grasp as given, and the figures derived from them: agreement, held_by and
    the stiffness means."""
    loads = [replace(d, stiffness=(1e3 if d.kind == "force" else 1e3 * R_G ** 2) * (1 + k / 10),
                     peak_displacement=(k + 1) * 1e-5) for k, d in enumerate(_loads())]
    held = replace(_verdict(True), disturbances=tuple(loads))
    for planner, simulation, friction, agrees, held_by in [
            ("immobilizing", held, None, True, "geometry"),
            ("rejected", held, None, False, "geometry"),
            ("immobilizing", _verdict(False), _verdict(True), False, "friction"),
            ("rejected", _verdict(False), _verdict(False), True, "nothing")]:
        v = VerifiedGrasp("best", GEOMETRY, PlannerVerdict(planner, lambda_mean=0.2), simulation, friction)
        out = json.loads(json.dumps(v.to_dict()))
        assert (out["agrees"], out["held_by"]) == (agrees, held_by), planner
        assert out["simulation"]["verdict"] == simulation.verdict and out["planner"]["verdict"] == planner
        assert out["grasp"]["contacts"] == [list(c) for c in GEOMETRY.contacts]
        assert out["grasp"]["normals"] == [list(n) for n in GEOMETRY.normals]
    out = json.loads(json.dumps(VerifiedGrasp("best", GEOMETRY, PlannerVerdict("immobilizing"), held).to_dict()))
    got = out["simulation"]["disturbances"]
    assert [(d["name"], d["stiffness"], d["peak_displacement"]) for d in got] == \
        [(d.name, d.stiffness, d.peak_displacement) for d in loads]
    forces = [d.stiffness for d in loads if d.kind == "force"]
    assert out["simulation"]["translational_stiffness"] == pytest.approx(math.prod(forces) ** (1 / len(forces)))
    assert out["simulation"]["stiffness"] == pytest.approx(
        math.prod(d.stiffness if d.kind == "force" else d.stiffness / R_G ** 2 for d in loads) ** (1 / len(loads)))


@pytest.fixture(scope="module")
def plans():
    out = {}
    for name in ("square-1", "square-plain", "plate-holes"):
        inp = load_planning_input(example=name)
        out[name] = plan(inp.model, inp.planner_params)
    return out


def test_ranked_starts_with_the_planners_best(plans):
    result = plans["square-1"]
    grasps = ranked(result)
    assert len(grasps) == result.n_immobilizing
    best_geometry, best = grasps[0]
    assert np.allclose(best_geometry.contacts, [f.contact for f in result.best.fingers])
    assert best.quality == pytest.approx(result.best.quality)
    qualities = [v.quality for _, v in grasps[1:]]
    assert qualities == sorted(qualities, reverse=True)
    assert ranked(plans["square-plain"]) == []


def test_contacts_get_the_planners_own_verdict(plans):
    result = plans["square-1"]
    off = [np.add(f.contact, 2e-4 * np.asarray(f.normal)) for f in result.best.fingers]  # off the edge
    geometry, verdict = contacts_verdict(result, np.ravel(off))  # and carried back onto it
    assert verdict.verdict == "immobilizing" and verdict.type == "outside-in"
    assert np.allclose(geometry.contacts, [f.contact for f in result.best.fingers], atol=2.1e-4)
    assert max(verdict.contact_offsets) == pytest.approx(2e-4, rel=1e-6)
    geometry, verdict = contacts_verdict(plans["square-plain"], [0.005, 0.0, 0.015, 0.0, 0.010, 0.020])
    assert verdict.verdict == "not a candidate" and "two fingers on segment" in verdict.reason
    assert np.allclose(geometry.normals, [[0, -1], [0, -1], [0, 1]], atol=1e-12)
    _, verdict = contacts_verdict(plans["square-plain"], [0.005, 0.0, 0.020, 0.01, 0.010, 0.020])
    assert verdict.verdict == "rejected" and verdict.failed_step in ("step1", "step2", "step3", "step4")
    with pytest.raises(InvalidParameterError, match="6 numbers"):
        contacts_verdict(result, [0.0, 0.0, 0.01, 0.0])


def test_sample_is_seeded_and_spread_over_the_rejecting_steps(plans):
    result = plans["square-1"]
    a, b = sample(result, 4, seed=3), sample(result, 4, seed=3)
    assert [x[0] for x in a] == [x[0] for x in b]
    assert all(np.allclose(x[1].contacts, y[1].contacts) for x, y in zip(a, b))
    immobilizing = [x for x in a if x[2].immobilizing]
    rejected = [x for x in a if not x[2].immobilizing]
    assert len(immobilizing) == 4 and len(rejected) == 4
    assert {x[2].failed_step for x in rejected} == {"step1", "step2", "step3", "step4"}  # all four reject some
    for label, geometry, verdict in rejected:  # the planner's own check agrees on each drawn candidate
        _, again = contacts_verdict(result, geometry.contacts)
        assert again.verdict == "rejected" and again.failed_step == verdict.failed_step, label
    assert [x[0] for x in sample(result, 4, seed=4)] != [] and \
        [tuple(x[1].contacts) for x in sample(result, 4, seed=4)] != [tuple(x[1].contacts) for x in a]
    with pytest.raises(InvalidParameterError):
        sample(result, 0)


def test_the_verification_core_does_not_load_drake():
    code = ("import sys, drakegrasp.verification.agreement, drakegrasp.verification.planar_params, "
            "drakegrasp.verification.selection, drakegrasp.verification.verdict; print('pydrake' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
