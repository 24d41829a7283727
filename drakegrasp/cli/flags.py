"""The one table of the flags that subcommands share: one name, one type (its validator) and one
meaning each.

A subcommand adds a shared flag with :func:`add_flags` and may only word its help for its own
context (``helps``); it cannot give the flag another type, another default or another meaning.
Flags of one subcommand alone stay in that subcommand's module. ``tests/core/test_cli_flags.py``
checks the rule on the built parser: a flag name means one thing across subcommands.
"""

from __future__ import annotations

import argparse
from typing import Mapping, Optional

from drakegrasp.cli.common import (bounded_count, count, fingers, finite_float, friction, grey_level, length,
                                   pixel_coordinate, scale_factor, seed)
from drakegrasp.config import (EQUILIBRIUM_TESTS, MAX_CANDIDATES, MAX_EDGE_POINTS, PLANNER_NAMES, SAMPLING_RULES,
                               SEGMENT_MODES)
from drakegrasp.geometry.outline_dxf import UNITS
from drakegrasp.errors import InvalidParameterError
from drakegrasp.hardware.fingertips import FINGERTIPS
from drakegrasp.verification.loop import DEFAULT_VERIFY_TOP, MAX_VERIFY_TOP

#: The shared flags: each one's ``add_argument`` keywords (its help is the default wording).
FLAGS: dict[str, dict] = {
    # what is planned
    "--example": dict(metavar="NAME", help="a built-in example instead of an image"),
    "--scene": dict(metavar="NAME", help="the Drake cell holding this part or built-in example (its palm camera "
                    "plans the grasp; contacts in the table frame T)"),
    "--units": dict(choices=tuple(UNITS), help="with an outline drawing: the length of one drawing unit "
                    "(overrides the drawing's own, else mm)"),
    "--pixel-size": dict(type=length, metavar="M", help="metres per pixel on the table"),
    "--intrinsics": dict(type=pixel_coordinate, nargs=4, metavar=("FX", "FY", "CX", "CY"),
                         help="camera intrinsics in pixels (with --camera-height; FX, FY > 0)"),
    "--camera-height": dict(type=length, metavar="M", help="camera height above the table (with --intrinsics; "
                            "with --depth-image, the table's distance)"),
    "--depth-image": dict(action="store_true", help="the image is a depth image (.npy metres or 16-bit mm)"),
    "--threshold": dict(type=grey_level, metavar="LEVEL", help="fixed grey threshold (default Otsu)"),
    # where the part lies in the cell
    "--pose": dict(type=finite_float, nargs=3, metavar=("X", "Y", "YAW"),
                   help="with --scene: the part's pose on the table (m, m, rad); default: drawn from --seed"),
    "--seed": dict(type=seed, default=None, help="seed of the random part pose (default 0)"),
    "--fingertip": dict(choices=FINGERTIPS, help="with --scene: fingertips (default: the part's own)"),
    "--scenario": dict(metavar="FILE.yaml", help="with --scene: a scenario file (flags given here override it)"),
    "--scenario-name": dict(metavar="NAME", help="a named scenario of --scenario's file, or of the shipped "
                            "models/scenarios.yaml"),
    # the planner
    "--finger-radius": dict(type=length, metavar="M", help="fingertip radius R_f (m)"),
    "--spacing": dict(type=length, metavar="M", help="edge point spacing s (m)"),
    "--delta-g": dict(type=length, metavar="M", help="path displacement dg (m)"),
    "--fingers": dict(type=fingers, metavar="N", help="number of fingers (>= 3)"),
    "--weights": dict(type=finite_float, nargs=2, metavar=("W1", "W2"),
                      help="Q_g weights of lambda_mean and area (>= 0, sum 1)"),
    "--scale": dict(type=scale_factor, metavar="K", help="scale an example and its lengths"),
    "--mode": dict(choices=SEGMENT_MODES, help="segment selection (default concave-first)"),
    "--sampling": dict(choices=SAMPLING_RULES,
                       help="edge points of an example's or outline's sides and arcs: from each one's first end "
                       "(paper, the default) or about its middle (centred: the same for either direction of a "
                       "loop and wherever it starts)"),
    "--equilibrium": dict(choices=EQUILIBRIUM_TESTS,
                          help="step-4 equilibrium test (default settled: the squeezed part settles within "
                          "tolerance; ceva: the paper's test; both frictionless, three fingers)"),
    "--mu": dict(type=friction, metavar="MU", help="friction coefficient of --equilibrium friction"),
    "--ceva-margin": dict(type=finite_float, metavar="M",
                          help="choose the optimum among grasps whose Ceva residual is at most tau - M (default 0)"),
    "--ceva-tangent-error": dict(type=finite_float, metavar="RAD",
                                 help="choose the optimum among grasps that pass Ceva's test with every tangent "
                                 "turned by RAD either way, with --equilibrium ceva (default 0, the paper's "
                                 "ranking; see docs/limits.md)"),
    "--planner": dict(choices=PLANNER_NAMES, default="fast",
                      help="planner implementation (all return the same result)"),
    "--max-candidates": dict(type=count, metavar="N", help="refuse settings that imply more than N potential "
                             f"grasps (default {MAX_CANDIDATES})"),
    "--max-edge-points": dict(type=count, metavar="N", help="refuse settings that imply more than N edge points "
                              f"(default {MAX_EDGE_POINTS})"),
    # verification in the loop
    "--verify": dict(choices=("planar",), help="check the best grasps in the planar contact check (Drake) and "
                     "take the best one that holds, with why each better one was passed over"),
    "--verify-top": dict(type=bounded_count(MAX_VERIFY_TOP, "each is a contact simulation"), default=None,
                         metavar="K", help=f"with --verify: how many of the planner's best grasps to try (default "
                         f"{DEFAULT_VERIFY_TOP}, at most {MAX_VERIFY_TOP})"),
    # what is written
    "--json": dict(action="store_true", help="print one JSON object instead of a summary"),
    "--plot": dict(metavar="FILE.png", help="draw the edges, the best grasp and Q_g"),
    "--html": dict(metavar="FILE", help="write the simulation as a Meshcat recording in one HTML file"),
    "--no-touch": dict(action="store_true", help="execute without touching the part's edge first: the grasp "
                       "goes where the camera puts the part (by default four touches measure and correct the "
                       "camera's pose error)"),
}

#: The usage line of a subcommand that needs a scene: --scene NAME, or --scenario-name NAME (whose
#: scenario names the part), or both.
SCENE_USAGE = "drakegrasp {command} (--scene NAME | --scenario-name NAME) [options]"
#: Help of --scene where a scene is what the subcommand acts on.
REQUIRED_SCENE_HELP = ("the part or built-in example on the table (required unless --scenario-name names a "
                       "scenario, whose part it then replaces)")
#: The flags that place the part in the Drake cell.
SCENE_FLAGS = ("--pose", "--seed", "--fingertip", "--scenario", "--scenario-name")
#: The flags of every command that plans (lengths in metres).
PLANNER_FLAGS = ("--finger-radius", "--spacing", "--delta-g", "--fingers", "--weights", "--scale", "--mode",
                 "--sampling", "--equilibrium", "--mu", "--ceva-margin", "--ceva-tangent-error", "--planner",
                 "--max-candidates", "--max-edge-points")
#: The flags of an image or outline input.
IMAGE_FLAGS = ("--units", "--pixel-size", "--intrinsics", "--camera-height", "--depth-image", "--threshold")


def add_flags(p: argparse.ArgumentParser, *names: str, helps: Optional[Mapping[str, str]] = None,
              group=None) -> None:
    """Add the shared flags ``names`` to ``p`` (or to its ``group``), each as :data:`FLAGS` defines
    it; ``helps`` words a flag's help for this subcommand (its meaning stays the table's)."""
    helps = dict(helps or {})
    unknown = sorted(set(helps) - set(names))
    if unknown:
        raise ValueError(f"help given for flags not added: {unknown}")
    target = group if group is not None else p
    for name in names:
        keywords = dict(FLAGS[name])
        if name in helps:
            keywords["help"] = helps[name]
        target.add_argument(name, **keywords)


def outline_default_helps(outline_defaults: Mapping[str, float]) -> dict:
    """The planner length flags' help saying what an outline drawing is planned with (m, by flag)."""
    return {flag: f"{FLAGS[flag]['help']} (an outline file: the real parts' {value * 1e3:g} mm unless given)"
            for flag, value in outline_defaults.items()}


def verify_top(args) -> "int | None":
    """The grasps ``--verify`` tries (None without ``--verify``); ``--verify-top`` alone is refused."""
    if args.verify_top is not None and args.verify is None:
        raise InvalidParameterError(f"--verify-top {args.verify_top} goes with --verify planar")
    if args.verify is None:
        return None
    return DEFAULT_VERIFY_TOP if args.verify_top is None else args.verify_top
