"""Shared fixtures and settings of the core tests."""

import os

import pytest
from hypothesis import HealthCheck, settings

from core_support import SMALL_EXAMPLES, example_model

settings.register_profile("default", deadline=None, max_examples=25,
                          suppress_health_check=[HealthCheck.too_slow], derandomize=True)
#: HYPOTHESIS_PROFILE=thorough: many fresh random examples (for a long check by hand)
settings.register_profile("thorough", deadline=None, max_examples=300,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(scope="session")
def example_plans():
    """Reference-planner results of the small examples, computed once."""
    from drakegrasp.planning import plan

    out = {}
    for name in SMALL_EXAMPLES:
        ex, model, params = example_model(name)
        out[name] = (model, params, plan(model, params, planner="reference"))
    return out
