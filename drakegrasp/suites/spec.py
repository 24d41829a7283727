"""The suite file: a plain YAML loader, every field checked, unknown keys refused, runs expanded.

```yaml
name: parts-monte-carlo
seed: 7
verification: planar          # planar | full | none (full: part and example cases, executed in the cell)
media: 3                      # the worst runs repeated for the report's media (0: none)
defaults: {spacing: 0.8e-3, delta_g: 1.6e-3}
cases:
  - part: part1               # a built-in part or example, drawn at random poses under the palm camera
    poses: 4
    camera_noise: {pixel_sigma: 2.0, blur_sigma: 0.5, exposure: 0.1,
                   height_error: 0.005, xy_error: 0.002, yaw_error: 0.01, focal_error: 0.002}
  - example: square-2         # a built-in shape, planned on its analytic outline
  - image: parts/bracket.png  # relative to the suite file
    pixel_size: 0.25e-3
  - outline: parts/bracket.dxf
    units: mm
  - shapes: {generator: random-notched, count: 50}
```

Every run gets its own seed from the suite's seed, the case's index and the run's index (numpy's
SeedSequence), so that any run can be repeated alone (``drakegrasp suite FILE --only ID``).
Lengths in metres; errors as standard deviations (m, rad; ``pixel_sigma`` in grey levels,
``blur_sigma`` in pixels, ``exposure`` and ``focal_error`` relative).

Everything is bounded and checked before a run starts: the file (a regular file of at most
``MAX_SUITE_BYTES``, at most ``MAX_SUITE_NODES`` values once its aliases are followed), every
number's range (lengths as the command line's, the seed a 64-bit integer, each camera error at
most its ``CAMERA_NOISE_MAX``), the runs counted before they are expanded (at most ``MAX_RUNS``),
the input files and each run's planner work (:mod:`drakegrasp.suites.checks`).
"""

from __future__ import annotations

import math
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from drakegrasp.config import MAX_FINGERS, MAX_LENGTH, MIN_LENGTH
from drakegrasp.errors import InvalidParameterError, quoted, quoted_path
from drakegrasp.suites import checks

#: What ``verification`` may say.
VERIFICATIONS = ("planar", "full", "none")
#: The case kinds ``verification: full`` takes: those the Drake cell holds (``models/``).
FULL_KINDS = ("part", "example")
#: The generators of ``shapes`` cases.
GENERATORS = ("random-notched",)
#: The case kinds, by their key.
KINDS = ("part", "example", "image", "outline", "shapes")
#: Planner settings a suite's ``defaults`` (or a case's ``settings``) may give.
SETTINGS = ("spacing", "delta_g", "finger_radius", "fingers", "pixel_size", "weights", "touch")
#: The camera errors of a part case (standard deviations).
CAMERA_NOISE = ("pixel_sigma", "blur_sigma", "exposure", "height_error", "xy_error", "yaw_error", "focal_error")
#: The camera errors a part run records in its row (``camera_errors``), each with the field of
#: ``camera_noise`` it is drawn with and its unit: the drawn ones (a normal draw of that standard
#: deviation; ``x_error`` and ``y_error`` both from ``xy_error``) and the fixed ones (``pixel_sigma``
#: and ``blur_sigma``, the same for every run of a case).
CAMERA_ERRORS = {"pixel_sigma": ("pixel_sigma", "grey levels"), "blur_sigma": ("blur_sigma", "px"),
                 "exposure": ("exposure", "relative"), "height_error": ("height_error", "m"),
                 "x_error": ("xy_error", "m"), "y_error": ("xy_error", "m"), "yaw_error": ("yaw_error", "rad"),
                 "focal_error": ("focal_error", "relative")}
#: Largest standard deviation of each camera error (its unit as in CAMERA_ERRORS): beyond them
#: the image is noise or the camera elsewhere, and a blur's kernel (about 6 sigma wide) would grow
#: without bound.
CAMERA_NOISE_MAX = {"pixel_sigma": 255.0, "blur_sigma": 50.0, "exposure": 1.0, "height_error": 1.0,
                    "xy_error": 1.0, "yaw_error": math.pi, "focal_error": 0.5}
#: Most runs one suite may expand to (a guard against a typo such as ``count: 5000000``), counted
#: before any case is expanded.
MAX_RUNS = 100_000
#: How many of the worst runs the report repeats for their media, unless the suite's ``media``
#: says otherwise (each costs about one run again, with its recording).
MEDIA_RUNS = 3
#: Most runs a suite may ask media of (each adds about 2.3 MB to report.html).
MAX_MEDIA_RUNS = 100
#: Largest seed (a 64-bit integer, as the command line's --seed).
MAX_SEED = 2 ** 63 - 1
#: Largest suite file read (bytes), and most values it may hold once YAML's aliases are followed
#: (a few kilobytes of nested aliases would otherwise stand for billions of values).
MAX_SUITE_BYTES = 2 ** 20
MAX_SUITE_NODES = 100_000
#: Units an outline case may give (metres per drawing unit: drakegrasp.geometry.outline_dxf.UNITS).
OUTLINE_UNITS = ("mm", "cm", "m", "in")
#: Settings that are lengths (m), held to the command line's range [MIN_LENGTH, MAX_LENGTH].
LENGTH_SETTINGS = ("spacing", "delta_g", "finger_radius", "pixel_size")


@dataclass(frozen=True)
class RunSpec:
    """One run of a suite: what it plans and how, and its own seed."""

    id: str
    case: int
    kind: str
    target: str
    seed: int
    settings: dict = field(default_factory=dict)
    camera_noise: dict = field(default_factory=dict)
    verification: str = "planar"
    base_dir: str = "."

    def to_dict(self) -> dict:
        return {"id": self.id, "case": self.case, "kind": self.kind, "target": self.target, "seed": self.seed,
                "settings": dict(self.settings), "camera_noise": dict(self.camera_noise),
                "verification": self.verification}


@dataclass(frozen=True)
class SuiteSpec:
    name: str
    seed: int
    verification: str
    runs: tuple[RunSpec, ...]
    path: str
    cases: tuple[dict, ...]
    #: How many of the worst runs get media in the report (0: none).
    media: int = MEDIA_RUNS


def _number(value, where: str, low: float = 0.0, integer: bool = False, high: Optional[float] = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            (isinstance(value, float) and not math.isfinite(value)):
        raise InvalidParameterError(f"suite {where} must be a finite number, got {quoted(value)}")
    if integer and int(value) != value:
        raise InvalidParameterError(f"suite {where} must be an integer, got {quoted(value)}")
    if value < low or (high is not None and value > high):
        show = lambda v: str(int(v)) if integer else f"{v:g}"  # noqa: E731 - an integer's bounds exactly
        bound = f">= {show(low)}" if high is None else f"from {show(low)} to {show(high)}"
        raise InvalidParameterError(f"suite {where} must be {bound}, got {quoted(value)}")
    return int(value) if integer else float(value)


def _mapping(value, where: str, allowed) -> dict:
    if not isinstance(value, dict):
        raise InvalidParameterError(f"suite {where} must be a mapping, got {type(value).__name__}")
    unknown = sorted((k for k in value if k not in allowed), key=str)
    if unknown:
        raise InvalidParameterError(f"suite {where}: unknown key {quoted(unknown[0])}; known: {', '.join(allowed)}")
    return value


def _settings(value, where: str) -> dict:
    out = {}
    for key, v in _mapping({} if value is None else value, where, SETTINGS).items():
        if key == "weights":
            if not isinstance(v, list) or len(v) != 2:
                raise InvalidParameterError(f"suite {where}.weights must be [w1, w2], got {quoted(v)}")
            out[key] = [_number(w, f"{where}.weights") for w in v]
        elif key == "fingers":
            out[key] = _number(v, f"{where}.fingers", 3, integer=True, high=MAX_FINGERS)
        elif key == "touch":  # the camera runs' touch localisation (ExecutionParams.localise_by_touch)
            if not isinstance(v, bool):
                raise InvalidParameterError(f"suite {where}.touch must be true or false, got {quoted(v)}")
            out[key] = v
        else:
            out[key] = _number(v, f"{where}.{key}", MIN_LENGTH, high=MAX_LENGTH)
    return out


def _check_file(file: Path, path: str) -> str:
    """The text of the suite file: a regular file (not a pipe), readable, not too large."""
    try:
        info = os.stat(file)
    except OSError:
        raise InvalidParameterError(f"suite file not found: {quoted_path(str(path))}") from None
    if not stat.S_ISREG(info.st_mode):
        raise InvalidParameterError(f"suite file {quoted_path(str(path))} is not a regular file (a folder, pipe or device)")
    if info.st_size > MAX_SUITE_BYTES:
        raise InvalidParameterError(f"suite file {quoted_path(str(path))} has {info.st_size} bytes, more than the "
                                    f"{MAX_SUITE_BYTES} a suite file may have")
    try:
        return file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        reason = error.strerror if isinstance(error, OSError) else "it is not UTF-8 text"
        raise InvalidParameterError(f"suite file {quoted_path(str(path))} cannot be read: {reason}") from None


#: A run of digits too long for Python to read as an integer (it reads at most 4300).
_LONG_DIGITS = re.compile(r"\d{4300,}")


#: A number with an exponent as YAML 1.2 and the command line read it (``1e-3``, ``-5E+2``,
#: ``2.5e3``): PyYAML (YAML 1.1) wants a dot and a signed exponent and reads the rest as text.
_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+$")


def _loader():
    """PyYAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the last) and
    reading every exponent form as a number (``_EXPONENT_FLOAT``)."""
    import yaml

    class Loader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":  # "<<: *base": its keys may be overridden
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    twice = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: PyYAML says so itself
                    continue
                if twice:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {quoted(key)} is given twice (line {key_node.start_mark.line + 1})",
                        key_node.start_mark)
            return super().construct_mapping(node, deep)

    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT, list("-+0123456789."))
    return Loader


def _parse(text: str, path: str):
    """The YAML of a suite file; one error naming the problem (the line of a too long number)."""
    import yaml

    name = quoted_path(str(path))
    try:
        data = yaml.load(text, Loader=_loader())  # noqa: S506 - a safe loader
    except yaml.YAMLError as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise InvalidParameterError(f"suite file {name} is not valid YAML: {first}") from None
    except RecursionError:
        raise InvalidParameterError(f"suite file {name} nests its values too deeply to be read") from None
    except ValueError:  # an integer beyond what Python reads
        found = _LONG_DIGITS.search(text)
        where = f"line {text.count(chr(10), 0, found.start()) + 1}: " if found else ""
        raise InvalidParameterError(f"suite file {name}: {where}a number of "
                                    f"{len(found[0]) if found else 'too many'} digits cannot be read") from None
    _count_values(data, name)
    return data


def _count_values(data, name: str) -> None:
    """At most MAX_SUITE_NODES values, counting each alias where it is used."""
    todo, seen = [data], 0
    while todo:
        value = todo.pop()
        seen += 1
        if seen > MAX_SUITE_NODES:
            raise InvalidParameterError(f"suite file {name} holds more than {MAX_SUITE_NODES} values once its "
                                        "aliases are followed")
        if isinstance(value, dict):
            todo += list(value.keys()) + list(value.values())
        elif isinstance(value, (list, tuple)):
            todo += list(value)


def run_seed(seed: int, case: int, index: int) -> int:
    """The seed of run ``index`` of case ``case`` of a suite with seed ``seed``."""
    return int(np.random.SeedSequence([seed, case, index]).generate_state(1)[0])


def load_suite(path: str, data_root: Optional[str] = None) -> SuiteSpec:
    """The suite in the YAML file ``path`` with its runs expanded; one error naming any bad value.

    ``data_root`` (``--data-root``): the folder the cases' input files may lie in (default: the
    suite file's own folder; :mod:`drakegrasp.suites.checks`)."""
    if not isinstance(path, str) or not path:
        raise InvalidParameterError(f"suite file must be a file name, got {quoted(path)}")
    file = Path(path)
    data = _parse(_check_file(file, path), path)
    root = checks.data_root(file, data_root)
    top = _mapping(data, "file", ("name", "seed", "verification", "media", "defaults", "cases"))
    name = top.get("name", file.stem)
    if not isinstance(name, str) or not name:
        raise InvalidParameterError(f"suite name must be a non-empty string, got {quoted(name)}")
    seed = _number(top.get("seed", 0), "seed", 0, integer=True, high=MAX_SEED)
    verification = top.get("verification", "planar")
    if not isinstance(verification, str) or verification not in VERIFICATIONS:
        raise InvalidParameterError(f"suite verification must be one of {', '.join(VERIFICATIONS)}, "
                                    f"got {quoted(verification)}")
    media = _number(top.get("media", MEDIA_RUNS), "media", 0, integer=True, high=MAX_MEDIA_RUNS)
    defaults = _settings(top.get("defaults"), "defaults")
    cases = top.get("cases")
    if not isinstance(cases, list) or not cases:
        raise InvalidParameterError("suite cases must be a non-empty list")
    base = Path(os.path.abspath(file.parent))  # absolute: a Dask worker may start elsewhere
    runs: list = []
    for c, case in enumerate(cases):
        runs += _expand(case, c, seed, verification, defaults, base, root, MAX_RUNS - len(runs))
    return SuiteSpec(name, seed, verification, tuple(runs), str(file), tuple(cases), media)


def _count(value, where: str, room: int) -> int:
    """A case's number of runs, at least 1 and at most ``room`` (what MAX_RUNS leaves), read
    before any run is made."""
    n = _number(value, where, 1, integer=True)
    if n > room:
        raise InvalidParameterError(f"suite {where} {quoted(n)} would make more than {MAX_RUNS} runs in all "
                                    f"(room for {room} more)")
    return n


def _expand(case, c: int, seed: int, verification: str, defaults: dict, base: Path, root: Path,
            room: int) -> list[RunSpec]:
    from drakegrasp.catalog import example_names

    where = f"cases[{c}]"
    if room < 1:
        raise InvalidParameterError(f"suite {where}: the cases before it already make {MAX_RUNS} runs, the most "
                                    "a suite may have")
    if not isinstance(case, dict):
        raise InvalidParameterError(f"suite {where} must be a mapping, got {type(case).__name__}")
    kinds = [k for k in KINDS if k in case]
    if len(kinds) != 1:
        raise InvalidParameterError(f"suite {where} needs exactly one of {', '.join(KINDS)}, got {sorted(case)}")
    kind = kinds[0]
    if verification == "full" and kind not in FULL_KINDS:
        raise InvalidParameterError(f"suite {where}: verification full executes the grasp in the cell, which holds "
                                    f"the built-in parts and examples only ({' and '.join(FULL_KINDS)} cases), "
                                    f"not {kind} cases")
    allowed = {"part": ("part", "poses", "camera_noise", "settings"), "example": ("example", "settings"),
               "image": ("image", "pixel_size", "settings"), "outline": ("outline", "units", "settings"),
               "shapes": ("shapes", "settings")}[kind]
    _mapping(case, where, allowed)
    settings = {**defaults, **_settings(case.get("settings"), f"{where}.settings")}
    make = lambda index, target, noise=None: RunSpec(  # noqa: E731
        f"{c:03d}-{index:04d}", c, kind, target, run_seed(seed, c, index), settings, noise or {}, verification,
        str(base))
    if kind in ("part", "example"):
        name = case[kind]
        if not isinstance(name, str) or name not in example_names():
            raise InvalidParameterError(f"suite {where}.{kind} {quoted(name)} is unknown; known: "
                                        f"{', '.join(example_names())}")
        checks.check_work(kind, name, settings, where)
        if kind == "example":
            return [make(0, name)]
        poses = _count(case.get("poses", 1), f"{where}.poses", room)
        given = case.get("camera_noise")
        noise = {k: _number(v, f"{where}.camera_noise.{k}", high=CAMERA_NOISE_MAX[k])
                 for k, v in _mapping({} if given is None else given, f"{where}.camera_noise", CAMERA_NOISE).items()}
        return [make(i, name, noise) for i in range(poses)]
    if kind in ("image", "outline"):
        target = case[kind]
        path = checks.input_file(base, target, root, f"{where}.{kind}")
        extra = {}
        if kind == "image":
            if "pixel_size" not in case:
                raise InvalidParameterError(f"suite {where}: an image needs pixel_size (m per pixel)")
            extra["pixel_size"] = _number(case["pixel_size"], f"{where}.pixel_size", MIN_LENGTH, high=MAX_LENGTH)
        if kind == "outline" and "units" in case:
            if not isinstance(case["units"], str) or case["units"] not in OUTLINE_UNITS:
                raise InvalidParameterError(f"suite {where}.units must be one of {', '.join(OUTLINE_UNITS)}, "
                                            f"got {quoted(case['units'])}")
            extra["units"] = case["units"]
        checks.check_work(kind, target, {**settings, **extra}, where, path)
        run = make(0, target)
        return [RunSpec(run.id, c, kind, target, run.seed, {**settings, **extra}, {}, verification, str(base))]
    spec = _mapping(case["shapes"], f"{where}.shapes", ("generator", "count"))
    generator = spec.get("generator")
    if not isinstance(generator, str) or generator not in GENERATORS:
        raise InvalidParameterError(f"suite {where}.shapes.generator must be one of {', '.join(GENERATORS)}, "
                                    f"got {quoted(generator)}")
    count = _count(spec.get("count", 1), f"{where}.shapes.count", room)
    checks.check_work(kind, generator, settings, where)
    return [make(i, generator) for i in range(count)]


def only(spec: SuiteSpec, run_id: Optional[str]) -> tuple[RunSpec, ...]:
    """The runs of ``spec``, or just the one called ``run_id`` (an error naming it if none is)."""
    if run_id is None:
        return spec.runs
    chosen = tuple(r for r in spec.runs if r.id == run_id)
    if not chosen:
        raise InvalidParameterError(f"suite {quoted(spec.name)} has no run {quoted(run_id)} (ids run from "
                                    f"{spec.runs[0].id} to {spec.runs[-1].id})")
    return chosen
