"""The scene benchmark's grasp matching (drakegrasp.benchmarks.scene.quality_in), without Drake."""

from __future__ import annotations

import numpy as np
import pytest

#: A pixel's footprint (m) for the matching: 0.25 of it is 25 um, far below the examples' 1 mm
#: edge spacing, so only one grasp can match.
FOOTPRINT_M = 1e-4


@pytest.fixture(scope="module")
def square_2():
    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import plan, ranked_grasps

    inp = load_planning_input(example="square-2")
    result = plan(inp.model, inp.planner_params)
    return result, ranked_grasps(result, 12)


def test_quality_in_finds_the_grasp_with_those_contacts(square_2):
    from drakegrasp.benchmarks.scene import quality_in

    result, ranked = square_2
    assert len(ranked) == 12
    shake = np.random.default_rng(1).normal(0.0, 5e-6, (len(ranked[0].fingers), 2))
    for grasp in ranked:
        contacts = np.array([f.contact for f in grasp.fingers])
        expected = grasp.quality / result.best.quality
        assert quality_in(result, contacts + shake, FOOTPRINT_M) == pytest.approx(expected, rel=1e-15)
    assert quality_in(result, np.array([f.contact for f in ranked[0].fingers]), FOOTPRINT_M) == 1.0
    far = np.array([f.contact for f in ranked[3].fingers]) + 1e-3
    assert quality_in(result, far, FOOTPRINT_M) is None


def test_quality_in_builds_no_grasp_and_no_robustness(square_2, monkeypatch):
    """Building every immobilizing grasp, with its robustness, took part1's scene bench past 23 GB."""
    import drakegrasp.planning.robustness as robustness
    from drakegrasp.benchmarks.scene import quality_in

    result, ranked = square_2

    def refuse(*args, **kwargs):
        raise AssertionError("quality_in computed robustness")

    monkeypatch.setattr(robustness, "fill_robustness", refuse)
    contacts = np.array([f.contact for f in ranked[5].fingers])
    assert quality_in(result, contacts, FOOTPRINT_M) == pytest.approx(ranked[5].quality / result.best.quality)
