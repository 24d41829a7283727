"""The names importable from drakegrasp itself: light to import, the same results as the CLI."""

import json
import subprocess
import sys

import pytest

import drakegrasp
from drakegrasp.cli import main
from drakegrasp.errors import DrakeGraspError, InvalidParameterError


def test_importing_drakegrasp_loads_neither_drake_nor_the_planner():
    code = ("import sys, drakegrasp; names = dir(drakegrasp); "
            "print(int('pydrake' in sys.modules), int('drakegrasp.planning' in sys.modules), "
            "int(all(n in names for n in ('plan', 'verify', 'execute', 'plan_scene', 'make_station'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["0", "0", "1"]


def test_plan_from_python_is_plan_json_of_the_command_line(capsys, tmp_path):
    assert main(["plan", "--example", "square-2", "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    api = drakegrasp.plan(example="square-2").to_dict()
    for d in (cli, api):
        d.pop("timings_s")
    assert api == cli
    by_name = drakegrasp.plan(example="square-2", finger_radius=2e-3, robust_samples=0)
    assert by_name.params["finger_radius"] == 2e-3 and by_name.robust_choice == {}


def test_a_bad_setting_or_name_is_one_clear_error():
    with pytest.raises(InvalidParameterError, match="fingers_radius"):
        drakegrasp.plan(example="square-2", fingers_radius=1e-3)
    with pytest.raises(DrakeGraspError, match="'nope'"):
        drakegrasp.plan(example="nope")
    with pytest.raises(AttributeError, match="plann"):
        drakegrasp.plann  # noqa: B018
    with pytest.raises(InvalidParameterError, match="check must be"):
        drakegrasp.verify(example="square-2", check="deep")
    with pytest.raises(InvalidParameterError, match="unknown setting.*depth"):
        drakegrasp.plan(example="square-2", depth=True)  # the depth image's name is depth_image

