"""What the subcommands share: one-line argument errors, flag types, output files, planner settings
(the shared flags themselves are in :mod:`drakegrasp.cli.flags`).

Flag types refuse a bad number while the command line is parsed, so the message
names the flag (``argument --spacing: ...``) and nothing has run yet. Output
files are checked before the work (:func:`check_outputs`: the folder exists and
takes a new file, no output overwrites an input, no two outputs share a path)
and written atomically (:func:`write_atomically`): a failed write is one
``InvalidParameterError`` and leaves whatever was at the path untouched.
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import re
import stat
import tempfile
from dataclasses import replace
from typing import Callable, Mapping, Optional

from drakegrasp.config import (MAX_FINGERS, MAX_FRICTION_COEFFICIENT, MAX_INTRINSICS_PX, MAX_LENGTH, MAX_SCALE,
                               MIN_LENGTH, MIN_SCALE, PlannerParams)
from drakegrasp.errors import InvalidParameterError, quoted

#: Exit status of every bad input.
EXIT_BAD_INPUT = 2


class UsageError(Exception):
    """A command-line syntax error (argparse's), printed as one line."""


#: What the command line reads as a negative number (a value, not an option): argparse's own
#: rule knows plain decimals only (-5, -0.5), so ``--pose 0.01 -5e-3 0.4`` would take ``-5e-3``
#: for a flag; exponents, ``-inf`` and ``-nan`` are numbers too (the flag's type then judges them).
NEGATIVE_NUMBER = re.compile(r"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE)


def shown(text) -> str:
    """A flag's text as a message quotes it (:func:`drakegrasp.errors.quoted`: shortened when long)."""
    return quoted(str(text))


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2) and every number a value (``NEGATIVE_NUMBER``)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str):
        raise UsageError(f"{self.prog}: {' '.join(message.split())}")


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {shown(text)}") from None
    return value


def finite_float(text: str) -> float:
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {shown(text)}")
    return value


def bounded_float(low: float, high: float, what: str, low_open: bool = False) -> Callable[[str], float]:
    """A flag type: a number in [low, high] (or (low, high] with ``low_open``) described as ``what``."""
    def parse(text: str) -> float:
        value = _number(text)
        if not (math.isfinite(value) and (value > low if low_open else value >= low) and value <= high):
            raise argparse.ArgumentTypeError(f"must be {what}, got {shown(text)}")
        return value

    parse.__name__ = what  # argparse names the type in some messages
    return parse


#: Flag types of lengths (m), scale factors and friction coefficients, with the bounds of drakegrasp.config.
length = bounded_float(MIN_LENGTH, MAX_LENGTH, f"a length from {MIN_LENGTH:g} to {MAX_LENGTH:g} m")
scale_factor = bounded_float(MIN_SCALE, MAX_SCALE, f"a factor from {MIN_SCALE:g} to {MAX_SCALE:g}")
friction = bounded_float(0.0, MAX_FRICTION_COEFFICIENT, f"a coefficient in (0, {MAX_FRICTION_COEFFICIENT:g}]",
                         low_open=True)
pixel_coordinate = bounded_float(-MAX_INTRINSICS_PX, MAX_INTRINSICS_PX,
                                 f"a number of pixels from {-MAX_INTRINSICS_PX:g} to {MAX_INTRINSICS_PX:g}")
grey_level = bounded_float(0.0, 255.0, "a grey level from 0 to 255")


#: Most digits an integer flag is read with (every integer flag is far below it; Python itself
#: refuses to read integers of more than 4300 digits).
MAX_INTEGER_DIGITS = 30


def _integer(text: str) -> int:
    if len(text.strip().lstrip("+-")) > MAX_INTEGER_DIGITS:
        raise argparse.ArgumentTypeError(f"not an integer of at most {MAX_INTEGER_DIGITS} digits: {shown(text)}")
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {shown(text)}") from None


def fingers(text: str) -> int:
    value = _integer(text)
    if value < 3:
        raise argparse.ArgumentTypeError(f"at least 3 fingers are needed, got {value}")
    if value > MAX_FINGERS:
        raise argparse.ArgumentTypeError(f"at most {MAX_FINGERS} fingers, got {value}")
    return value


#: Largest seed of a random part pose (numpy's seeds are unbounded; Drake's YAML holds 64-bit integers).
MAX_SEED = 2 ** 63 - 1


def seed(text: str) -> int:
    value = _integer(text)
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be an integer from 0 to {MAX_SEED}, got {shown(text)}")
    return value


def count(text: str) -> int:
    """A flag type: a whole number >= 1."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {shown(text)}")
    return value


def bounded_count(high: int, what: str) -> Callable[[str], int]:
    """A flag type: a whole number from 1 to ``high``; ``what`` says what the bound is."""
    def parse(text: str) -> int:
        value = count(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"must be at most {high} ({what}), got {shown(text)}")
        return value

    parse.__name__ = "count"
    return parse


#: Most grasps of ``verify --sample K``: K immobilizing grasps and K rejected candidates, each a
#: contact simulation of about 1.5 s on this class of machine (1000: under an hour), the rejected
#: ones found among at most ``DRAWS_PER_SAMPLE`` K random candidates.
MAX_SAMPLE = 1000
#: Densities of a part's body (kg/m^3) that ``verify --density`` takes: from a light foam's to
#: beyond osmium's (22,590), the densest element. The planar check's loads, preload and fingertip
#: stiffness scale with the mass, so its verdict does not depend on the density within them;
#: beyond them a value is a mistake (1e300 ends in an assertion of Drake's).
MIN_DENSITY, MAX_DENSITY = 1.0, 30_000.0

#: Flag type of ``--sample K`` (1 to ``MAX_SAMPLE``).
sample_size = bounded_count(MAX_SAMPLE, "the most grasps a sample checks")
#: Flag type of ``--density`` (kg/m^3, ``MIN_DENSITY`` to ``MAX_DENSITY``).
density = bounded_float(MIN_DENSITY, MAX_DENSITY, f"a density from {MIN_DENSITY:g} to {MAX_DENSITY:g} kg/m^3")


# --- output files -----------------------------------------------------------------------------


def _same_file(a: str, b: str) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _is_special(path: str) -> bool:
    """An existing path that is not a regular file or folder (a device such as /dev/full, a pipe)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def check_output_path(path: Optional[str], flag: str, suffix: Optional[str] = None) -> None:
    """An output path can take the file (suffix, folder, permission), before any work."""
    if path is None:
        return
    if suffix is not None and not path.lower().endswith(suffix):
        raise InvalidParameterError(f"{flag} must name a {suffix} file, got {path!r}")
    if _is_special(path):
        if not os.access(path, os.W_OK):
            raise InvalidParameterError(f"cannot write the {flag} file {path!r}: permission denied")
        return
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.exists(folder):
        raise InvalidParameterError(f"folder of {flag} file does not exist: {path!r}")
    if not os.path.isdir(folder):
        raise InvalidParameterError(f"folder of {flag} file is not a folder (a file is in the way): {path!r}")
    if os.path.isdir(path):
        raise InvalidParameterError(f"{flag} {path!r} is a folder, not a file")
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise InvalidParameterError(f"cannot write the {flag} file {path!r}: permission denied")
    try:  # the folder takes a new file (the temporary file of write_atomically)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".drakegrasp-")
        os.close(fd)
        os.unlink(probe)
    except OSError as error:
        raise InvalidParameterError(f"cannot write the {flag} file {path!r}: "
                                    f"{error.strerror or error}") from None


def check_outputs(outputs: Mapping[str, Optional[str]], inputs: Optional[Mapping[str, Optional[str]]] = None,
                  suffixes: Optional[Mapping[str, str]] = None) -> None:
    """Every output flag's path passes :func:`check_output_path` (with its suffix of ``suffixes``);
    none is an input file of ``inputs`` (which it would overwrite) and no two name the same file."""
    inputs, suffixes = inputs or {}, suffixes or {}
    given = [(flag, path) for flag, path in outputs.items() if path is not None]
    for flag, path in given:
        check_output_path(path, flag, suffixes.get(flag))
    for i, (flag, path) in enumerate(given):
        for other, other_path in given[:i]:
            if _same_file(path, other_path):
                raise InvalidParameterError(f"{other} and {flag} name the same file {path!r}: give each "
                                            "output its own file")
        for in_flag, in_path in inputs.items():
            if in_path is not None and _same_file(path, in_path):
                raise InvalidParameterError(f"{flag} {path!r} is the input file ({in_flag}): writing it would "
                                            "overwrite the input; choose another output file")


def write_atomically(path: str, write: Callable[[str], None], flag: str = "output") -> None:
    """Write through a temporary file in the same folder, then rename: never half-written.

    A device or pipe (``/dev/full``, ``/dev/stdout``) cannot be renamed onto: the file is written
    beside the system's temporary files and then copied into it. Any failure of the file system
    (folder gone, permission, disk full) is one :class:`InvalidParameterError` naming ``path``.
    """
    special = _is_special(path)
    folder = tempfile.gettempdir() if special else os.path.dirname(os.path.abspath(path))
    try:
        if not os.path.isdir(folder):
            raise InvalidParameterError(f"folder of {flag} file does not exist: {path!r}")
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".drakegrasp-", suffix=os.path.splitext(path)[1])
        os.close(fd)
        try:
            write(tmp)
            if special:
                try:  # not blocking on a pipe that no one reads (its open would wait for a reader)
                    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_NONBLOCK)
                except OSError as error:
                    if error.errno == errno.ENXIO:
                        raise InvalidParameterError(f"cannot write the {flag} file {path!r}: it is a pipe that "
                                                    "no program reads") from None
                    raise
                os.set_blocking(fd, True)
                with open(tmp, "rb") as source, open(fd, "ab") as target:
                    while chunk := source.read(1 << 20):
                        target.write(chunk)
                return
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)  # as a plain open() would have created it
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    except OSError as error:
        raise InvalidParameterError(f"cannot write the {flag} file {path!r}: {error.strerror or error}") from None


def save_figure(path: str, figure, flag: str = "--plot") -> None:
    """Save a matplotlib Figure as PNG at ``path``, atomically."""
    write_atomically(path, lambda tmp: figure.savefig(tmp, dpi=110, format="png"), flag)


# --- planner settings ------------------------------------------------------------------------


def base_params(args) -> PlannerParams:
    """PlannerParams of the flags that are not lengths (those depend on the input)."""
    if args.mu is not None and args.equilibrium != "friction":
        raise InvalidParameterError(f"--mu {args.mu} applies to --equilibrium friction only")
    changes = {"weights": tuple(args.weights) if args.weights else None, "segment_mode": args.mode,
               "equilibrium_test": args.equilibrium, "friction_coefficient": args.mu,
               "ceva_margin": args.ceva_margin, "ceva_tangent_error": args.ceva_tangent_error,
               "sampling": args.sampling}
    return replace(PlannerParams(), **{k: v for k, v in changes.items() if v is not None})
