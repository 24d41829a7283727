"""The planner's steps beyond the paper: feasibility, the settled step 4 and the robust choice.

Each test checks the property from the geometry itself, so that switching the step off (its
parameter to 0) makes it fail.
"""

from dataclasses import replace

import numpy as np
import pytest

from drakegrasp.config import PlannerParams
from drakegrasp.inputs import load_planning_input
from drakegrasp.planning import plan, prepare
from drakegrasp.planning.feasibility import min_end_distance, min_gap_distance
from drakegrasp.planning.robustness import robustness
from drakegrasp.planning.settling import settle_arrays, settle_masks

DEFAULTS = PlannerParams()


@pytest.fixture(scope="module")
def plans():
    """(input, plan) of a few examples at the defaults, computed once."""
    out = {}
    for name in ("square-2", "triangle", "part2"):
        inp = load_planning_input(example=name)
        out[name] = (inp, plan(inp.model, inp.planner_params))
    return out


def _pairwise_min(g: np.ndarray) -> np.ndarray:
    """Least distance between two of each grasp's points, g (M, n, 2)."""
    d = np.linalg.norm(g[:, :, None, :] - g[:, None, :, :], axis=-1)
    d[:, np.arange(g.shape[1]), np.arange(g.shape[1])] = np.inf
    return d.min(axis=(1, 2))


def test_the_defaults_switch_every_new_step_on():
    assert DEFAULTS.finger_gap > 0 and DEFAULTS.segment_end_margin > 0
    assert DEFAULTS.equilibrium_test == "settled" and DEFAULTS.disturbance_ratio > 0
    assert DEFAULTS.robust_samples > 0 and 0 < DEFAULTS.robustness_threshold <= 1


@pytest.mark.parametrize("name", ["square-2", "triangle"])
def test_no_immobilizing_grasp_has_touching_finger_discs(plans, name):
    inp, result = plans[name]
    pts = result.context.points
    gaps = _pairwise_min(pts.g[result.immobilizing.points])
    assert gaps.min() >= min_gap_distance(inp.planner_params) * (1 - 1e-9)
    off = plan(inp.model, replace(inp.planner_params, finger_gap=0.0, robust_samples=0))
    close = _pairwise_min(off.context.points.g[off.immobilizing.points]) < min_gap_distance(inp.planner_params)
    # without the step, what it rejected goes on to the segment-end step; the extra grasps are the close ones
    assert off.n_immobilizing + off.rejected["segment_end"] == \
        result.n_immobilizing + result.rejected["finger_gap"] + result.rejected["segment_end"]
    assert close.sum() == off.n_immobilizing - result.n_immobilizing


def test_the_finger_gap_step_rejects_fingers_closer_than_its_gap():
    """At the default gap no example's grasp is rejected for it alone; a wide gap shows the step at work."""
    inp = load_planning_input(example="triangle")
    wide = replace(inp.planner_params, finger_gap=4.0, robust_samples=0)
    on, off = plan(inp.model, wide), plan(inp.model, replace(wide, finger_gap=0.0))
    assert on.rejected["finger_gap"] > 0 and on.n_immobilizing < off.n_immobilizing
    assert _pairwise_min(on.context.points.g[on.immobilizing.points]).min() >= min_gap_distance(wide) * (1 - 1e-9)
    assert (_pairwise_min(off.context.points.g[off.immobilizing.points]) < min_gap_distance(wide)).sum() == \
        off.n_immobilizing - on.n_immobilizing


def test_no_contact_of_an_immobilizing_grasp_is_near_its_segment_end(plans):
    inp, result = plans["part2"]
    assert result.rejected["segment_end"] > 0
    pts, params = result.context.points, inp.planner_params
    # each contact's arc length from its side's or arc's ends (0 and its length), read from the model
    model = result.context.model
    for rows in result.immobilizing.points[:: max(1, len(result.immobilizing) // 500)]:
        for r in rows:
            seg = model.segments[pts.segments[pts.segment_of_point[r]]]
            s = np.asarray(seg.arc_lengths)
            k = int(np.argmin(np.linalg.norm(np.asarray(seg.contacts) - pts.contacts[r], axis=1)))
            if abs(seg.primitive.length - 2 * np.pi * getattr(seg.primitive, "radius", np.inf)) < 1e-12:
                continue  # a full circle has no ends
            assert min(s[k], seg.primitive.length - s[k]) >= min_end_distance(params) * (1 - 1e-9)
    off = plan(inp.model, replace(params, segment_end_margin=0.0, robust_samples=0))
    assert off.n_immobilizing == result.n_immobilizing + result.rejected["segment_end"]
    # with the slide term off, the fixed margin alone rejects fewer
    fixed = plan(inp.model, replace(params, segment_end_slide=0.0, robust_samples=0))
    assert 0 < fixed.rejected["segment_end"] < result.rejected["segment_end"]


def test_the_settled_step_rejects_what_ceva_alone_lets_through(plans):
    """Grasps that pass Ceva's tolerance but move beyond the settle tolerance are rejected."""
    inp, result = plans["part2"]
    ceva = plan(inp.model, replace(inp.planner_params, equilibrium_test="ceva", robust_samples=0))
    ctx = ceva.context
    rows = ceva.immobilizing.points
    G, N = ([c[rows.T] for c in ctx.points.by_axis[name]] for name in ("g", "normals"))
    out = settle_arrays(G, N, ctx.points.curvature[rows.T], ctx.centre_of_mass, ctx.radius_of_gyration,
                        ctx.params)
    settled, _ = settle_masks(out, ctx.params)
    assert (~settled).sum() > 0  # Ceva's test accepts grasps that settle far or do not settle
    moved = out["displacement"][~settled]
    assert np.all((moved > ctx.params.settle_displacement) | (out["rotation"][~settled] > ctx.params.settle_rotation)
                  | ~out["stable"][~settled] | (out["least_force"][~settled] < ctx.params.min_force_share))
    accepted = {tuple(sorted(r)) for r in result.immobilizing.points.tolist()}
    assert not any(tuple(sorted(r)) in accepted for r in rows[~settled].tolist())


def test_a_sliding_grasp_between_parallel_sides_does_not_settle():
    inp = load_planning_input(example="square-plain")
    ctx = prepare(inp.model, inp.planner_params)
    pts = ctx.points
    bottom = int(np.argmin(pts.g[:, 1] + 10 * np.abs(pts.g[:, 0] - 0.005)))
    top = int(np.argmax(pts.g[:, 1] - 10 * np.abs(pts.g[:, 0] - 0.01)))
    left = int(np.argmin(pts.g[:, 0] + 10 * np.abs(pts.g[:, 1] - 0.01)))
    rows = np.array([[bottom, top, left]])
    G, N = ([c[rows.T] for c in pts.by_axis[name]] for name in ("g", "normals"))
    out = settle_arrays(G, N, pts.curvature[rows.T], ctx.centre_of_mass, ctx.radius_of_gyration, ctx.params)
    assert not settle_masks(out, ctx.params)[0][0]


def test_the_compiled_settle_is_the_numpy_settle_to_the_bit():
    from drakegrasp.planning import kernel

    if not kernel.available():
        pytest.skip("the compiled kernel is not built")
    for name in ("part1", "plate-holes"):
        inp = load_planning_input(example=name)
        ctx = prepare(inp.model, inp.planner_params)
        rng = np.random.default_rng(7)
        rows = rng.integers(0, len(ctx.points.g), size=(20000, 3))
        G, N = ([c[rows.T] for c in ctx.points.by_axis[n]] for n in ("g", "normals"))
        ref = settle_arrays(G, N, ctx.points.curvature[rows.T], ctx.centre_of_mass, ctx.radius_of_gyration,
                            ctx.params)
        got = kernel.settle(ctx, rows)
        for key, value in ref.items():
            np.testing.assert_array_equal(got[key], value, err_msg=f"{name} {key}")
        assert ref["stable"].sum() > 0 and (~ref["stable"]).sum() > 0


@pytest.mark.parametrize("name", ["square-2", "triangle"])
def test_the_robust_choice_is_the_best_grasp_that_passes_the_threshold(plans, name):
    """On these examples the paper's optimum fails the threshold, so the choice is another grasp."""
    inp, result = plans[name]
    params = inp.planner_params
    found, best = result.immobilizing, result.best
    assert result.robust_choice["passed"] and best.robustness >= params.robustness_threshold
    index = int(np.flatnonzero(np.isclose(found.quality, best.quality, rtol=0, atol=1e-15))[0])
    # the figure is the planner's own, recomputed here for the chosen grasp and the paper's optimum
    again = robustness(result.context, found, np.array([index, int(np.argmax(found.quality))]))
    assert again[0] == pytest.approx(best.robustness) and again[1] < params.robustness_threshold
    paper = plan(inp.model, replace(params, robust_samples=0))
    assert paper.best.quality == pytest.approx(found.quality.max()) and paper.best.quality > best.quality
    assert paper.best.robustness is None and "robustness" not in paper.message


def test_the_robustness_is_reported_in_the_json(plans):
    d = plans["square-2"][1].to_dict()
    assert d["best"]["robustness"] == pytest.approx(plans["square-2"][1].best.robustness)
    assert d["robust_choice"]["position_error"] == pytest.approx(1e-4)


class _Verdict:
    def __init__(self, held, reason=""):
        self.held, self.verdict = held, "immobilized" if held else "mobile"
        self.reasons = () if held else (reason,)


class _ScriptedCheck:
    """A stand-in for the planar check: holds the grasps whose contacts are in ``holds``."""

    def __init__(self, holds):
        self.holds = holds

    def check(self, geometry):
        return _Verdict(_key(geometry.contacts) in self.holds, "escaped under torque +")


def _key(contacts):
    return tuple(sorted((round(float(x), 12), round(float(y), 12)) for x, y in contacts))


def test_verification_in_the_loop_returns_the_first_grasp_that_holds_and_why_the_others_did_not(plans):
    from drakegrasp.planning import ranked_grasps
    from drakegrasp.planning.planner import planner_order
    from drakegrasp.verification.loop import first_that_holds

    _, result = plans["square-2"]
    order = planner_order(result, 4)
    assert order[0] == int(np.flatnonzero(result.immobilizing.quality == result.best.quality)[0])
    keys = [_key(result.context.points.contacts[result.immobilizing.points[i]]) for i in order]
    assert len(set(keys)) == 4
    # execute acts on the same order (ranked_grasps), and it puts the robust grasps first
    assert [_key([f.contact for f in g.fingers]) for g in ranked_grasps(result, 4)] == keys
    robust = [result.immobilizing.robustness[i] >= result.context.params.robustness_threshold for i in order[1:]]
    assert robust == sorted(robust, reverse=True)
    loop = first_that_holds(result, _ScriptedCheck({keys[2], keys[3]}), top=4)
    assert loop.chosen.rank == 3 and [c.rank for c in loop.passed_over] == [1, 2]
    assert all(c.to_dict()["reasons"] == ["escaped under torque +"] for c in loop.passed_over)
    assert "passed over 1 (escaped under torque +)" in loop.message
    none = first_that_holds(result, _ScriptedCheck(set()), top=3)
    assert none.chosen is None and len(none.passed_over) == 3
    from drakegrasp.errors import InvalidParameterError
    with pytest.raises(InvalidParameterError, match="1000"):
        first_that_holds(result, _ScriptedCheck(set()), top=1000)
