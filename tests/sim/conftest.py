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


#: Poses of the parts whose grasps are executed and checked in the cell (the execution and full
#: check tests share these runs, about a minute each).
EXECUTED_POSES = {"part1": (-0.012, 0.008, -1.4), "part2": (0.008, 0.012, 2.2), "part3": (0.015, -0.01, 0.6)}


@pytest.fixture(scope="session")
def executed_scenario():
    """``scenario(part)``: the scenario of ``part`` at its pose in EXECUTED_POSES."""
    from drakegrasp.cell.scenario import PlanarPose, Scenario

    return lambda part: Scenario(part=part, pose=PlanarPose(*EXECUTED_POSES[part]))


@pytest.fixture(scope="session")
def full_checked(executed_scenario):
    """``run(part)``: the full check (execution, lift, loads, shake) of ``part`` at its pose in
    EXECUTED_POSES, run once per session."""
    from drakegrasp.sim.full_check import full_check

    done = {}

    def run(part):
        if part not in done:
            done[part] = full_check(executed_scenario(part))
        return done[part]

    return run
