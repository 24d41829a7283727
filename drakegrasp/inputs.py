"""What the front ends plan on: an image file, an outline drawing or a built-in example, with its settings.

``load_planning_input`` turns the user's choices (the CLI's flags, or the same
keywords from Python) into an EdgeModel plus the planner and vision parameters,
applying an example's own defaults (or, for an outline drawing, the real parts'
settings) where the user gave none.

Every bad value is an :class:`~drakegrasp.errors.DrakeGraspError` naming it
(by its CLI flag), raised before any work: lengths out of
[``MIN_LENGTH``, ``MAX_LENGTH``], flags that do not apply to the input, and
settings that imply more edge points or potential grasps than the limits
``MAX_EDGE_POINTS`` and ``MAX_CANDIDATES`` of :mod:`drakegrasp.config`, counted
cheaply before the work they bound: :func:`check_shape_work` (a shape's sides
and arcs, before its edge model), :func:`check_image_work` (an image's size
and pixel size, before vision) and :func:`check_model_work` (an image's
segments, before planning).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, replace
from typing import Optional, Sequence

import numpy as np

from drakegrasp.catalog import Example, get_example
from drakegrasp.catalog.settings import outline_settings
from drakegrasp.config import (COMBINATION_WEIGHT, MAX_CANDIDATES, MAX_EDGE_POINTS, MAX_INTRINSICS_PX,
                               MAX_LENGTH, MAX_SCALE, MIN_LENGTH, MIN_SCALE, PlannerParams, VisionParams)
from drakegrasp.errors import ImageError, InvalidParameterError
from drakegrasp.geometry.edges import CONCAVE, EdgeModel, edge_model_from_shape, shape_point_counts

#: Settings an outline drawing is planned with unless flags say otherwise
#: (:func:`~drakegrasp.catalog.settings.outline_settings`): the real parts' s = 0.8 mm and
#: dg = 1.6 mm, R_f = 3.3 mm (the grooved fingertip on a solid part), m.
_OUTLINE = outline_settings()
OUTLINE_SPACING = _OUTLINE.spacing
OUTLINE_PATH_DISPLACEMENT = _OUTLINE.path_displacement
OUTLINE_FINGER_RADIUS = _OUTLINE.finger_radius
#: File name endings read as outline drawings (anything else is an image).
OUTLINE_SUFFIXES = (".dxf", ".svg")
#: numpy dtype kinds a depth array may have: signed and unsigned integers, floats (real numbers).
DEPTH_DTYPE_KINDS = "iuf"


@dataclass(frozen=True)
class PlanningInput:
    model: EdgeModel
    planner_params: PlannerParams
    vision_params: Optional[VisionParams]
    example: Optional[Example]
    seconds: float


def _choose(value, default):
    return default if value is None else value


def is_outline_file(path: str) -> bool:
    """Whether ``path`` names an outline drawing (by its extension), not an image."""
    return str(path).lower().endswith(OUTLINE_SUFFIXES)


def _check_length(flag: str, value) -> None:
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not MIN_LENGTH <= value <= MAX_LENGTH:
        raise InvalidParameterError(f"{flag} must be a length from {MIN_LENGTH:g} to {MAX_LENGTH:g} m, "
                                    f"got {value!r}")


def _check_count(flag: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidParameterError(f"{flag} must be a whole number >= 1, got {value!r}")


def _check_settings(pixel_size, intrinsics, camera_height, finger_radius, spacing, path_displacement,
                    scale, threshold_level, max_candidates, max_edge_points) -> None:
    """Every number's own range (module docstring), before anything is read."""
    for flag, value in (("--pixel-size", pixel_size), ("--finger-radius", finger_radius),
                        ("--spacing", spacing), ("--delta-g", path_displacement),
                        ("--camera-height", camera_height)):
        _check_length(flag, value)
    if scale is not None and not (isinstance(scale, (int, float)) and MIN_SCALE <= scale <= MAX_SCALE):
        raise InvalidParameterError(f"--scale must be from {MIN_SCALE:g} to {MAX_SCALE:g}, got {scale!r}")
    if threshold_level is not None and not (isinstance(threshold_level, (int, float))
                                            and 0 <= threshold_level <= 255):
        raise InvalidParameterError(f"--threshold must be a grey level from 0 to 255, got {threshold_level!r}")
    if intrinsics is not None:
        values = tuple(intrinsics)
        if len(values) != 4:
            raise InvalidParameterError(f"--intrinsics needs FX FY CX CY (pixels), got {values!r}")
        for name, v in zip(("FX", "FY", "CX", "CY"), values):
            focal = name in ("FX", "FY")
            number = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            if not (number and (0 < v <= MAX_INTRINSICS_PX if focal else abs(v) <= MAX_INTRINSICS_PX)):
                what = (f"a focal length in (0, {MAX_INTRINSICS_PX:g}] pixels" if focal
                        else f"a pixel coordinate from {-MAX_INTRINSICS_PX:g} to {MAX_INTRINSICS_PX:g}")
                raise InvalidParameterError(f"--intrinsics {name} must be {what}, got {v!r}")
    _check_count("--max-candidates", max_candidates)
    _check_count("--max-edge-points", max_edge_points)


def load_planning_input(image: Optional[str] = None, example: Optional[str] = None, *,
                        outline: Optional[str] = None, units: Optional[str] = None,
                        pixel_size: Optional[float] = None, intrinsics: Optional[tuple] = None,
                        camera_height: Optional[float] = None, depth: bool = False,
                        finger_radius: Optional[float] = None, spacing: Optional[float] = None,
                        path_displacement: Optional[float] = None, n_fingers: Optional[int] = None,
                        weights: Optional[tuple] = None, scale: Optional[float] = None,
                        segment_mode: Optional[str] = None, threshold_level: Optional[float] = None,
                        sampling: Optional[str] = None,
                        planner_params: Optional[PlannerParams] = None,
                        vision_params: Optional[VisionParams] = None,
                        max_candidates: int = MAX_CANDIDATES,
                        max_edge_points: int = MAX_EDGE_POINTS) -> PlanningInput:
    """Build the edge model and parameters for one planning run (lengths in metres).

    Exactly one of ``image`` (a grey image file, or with ``depth`` a depth image), ``example``
    (a built-in name) or ``outline`` (a ``.dxf`` or ``.svg`` drawing; ``units`` overrides the
    drawing's). An outline plans with ``OUTLINE_SPACING``, ``OUTLINE_PATH_DISPLACEMENT`` and
    ``OUTLINE_FINGER_RADIUS`` unless given. ``max_candidates`` and ``max_edge_points`` bound the
    work (see the module docstring); ``sampling`` is the edge point rule of analytic shapes.
    """
    t0 = time.perf_counter()
    if sum(x is not None for x in (image, example, outline)) != 1:
        raise InvalidParameterError("give exactly one of an image file, an outline file or an example name")
    _check_settings(pixel_size, intrinsics, camera_height, finger_radius, spacing, path_displacement,
                    scale, threshold_level, max_candidates, max_edge_points)
    base = planner_params or PlannerParams()
    if sampling is not None:
        base = replace(base, sampling=sampling)
    if image is None:
        image_only = [flag for flag, given in (("--pixel-size", pixel_size is not None),
                                               ("--intrinsics", intrinsics is not None),
                                               ("--camera-height", camera_height is not None),
                                               ("--depth-image", bool(depth)),
                                               ("--threshold", threshold_level is not None)) if given]
        if image_only:
            raise InvalidParameterError(f"{', '.join(image_only)} appl{'ies' if len(image_only) == 1 else 'y'} "
                                        "to image input only")
    if units is not None and outline is None:
        raise InvalidParameterError(f"--units {units} applies to outline files (.dxf, .svg) only")
    if scale is not None and example is None:
        raise InvalidParameterError("--scale applies to --example (and --scene) input only")
    if image is not None and base.sampling != "paper":
        raise InvalidParameterError(f"--sampling {base.sampling} applies to --example and outline files; "
                                    "an image's points follow the vision stage's own rule")

    def params(default_r, default_dg, default_n) -> PlannerParams:
        return replace(base, finger_radius=_choose(finger_radius, default_r),
                       path_displacement=_choose(path_displacement, default_dg),
                       n_fingers=_choose(n_fingers, default_n), weights=tuple(_choose(weights, base.weights)),
                       segment_mode=_choose(segment_mode, base.segment_mode))

    limits = (max_candidates, max_edge_points)
    if example is not None or outline is not None:
        if example is not None:
            ex = get_example(example, scale=_choose(scale, 1.0))
            shape, what, s = ex.shape, f"example {example!r}", _choose(spacing, ex.spacing)
            p = params(ex.finger_radius, ex.path_displacement, ex.n_fingers)
        else:
            from drakegrasp.geometry.outline_files import load_outline

            ex, shape, what = None, load_outline(outline, units=units), repr(str(outline))
            s = _choose(spacing, OUTLINE_SPACING)
            p = params(OUTLINE_FINGER_RADIUS, OUTLINE_PATH_DISPLACEMENT, base.n_fingers)
        check_shape_work(shape, s, p, what, *limits)
        model = edge_model_from_shape(shape, s, sampling=p.sampling)
        return PlanningInput(model, p, None, ex, time.perf_counter() - t0)
    vparams = vision_params or VisionParams()
    s = _choose(spacing, vparams.spacing)
    p = params(base.finger_radius, base.path_displacement, base.n_fingers)
    vparams = replace(vparams, spacing=s, threshold_level=_choose(threshold_level, vparams.threshold_level))
    model = _image_model(image, pixel_size, intrinsics, camera_height, depth, vparams, *limits)
    check_model_work(model, p, repr(str(image)), max_candidates)
    return PlanningInput(model, p, vparams, None, time.perf_counter() - t0)


def _image_model(image: str, pixel_size, intrinsics, camera_height, depth: bool, vparams: VisionParams,
                 max_candidates: int, max_edge_points: int) -> EdgeModel:
    """The edge model of an image file, once its scale and size pass the checks."""
    from drakegrasp.vision import edge_model_from_image
    from drakegrasp.vision.camera import ImageScale
    from drakegrasp.vision.mask import load_image

    if intrinsics is not None:
        if pixel_size is not None:
            raise InvalidParameterError("give --pixel-size or --intrinsics with --camera-height, not both")
        if camera_height is None:
            raise InvalidParameterError("--intrinsics needs --camera-height (metres above the table)")
        fx, fy, cx, cy = (float(v) for v in intrinsics)
        for axis, f in (("FX", fx), ("FY", fy)):
            _check_length(f"the pixel size --camera-height / --intrinsics {axis} "
                          f"({camera_height!r} / {f!r})", camera_height / f)
        img_scale = ImageScale.from_intrinsics(fx, fy, cx, cy, camera_height=camera_height)
    elif pixel_size is not None:
        if camera_height is not None and not depth:
            raise InvalidParameterError(f"--camera-height {camera_height!r} goes with --intrinsics (or, with "
                                        "--depth-image, gives the table's distance); with --pixel-size it would be "
                                        "ignored")
        img_scale = ImageScale.from_pixel_size(pixel_size)
    else:
        if camera_height is not None:
            raise InvalidParameterError(f"--camera-height {camera_height!r} needs --intrinsics FX FY CX CY")
        raise InvalidParameterError("image input needs --pixel-size M or --intrinsics FX FY CX CY --camera-height Z")
    array = load_depth_array(image) if depth and str(image).lower().endswith(".npy") else \
        load_image(image, depth=depth)
    check_image_work(array.shape, img_scale, vparams.spacing, repr(str(image)), max_edge_points)
    return edge_model_from_image(array, img_scale, vparams, depth=depth, table_depth=camera_height if depth else None)


def load_depth_array(path: str) -> np.ndarray:
    """A ``.npy`` depth image (metres) as floats; any other content, dtype or rank is an ImageError."""
    from drakegrasp.vision.mask import MAX_IMAGE_PIXELS, load_image

    if not os.path.isfile(path):
        return load_image(path, depth=True)  # its own errors: not found, not a readable file
    try:
        data = np.load(path, mmap_mode="r", allow_pickle=False)
    except (OSError, ValueError, EOFError, TypeError) as error:
        text = str(error).strip().splitlines()
        raise ImageError(f"not a depth array: {path!r} ({text[0] if text else type(error).__name__})") from None
    if not isinstance(data, np.ndarray):
        if hasattr(data, "close"):
            data.close()
        raise ImageError(f"not a depth array: {path!r} is an archive of arrays (.npz); save one array "
                         "with numpy.save")
    if data.dtype.names is not None or data.dtype.kind not in DEPTH_DTYPE_KINDS:
        raise ImageError(f"depth array {path!r} holds {data.dtype} values, not real numbers "
                         "(integers or floats, metres)")
    if data.ndim != 2:
        raise ImageError(f"depth array {path!r} must be 2D (rows x columns), got shape {data.shape}")
    if data.size > MAX_IMAGE_PIXELS:  # before the copy: the file's header says the shape
        raise ImageError(f"depth array {path!r} has {data.shape[1]} x {data.shape[0]} pixels, more than the "
                         f"{MAX_IMAGE_PIXELS} an image may have")
    return np.array(data, dtype=float)


# --- bounded work ---------------------------------------------------------------------------


def _elementary_symmetric(values: Sequence[int], k: int, cap: int) -> int:
    """e_k(values), the sum over every k-subset of the product of its values, saturated at ``cap``."""
    if k < 0 or k > len(values):
        return 0
    e = [1] + [0] * k
    for v in values:
        for j in range(k, 0, -1):
            e[j] = min(e[j] + e[j - 1] * v, cap)
    return e[k]


def potential_grasp_bound(counts: Sequence[tuple[int, bool]], n_fingers: int, mode: str,
                          cap: int) -> tuple[int, int]:
    """(potential grasps, segment combinations) of segments with these (points, concave) counts.

    Counted as :func:`drakegrasp.planning.grasp_points.segment_combinations` chooses the
    segments and the planner counts n_potential (the product of the points of a combination's
    segments, summed), before any contact is found unreachable: an upper bound. Both saturate
    at ``cap``.
    """
    concave = [n for n, c in counts if c]
    other = [n for n, c in counts if not c]
    if mode == "all":
        every = concave + other
        return _elementary_symmetric(every, n_fingers, cap), _elementary_symmetric([1] * len(every), n_fingers, cap)
    if len(concave) >= n_fingers:
        return (_elementary_symmetric(concave, n_fingers, cap),
                _elementary_symmetric([1] * len(concave), n_fingers, cap))
    rest = n_fingers - len(concave)
    product = 1
    for n in concave:
        product = min(product * n, cap)
    return (min(product * _elementary_symmetric(other, rest, cap), cap),
            _elementary_symmetric([1] * len(other), rest, cap))


#: How a message says the limits are raised, by limit (the command line's flags).
RAISE_LIMITS = {"candidates": "raise it with --max-candidates N", "edge_points": "raise it with --max-edge-points N"}


def _check_counts(counts, params: PlannerParams, what: str, spacing: float, max_candidates: int,
                  how: Optional[dict] = None) -> None:
    how = how or RAISE_LIMITS
    cap = max_candidates + 1
    candidates, combos = potential_grasp_bound(counts, params.n_fingers, params.segment_mode, cap)
    settings = f"spacing {spacing:g} m, {params.n_fingers} fingers, --mode {params.segment_mode}"
    more = f"more than the limit of {max_candidates} ({how['candidates']})"
    if candidates > max_candidates:
        about = f"about {candidates:.3g}" if candidates < cap else f"over {max_candidates}"
        raise InvalidParameterError(f"{what} at {settings} implies {about} potential grasps, {more}")
    if combos * COMBINATION_WEIGHT > max_candidates:
        raise InvalidParameterError(f"{what} at {settings} implies {combos} segment combinations, each counted "
                                    f"as {COMBINATION_WEIGHT} potential grasps: {more}")


def check_point_counts(counts: Sequence[tuple[int, bool]], spacing: float, params: PlannerParams, what: str,
                       max_candidates: int = MAX_CANDIDATES, max_edge_points: int = MAX_EDGE_POINTS,
                       how: Optional[dict] = None) -> None:
    """Refuse segments of these (points, concave) counts whose edge points or potential grasps
    exceed the limits; ``how`` (by limit, as :data:`RAISE_LIMITS`) says how to raise them."""
    how = how or RAISE_LIMITS
    n_points = sum(n for n, _ in counts)
    if n_points > max_edge_points:
        raise InvalidParameterError(f"{what} at --spacing {spacing:g} m has {n_points:.3g} edge points, more than "
                                    f"the limit of {max_edge_points} ({how['edge_points']})")
    _check_counts(counts, params, what, spacing, max_candidates, how)


def check_shape_work(shape, spacing: float, params: PlannerParams, what: str,
                     max_candidates: int = MAX_CANDIDATES, max_edge_points: int = MAX_EDGE_POINTS,
                     how: Optional[dict] = None) -> None:
    """Refuse a shape whose edge points (floor(L / s) - 1 per side and arc) or potential grasps
    exceed the limits, before its edge model is built."""
    check_point_counts(shape_point_counts(shape, spacing), spacing, params, what, max_candidates, max_edge_points,
                       how)


def check_image_work(shape: tuple, scale, spacing: float, what: str,
                     max_edge_points: int = MAX_EDGE_POINTS, how: Optional[dict] = None) -> None:
    """Refuse an image whose border, in metres, over the spacing exceeds the edge point limit:
    the points a part as large as the image would carry (a pixel size typed in millimetres
    makes it a thousand times too many), before vision runs."""
    if len(shape) < 2:
        return  # not an image: vision says so
    height, width = int(shape[0]), int(shape[1])
    border = 2.0 * (width * scale.pixel_size_x + height * scale.pixel_size_y)
    n_points = border / spacing
    if n_points > max_edge_points:
        px = max(scale.pixel_size_x, scale.pixel_size_y)
        raise InvalidParameterError(f"{what}: {width}x{height} pixels of {px:g} m (--pixel-size is in metres) "
                                    f"at --spacing {spacing:g} m could carry about {n_points:.3g} edge points, "
                                    f"more than the limit of {max_edge_points} ({(how or RAISE_LIMITS)['edge_points']})")


def check_model_work(model: EdgeModel, params: PlannerParams, what: str,
                     max_candidates: int = MAX_CANDIDATES) -> None:
    """Refuse an edge model (from an image) whose potential grasps exceed the limit, before planning."""
    counts = [(seg.n_points, seg.kind == CONCAVE) for seg in model.segments if seg.n_points > 0]
    _check_counts(counts, params, what, model.spacing, max_candidates)
