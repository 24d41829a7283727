"""One table of shared flags: a flag name means one thing in every subcommand, and every --help
lists only what its subcommand accepts."""

from __future__ import annotations

import argparse

import pytest

from drakegrasp.cli import build_parser, main
from drakegrasp.cli.flags import FLAGS


def _subcommands() -> dict:
    parser = build_parser()
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


def _signature(action) -> tuple:
    """What a flag is, beside its help: destination, type, count, choices, default and action."""
    return (action.dest, action.type, action.nargs, tuple(action.choices or ()), action.default,
            type(action).__name__, action.const)


def _flags_by_name() -> dict:
    uses = {}
    for command, sub in _subcommands().items():
        for action in sub._actions:
            for name in action.option_strings:
                if name.startswith("--") and name != "--help":
                    uses.setdefault(name, []).append((command, action))
    return uses


def test_a_flag_name_means_one_thing_in_every_subcommand():
    clashes = {name: sorted((command, str(_signature(a))) for command, a in uses)
               for name, uses in _flags_by_name().items() if len({_signature(a) for _, a in uses}) > 1}
    assert clashes == {}


def test_every_flag_two_subcommands_share_comes_from_the_table():
    shared = {name for name, uses in _flags_by_name().items() if len(uses) > 1}
    assert shared - set(FLAGS) == set()


def test_the_depth_image_input_and_verifys_check_have_names_of_their_own():
    uses = _flags_by_name()
    assert "--depth" not in uses
    assert {command for command, _ in uses["--depth-image"]} == {"plan", "verify"}
    assert [(command, a.choices) for command, a in uses["--check"]] == [("verify", ("planar", "full"))]


@pytest.mark.parametrize("command", ["verify", "execute", "show"])
def test_verify_execute_and_show_list_no_plot_and_refuse_it_as_unknown(capsys, command):
    assert "--plot" not in _subcommands()[command].format_help()
    code = main([command, "--example" if command == "verify" else "--scene", "square-1", "--plot", "x.png"])
    err = capsys.readouterr().err
    assert code == 2 and "unrecognized arguments: --plot" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("command", ["execute", "show"])
def test_a_scene_commands_usage_says_the_scene_is_required(capsys, command):
    usage = _subcommands()[command].format_usage()
    assert "(--scene NAME | --scenario-name NAME)" in usage and "[--scene" not in usage
    code = main([command])
    assert code == 2 and f"{command} needs --scene NAME or --scenario-name NAME" in capsys.readouterr().err
