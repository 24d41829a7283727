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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from drakegrasp.errors import InvalidParameterError

#: What ``verification`` may say.
VERIFICATIONS = ("planar", "full", "none")
#: The case kinds ``verification: full`` takes: those the Drake cell holds (``models/``).
FULL_KINDS = ("part", "example")
#: The generators of ``shapes`` cases.
GENERATORS = ("random-notched",)
#: The case kinds, by their key.
KINDS = ("part", "example", "image", "outline", "shapes")
#: Planner settings a suite's ``defaults`` (or a case's ``settings``) may give.
SETTINGS = ("spacing", "delta_g", "finger_radius", "fingers", "pixel_size", "weights")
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
#: Most runs one suite may expand to (a guard against a typo such as ``count: 5000000``).
MAX_RUNS = 100_000
#: How many of the worst runs the report repeats for their media, unless the suite's ``media``
#: says otherwise (each costs about one run again, with its recording).
MEDIA_RUNS = 3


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


def _number(value, where: str, low: float = 0.0, integer: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidParameterError(f"suite {where} must be a finite number, got {value!r}")
    if integer and int(value) != value:
        raise InvalidParameterError(f"suite {where} must be an integer, got {value!r}")
    if value < low:
        raise InvalidParameterError(f"suite {where} must be >= {low:g}, got {value!r}")
    return int(value) if integer else float(value)


def _mapping(value, where: str, allowed) -> dict:
    if not isinstance(value, dict):
        raise InvalidParameterError(f"suite {where} must be a mapping, got {type(value).__name__}")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise InvalidParameterError(f"suite {where}: unknown key {unknown[0]!r}; known: {', '.join(allowed)}")
    return value


def _settings(value, where: str) -> dict:
    out = {}
    for key, v in _mapping(value or {}, where, SETTINGS).items():
        if key == "weights":
            if not isinstance(v, list) or len(v) != 2:
                raise InvalidParameterError(f"suite {where}.weights must be [w1, w2], got {v!r}")
            out[key] = [_number(w, f"{where}.weights") for w in v]
        elif key == "fingers":
            out[key] = _number(v, f"{where}.fingers", 3, integer=True)
        else:
            if _number(v, f"{where}.{key}") <= 0:
                raise InvalidParameterError(f"suite {where}.{key} must be positive, got {v!r}")
            out[key] = float(v)
    return out


def run_seed(seed: int, case: int, index: int) -> int:
    """The seed of run ``index`` of case ``case`` of a suite with seed ``seed``."""
    return int(np.random.SeedSequence([seed, case, index]).generate_state(1)[0])


def load_suite(path: str) -> SuiteSpec:
    """The suite in the YAML file ``path`` with its runs expanded; one error naming any bad value."""
    import yaml

    file = Path(path)
    if not file.is_file():
        raise InvalidParameterError(f"suite file not found: {str(path)!r}")
    try:
        data = yaml.safe_load(file.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise InvalidParameterError(f"suite file {str(path)!r} is not valid YAML: {first}") from None
    top = _mapping(data, "file", ("name", "seed", "verification", "media", "defaults", "cases"))
    name = top.get("name", file.stem)
    if not isinstance(name, str) or not name:
        raise InvalidParameterError(f"suite name must be a non-empty string, got {name!r}")
    seed = _number(top.get("seed", 0), "seed", 0, integer=True)
    verification = top.get("verification", "planar")
    if verification not in VERIFICATIONS:
        raise InvalidParameterError(f"suite verification must be one of {', '.join(VERIFICATIONS)}, "
                                    f"got {verification!r}")
    media = _number(top.get("media", MEDIA_RUNS), "media", 0, integer=True)
    defaults = _settings(top.get("defaults"), "defaults")
    cases = top.get("cases")
    if not isinstance(cases, list) or not cases:
        raise InvalidParameterError("suite cases must be a non-empty list")
    runs = []
    for c, case in enumerate(cases):
        runs += _expand(case, c, seed, verification, defaults, file.parent)
        if len(runs) > MAX_RUNS:
            raise InvalidParameterError(f"suite expands to more than {MAX_RUNS} runs (at case {c})")
    return SuiteSpec(name, seed, verification, tuple(runs), str(file), tuple(cases), media)


def _expand(case, c: int, seed: int, verification: str, defaults: dict, base: Path) -> list[RunSpec]:
    from drakegrasp.catalog import example_names

    where = f"cases[{c}]"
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
        if name not in example_names():
            raise InvalidParameterError(f"suite {where}.{kind} {name!r} is unknown; known: {', '.join(example_names())}")
        if kind == "example":
            return [make(0, name)]
        poses = _number(case.get("poses", 1), f"{where}.poses", 1, integer=True)
        noise = {k: _number(v, f"{where}.camera_noise.{k}")
                 for k, v in _mapping(case.get("camera_noise") or {}, f"{where}.camera_noise", CAMERA_NOISE).items()}
        return [make(i, name, noise) for i in range(poses)]
    if kind in ("image", "outline"):
        target = case[kind]
        if not isinstance(target, str) or not (base / target).is_file():
            raise InvalidParameterError(f"suite {where}.{kind}: file not found: {target!r} (relative to the suite file)")
        extra = {}
        if kind == "image":
            if "pixel_size" not in case:
                raise InvalidParameterError(f"suite {where}: an image needs pixel_size (m per pixel)")
            extra["pixel_size"] = _number(case["pixel_size"], f"{where}.pixel_size")
        if kind == "outline" and "units" in case:
            if case["units"] not in ("mm", "m", "in"):
                raise InvalidParameterError(f"suite {where}.units must be mm, m or in, got {case['units']!r}")
            extra["units"] = case["units"]
        run = make(0, target)
        return [RunSpec(run.id, c, kind, target, run.seed, {**settings, **extra}, {}, verification, str(base))]
    spec = _mapping(case["shapes"], f"{where}.shapes", ("generator", "count"))
    if spec.get("generator") not in GENERATORS:
        raise InvalidParameterError(f"suite {where}.shapes.generator must be one of {', '.join(GENERATORS)}, "
                                    f"got {spec.get('generator')!r}")
    count = _number(spec.get("count", 1), f"{where}.shapes.count", 1, integer=True)
    if count > MAX_RUNS:
        raise InvalidParameterError(f"suite {where}.shapes.count must be at most {MAX_RUNS}, got {count}")
    return [make(i, spec["generator"]) for i in range(count)]


def only(spec: SuiteSpec, run_id: Optional[str]) -> tuple[RunSpec, ...]:
    """The runs of ``spec``, or just the one called ``run_id`` (an error naming it if none is)."""
    if run_id is None:
        return spec.runs
    chosen = tuple(r for r in spec.runs if r.id == run_id)
    if not chosen:
        raise InvalidParameterError(f"suite {spec.name!r} has no run {run_id!r} (ids run from "
                                    f"{spec.runs[0].id} to {spec.runs[-1].id})")
    return chosen
