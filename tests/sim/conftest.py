"""Stations shared by the simulation tests: each scenario is built once per session."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def make_cached_station():
    """``make(scenario)``: the station of a scenario, built once per distinct scenario.

    Tests that simulate take their own context from the station, so sharing the Diagram is safe.
    """
    from pydrake.common.yaml import yaml_dump_typed

    from drakegrasp.cell.scenario import Scenario
    from drakegrasp.cell.station import make_station

    built = {}

    def make(scenario):
        key = yaml_dump_typed(scenario, schema=Scenario)
        if key not in built:
            built[key] = make_station(scenario)
        return built[key]

    return make


@pytest.fixture(scope="session")
def station_part2_grooved(make_cached_station):
    from drakegrasp.cell.scenario import PlanarPose, Scenario

    return make_cached_station(Scenario(part="part2", pose=PlanarPose(0.0, 0.0, 0.3), fingertip="grooved"))
