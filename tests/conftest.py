"""Shared fixtures and settings of the core tests."""

import os

import pytest
from hypothesis import HealthCheck, settings

from drakegrasp.config import PlannerParams
from drakegrasp.edges import edge_model_from_shape
from drakegrasp.examples import get_example

settings.register_profile("default", deadline=None, max_examples=25,
                          suppress_health_check=[HealthCheck.too_slow], derandomize=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

#: The numerical examples of hardware-and-parts.md plus the plate with holes.
SMALL_EXAMPLES = ("triangle", "square-1", "square-2", "square-3", "square-plain", "disc", "plate-holes")


def example_model(name: str, scale: float = 1.0):
    ex = get_example(name, scale=scale)
    model = edge_model_from_shape(ex.shape, ex.spacing)
    params = PlannerParams(finger_radius=ex.finger_radius, path_displacement=ex.path_displacement,
                           n_fingers=ex.n_fingers)
    return ex, model, params


@pytest.fixture(scope="session")
def example_plans():
    """Reference-planner results of the small examples, computed once."""
    from drakegrasp.planning import plan

    out = {}
    for name in SMALL_EXAMPLES:
        ex, model, params = example_model(name)
        out[name] = (model, params, plan(model, params, planner="reference"))
    return out
