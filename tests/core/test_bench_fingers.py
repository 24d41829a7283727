"""The finger-count benchmark (drakegrasp.benchmarks.fingers): its counts are the planner's, its
rates each planner's own runs, its planners agree (tiny cases; no real timing asserted)."""

from __future__ import annotations

import pytest

from drakegrasp.benchmarks import fingers

MM = 1e-3
#: Seconds the stand-in clock gives each planner's runs: distinct, so that a rate computed from
#: another planner's runs, or from the wrong count, cannot come out right.
STAND_IN_SECONDS = {"fast": 0.002, "fast-numpy": 0.005, "vectorized": 0.011, "reference": 0.13}


@pytest.fixture
def tiny(monkeypatch):
    monkeypatch.setattr(fingers, "QUICK_CASES", (("hexagon-r20", 4, "friction", (6,)),
                                                 ("rectangle-47x26", 3, "ceva", (8,))))
    monkeypatch.setattr(fingers, "QUICK_FRICTION_CASES", (("hexagon-r20", 5, 6),))
    monkeypatch.setattr(fingers, "FRICTION_SAMPLES", {"numpy": 100, "basic_solutions": 50, "lp": 20})


def _plain_plan(shape: str, n: int, test: str, spacing_mm: float):
    """The planner's own result for a case, through the public plan() with the case's settings."""
    from drakegrasp.config import PlannerParams
    from drakegrasp.geometry.edges import edge_model_from_shape
    from drakegrasp.planning import plan

    params = PlannerParams(n_fingers=n, equilibrium_test=test, friction_coefficient=fingers.FRICTION_COEFFICIENT,
                           segment_mode="all")
    return plan(edge_model_from_shape(fingers.SHAPES[shape], spacing_mm * MM), params)


def test_the_fingers_bench_reports_every_planner_identical_and_the_planners_counts(tiny):
    report = fingers.run_fingers_bench(repeats=2, quick=True)
    assert [(c["n_fingers"], c["equilibrium_test"]) for c in report["cases"]] == [(4, "friction"), (3, "ceva")]
    for case in report["cases"]:
        assert case["identical"] and set(case["seconds"]) == {"fast", "fast-numpy", "vectorized", "reference"}
        plain = _plain_plan(case["shape"], case["n_fingers"], case["equilibrium_test"], case["spacing_mm"])
        assert (case["n_potential"], case["n_immobilizing"]) == (plain.n_potential, plain.n_immobilizing)
        assert case["n_potential"] > 0
    (friction,) = report["friction_test"]
    assert friction["identical"] and friction["n_fingers"] == 5
    assert friction["sample_sizes"]["lp"] == min(20, friction["n_grasps"]) > 0
    assert len(fingers.summary_lines(report)) == 3
    figure = fingers.fingers_figure(report)
    assert figure.axes and figure.axes[0].get_xscale() == "log"


def test_candidates_per_second_are_the_candidates_over_each_planners_own_runs(tiny, monkeypatch):
    """Each planner's runs take a known, distinct time on a stand-in clock: its median seconds must
    be that time and its rate the planner's own candidate count over it."""
    from drakegrasp.planning.planner import implementations

    def key(impl):  # implementations() makes a new partial for fast-numpy at each call
        return getattr(impl, "func", impl), tuple(sorted(getattr(impl, "keywords", {}).items()))

    names = {key(impl): name for name, impl in implementations().items()}
    real = fingers.time_evaluation

    def stand_in(ctx, implementation):
        _, evaluation, best = real(ctx, implementation)
        return STAND_IN_SECONDS[names[key(implementation)]], evaluation, best

    monkeypatch.setattr(fingers, "time_evaluation", stand_in)
    report = fingers.run_fingers_bench(repeats=2, quick=True)
    for case in report["cases"]:
        n = _plain_plan(case["shape"], case["n_fingers"], case["equilibrium_test"], case["spacing_mm"]).n_potential
        assert case["seconds"] == {p: STAND_IN_SECONDS[p] for p in case["seconds"]}
        assert case["candidates_per_s"] == pytest.approx({p: n / STAND_IN_SECONDS[p] for p in case["seconds"]},
                                                         rel=1e-12)
