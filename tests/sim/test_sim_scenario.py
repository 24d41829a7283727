"""Scenarios: Drake's config structs from YAML, named scenarios with overrides, one error naming each bad value."""

from __future__ import annotations

import pytest

from drakegrasp.cell.scenario import PlanarPose, Scenario
from drakegrasp.cell.scenario_loading import load_scenario, named_scenarios
from drakegrasp.errors import DrakeGraspError

pytestmark = pytest.mark.sim


def test_yaml_fills_drakes_config_structs_and_keeps_the_defaults():
    from pydrake.multibody.plant import MultibodyPlantConfig
    from pydrake.systems.sensors import CameraConfig

    scenario = load_scenario(data="part: part3\nseed: 4\npalm_camera: {width: 320}\n"
                                  "plant_config: {time_step: 0.002}")
    assert scenario.part == "part3" and scenario.seed == 4 and scenario.pose is None
    assert isinstance(scenario.palm_camera, CameraConfig) and isinstance(scenario.plant_config, MultibodyPlantConfig)
    assert scenario.palm_camera.width == 320 and scenario.palm_camera.height == 960
    assert scenario.plant_config.time_step == 0.002
    assert scenario.plant_config.discrete_contact_approximation == "sap"  # a default kept under an override
    assert load_scenario(data="pose: {x: 0.1, yaw: 1.0}").pose == PlanarPose(0.1, 0.0, 1.0)


def test_named_scenarios_load_and_take_overrides(tmp_path):
    names = named_scenarios()
    assert {"part1", "part3", "square-1-small-camera"} <= set(names)
    for name in names:
        assert isinstance(load_scenario(scenario_name=name), Scenario)
    small = load_scenario(scenario_name="square-1-small-camera", data="seed: 9\npose: null")
    assert small.part == "square-1" and small.palm_camera.width == 640 and small.seed == 9 and small.pose is None
    mine = tmp_path / "mine.yaml"
    mine.write_text("a:\n  part: disc\nb:\n  part: triangle\n  fingertip: plain\n")
    assert load_scenario(str(mine), scenario_name="b").fingertip == "plain"
    with pytest.raises(DrakeGraspError, match="'c'.*known: a, b"):
        load_scenario(str(mine), scenario_name="c")


@pytest.mark.parametrize("text, field", [
    ("part: nope", "part"),
    ("fingertip: knurled", "fingertip"),
    ("seed: -1", "seed"),
    ("seed: 1.5", "seed"),
    ("pose: {x: .nan}", "pose.x"),
    ("pose: {yaw: .inf}", "pose.yaw"),
    ("camera_height: -1", "camera_height"),
    ("camera_xy: [0, 1, 2]", "camera_xy"),
    ("supersampling: 0", "supersampling"),
    ("plant_config: {time_step: 0}", "time_step"),
    ("plant_config: {contact_model: nope}", "contact_model"),
    ("palm_camera: {width: 100000}", "palm_camera.width"),
    ("palm_camera: {height: 0}", "palm_camera.height"),
    ("palm_camera: {clipping_near: 10, clipping_far: 1}", "clipping"),
    ("palm_camera: {focal: !FovDegrees {y: 200}}", "field of view"),
    ("palm_camera: {depth: false}", "depth"),
    ("no_such_field: 1", "no_such_field"),
    ("pose: [1, 2]", "pose"),
    ("part: [1]", "part"),
    ("{{{", "scenario"),
])
def test_every_bad_value_is_one_error_naming_it(text, field):
    with pytest.raises(DrakeGraspError) as caught:
        load_scenario(data=text)
    message = str(caught.value)
    assert field in message and "\n" not in message, message


def test_a_missing_file_is_named():
    with pytest.raises(DrakeGraspError, match="nowhere.yaml"):
        load_scenario("nowhere.yaml")


def test_a_scenario_of_a_name_is_the_named_entry_else_the_default_with_that_part():
    from drakegrasp.cell.scenario_loading import scenario_of

    named = scenario_of("part1")  # an entry of models/scenarios.yaml
    assert named.part == "part1" and named.pose == load_scenario(scenario_name="part1").pose
    assert named.pose is not None
    other = scenario_of("square-2")  # no entry: the default scenario, holding that part
    assert other.part == "square-2" and other.pose == load_scenario().pose
