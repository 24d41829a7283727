"""What a suite's runs may read, and how much work they may imply: checked when the suite loads.

Input files (``image:``, ``outline:``) resolve relative to the suite file and must lie inside its
folder, after every symbolic link is followed, unless the user names a data root
(``drakegrasp suite --data-root DIR``): a suite file from elsewhere cannot make the report read,
or embed, an arbitrary file of the machine. A suite file cannot name a data root itself, for the
same reason. Each input must be a regular, readable file (a pipe would block the runs).

Every run is held to the planner's work limits (:data:`~drakegrasp.config.MAX_CANDIDATES`
potential grasps, :data:`~drakegrasp.config.MAX_EDGE_POINTS` edge points) before anything runs,
as ``plan`` holds its input: a built-in part or example and an outline drawing by their sides
and arcs (:func:`~drakegrasp.inputs.check_shape_work`), an image by its size and pixel size
(:func:`~drakegrasp.inputs.check_image_work`; its segments, known after vision, are checked by
the run itself), generated shapes by the bound of their generator
(:data:`~drakegrasp.suites.shapes.GENERATOR_BOUNDS`), which holds for every shape it draws.
A suite plans within the default limits; a finer spacing than they allow is refused.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Optional

from drakegrasp.errors import DrakeGraspError, InvalidParameterError, quoted_path

#: How a suite's messages say a work limit is met (a suite has no flags to raise them).
SUITE_LIMITS = {"candidates": "a suite plans within the default limits: give its case a larger spacing",
                "edge_points": "a suite plans within the default limits: give its case a larger spacing"}


def data_root(suite_file: Path, given: Optional[str]) -> Path:
    """The folder a suite's inputs must lie in: ``given`` (``--data-root``) or the suite file's."""
    if given is None:
        return Path(os.path.realpath(suite_file.parent))
    if not given:
        raise InvalidParameterError("--data-root '' names no folder")
    if not os.path.isdir(given):
        raise InvalidParameterError(f"--data-root {quoted_path(given)} is not a folder")
    return Path(os.path.realpath(given))


def input_file(base: Path, target, root: Path, where: str) -> Path:
    """The real path of a case's input ``target`` (relative to ``base``, the suite file's folder):
    inside ``root``, a regular readable file; one error naming it otherwise."""
    if not isinstance(target, str) or not target or "\0" in target:
        raise InvalidParameterError(f"suite {where} must be a file name, got {quoted_path(target)}")
    real = Path(os.path.realpath(base / target))
    if not real.is_relative_to(root):
        raise InvalidParameterError(f"suite {where} {quoted_path(target)} lies outside {str(root)!r} (the suite file's "
                                    "folder, or --data-root); give --data-root DIR to read files under DIR")
    try:
        info = os.stat(real)
    except FileNotFoundError:
        raise InvalidParameterError(f"suite {where}: file not found: {quoted_path(target)} (relative to the suite "
                                    "file)") from None
    except OSError as error:
        raise InvalidParameterError(f"suite {where}: cannot read {quoted_path(target)}: {error.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise InvalidParameterError(f"suite {where}: {quoted_path(target)} is not a regular file (a folder, pipe or "
                                    "device)")
    if not os.access(real, os.R_OK):
        raise InvalidParameterError(f"suite {where}: cannot read {quoted_path(target)}: permission denied")
    return real


def planner_params(settings: dict, finger_radius: float, path_displacement: float, n_fingers: int):
    """The PlannerParams a run's settings make over these defaults (as the runs make them)."""
    from dataclasses import replace

    from drakegrasp.config import PlannerParams

    params = PlannerParams(finger_radius=settings.get("finger_radius", finger_radius),
                           path_displacement=settings.get("delta_g", path_displacement),
                           n_fingers=int(settings.get("fingers", n_fingers)))
    if "weights" in settings:
        params = replace(params, weights=tuple(settings["weights"]))
    return params


def check_work(kind: str, target: str, settings: dict, where: str, path: Optional[Path] = None) -> None:
    """Refuse a case whose runs would exceed the planner's work limits (module docstring).
    ``path``: the input file of an image or outline case."""
    from drakegrasp.catalog import get_example
    from drakegrasp.inputs import check_point_counts, check_shape_work

    what = f"suite {where} ({kind} {target!r})"
    try:
        if kind in ("part", "example"):
            ex = get_example(target)
            params = planner_params(settings, ex.finger_radius, ex.path_displacement, ex.n_fingers)
            check_shape_work(ex.shape, settings.get("spacing", ex.spacing), params, what, how=SUITE_LIMITS)
        elif kind == "shapes":
            from dataclasses import fields

            from drakegrasp.catalog.example import Example
            from drakegrasp.suites.shapes import GENERATOR_BOUNDS

            own = {f.name: f.default for f in fields(Example)}  # a generated shape's settings
            params = planner_params(settings, own["finger_radius"], own["path_displacement"], own["n_fingers"])
            spacing = settings.get("spacing", own["spacing"])
            for counts in GENERATOR_BOUNDS[target](spacing):
                check_point_counts(counts, spacing, params, f"{what}, its largest shapes", how=SUITE_LIMITS)
        elif kind == "outline":
            from drakegrasp.geometry.outline_files import load_outline
            from drakegrasp.inputs import OUTLINE_FINGER_RADIUS, OUTLINE_PATH_DISPLACEMENT, OUTLINE_SPACING

            shape = load_outline(path, units=settings.get("units"))
            params = planner_params(settings, OUTLINE_FINGER_RADIUS, OUTLINE_PATH_DISPLACEMENT, 3)
            check_shape_work(shape, settings.get("spacing", OUTLINE_SPACING), params, what, how=SUITE_LIMITS)
        else:
            from drakegrasp.config import PlannerParams, VisionParams
            from drakegrasp.inputs import check_image_work
            from drakegrasp.vision.camera import ImageScale
            from drakegrasp.vision.mask import load_image

            base = PlannerParams()
            planner_params(settings, base.finger_radius, base.path_displacement, base.n_fingers)  # their own checks
            image = load_image(str(path))
            check_image_work(image.shape, ImageScale.from_pixel_size(settings["pixel_size"]),
                             settings.get("spacing", VisionParams().spacing), what, how=SUITE_LIMITS)
    except DrakeGraspError as error:
        text = str(error)
        raise type(error)(text if text.startswith("suite ") else f"{what}: {text}") from None
