"""What the subcommands share: one-line argument errors, flag types, atomic output files, plan flags."""

from __future__ import annotations

import argparse
import os
import tempfile
from dataclasses import replace
from typing import Callable, Optional

from drakegrasp.config import EQUILIBRIUM_TESTS, PLANNER_NAMES, SEGMENT_MODES, PlannerParams
from drakegrasp.errors import InvalidParameterError

#: Exit status of every bad input.
EXIT_BAD_INPUT = 2


class UsageError(Exception):
    """A command-line syntax error (argparse's), printed as one line."""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2)."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: {message}")


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def fingers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 3:
        raise argparse.ArgumentTypeError(f"at least 3 fingers are needed, got {value}")
    return value


def seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return value


def write_atomically(path: str, write: Callable[[str], None]) -> None:
    """Write through a temporary file in the same folder, then rename: never half-written."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InvalidParameterError(f"folder of output file does not exist: {path!r}")
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=os.path.splitext(path)[1])
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as a plain open() would have created it
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def save_figure(path: str, figure) -> None:
    """Save a matplotlib Figure as PNG at ``path``, atomically."""
    write_atomically(path, lambda tmp: figure.savefig(tmp, dpi=110, format="png"))


def check_output_path(path: Optional[str], flag: str, suffix: Optional[str] = None) -> None:
    """An output path's folder exists (and its suffix is the one asked for), before any work."""
    if path is None:
        return
    if suffix is not None and not path.lower().endswith(suffix):
        raise InvalidParameterError(f"{flag} must name a {suffix} file, got {path!r}")
    if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise InvalidParameterError(f"folder of {flag} file does not exist: {path!r}")


def add_planner_flags(p: argparse.ArgumentParser) -> None:
    """Flags shared by every command that plans (lengths in metres)."""
    p.add_argument("--finger-radius", type=positive_float, metavar="M", help="fingertip radius R_f (m)")
    p.add_argument("--spacing", type=positive_float, metavar="M", help="edge point spacing s (m)")
    p.add_argument("--delta-g", type=positive_float, metavar="M", help="path displacement dg (m)")
    p.add_argument("--fingers", type=fingers, metavar="N", help="number of fingers (>= 3)")
    p.add_argument("--weights", type=finite_float, nargs=2, metavar=("W1", "W2"),
                   help="Q_g weights of lambda_mean and area (>= 0, sum 1)")
    p.add_argument("--scale", type=positive_float, metavar="K", help="scale an example and its lengths")
    p.add_argument("--mode", choices=SEGMENT_MODES, help="segment selection (default concave-first)")
    p.add_argument("--equilibrium", choices=EQUILIBRIUM_TESTS,
                   help="step-4 equilibrium test (default ceva: frictionless, three fingers)")
    p.add_argument("--mu", type=positive_float, metavar="MU", help="friction coefficient of --equilibrium friction")
    p.add_argument("--ceva-margin", type=finite_float, metavar="M",
                   help="choose the optimum among grasps whose Ceva residual is at most tau - M (default 0)")
    p.add_argument("--ceva-tangent-error", type=finite_float, metavar="RAD",
                   help="choose the optimum among grasps that pass Ceva's test with every tangent turned "
                   "by RAD either way (default 0, the paper's ranking; for image input see README)")
    p.add_argument("--planner", choices=PLANNER_NAMES, default="fast",
                   help="planner implementation (all return the same result)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    p.add_argument("--plot", metavar="FILE.png", help="draw the edges, the best grasp and Q_g")


def add_scene_flags(p: argparse.ArgumentParser) -> None:
    """Flags that place the part in the Drake cell."""
    p.add_argument("--pose", type=finite_float, nargs=3, metavar=("X", "Y", "YAW"),
                   help="part pose on the table (m, m, rad); default: drawn from --seed")
    p.add_argument("--seed", type=seed, default=None, help="seed of the random part pose (default 0)")
    p.add_argument("--fingertip", choices=("grooved", "plain"), help="fingertips (default: the part's own)")
    p.add_argument("--scenario", metavar="FILE.yaml", help="a scenario file (flags given here override it)")
    p.add_argument("--scenario-name", metavar="NAME",
                   help="a named scenario of --scenario's file, or of the shipped models/scenarios.yaml")


def base_params(args) -> PlannerParams:
    """PlannerParams of the flags that are not lengths (those depend on the input)."""
    if args.mu is not None and args.equilibrium != "friction":
        raise InvalidParameterError(f"--mu {args.mu} applies to --equilibrium friction only")
    changes = {"weights": tuple(args.weights) if args.weights else None, "segment_mode": args.mode,
               "equilibrium_test": args.equilibrium, "friction_coefficient": args.mu,
               "ceva_margin": args.ceva_margin, "ceva_tangent_error": args.ceva_tangent_error}
    return replace(PlannerParams(), **{k: v for k, v in changes.items() if v is not None})
