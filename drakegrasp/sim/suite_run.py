"""One run of a suite: its input -> plan -> check of the best grasp; a JSON-ready row.

A ``part`` run draws its pose on the table from its seed, renders the palm camera's first
image, applies the case's camera errors (image noise, blur and exposure; an error of the
camera's believed pose and focal length), plans on that image, carries the best grasp to the
true part with the true pose, asks the planner's own verdict of it on the true outline, and
checks it in the planar contact simulation. ``example``, ``image``, ``outline`` and ``shapes``
runs plan their input directly and check the best grasp on the same body. Nothing here varies
between two runs of the same spec but the timings, which are kept apart (``row["timings_s"]``
is removed by the runner into its own file), so the rows of a pool and of a Dask cluster are
the same. With ``verification: full`` a ``part`` or ``example`` run is instead executed in the
cell (:mod:`drakegrasp.sim.full_check`): the first image with the case's camera errors, the
plan, probing, grasp and lift, then the loads and the shake; its row adds the execution's
outcome, and its ``simulation`` is the full check's verdict as ``verify --check full`` gives it. A part run's row also records the camera errors it drew (``camera_errors``, see
:data:`drakegrasp.suites.spec.CAMERA_ERRORS`), so that the report can set success against each.

:func:`capture_media` repeats one run with media on (never during the suite itself): the image
the planner got (the palm camera's, perturbed, for a part run; the input image, or a drawing of
the input outline, for the others), the plan plot's data (drawn by the media step,
:mod:`drakegrasp.suites.media`) and a Meshcat recording of the check as one static HTML page,
framed on the grasp (:mod:`drakegrasp.sim.recording`). None of it goes into the row.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np

from drakegrasp.verification.planar_params import PlanarCheckParams

#: Fields of a planar verdict measured by the wall clock: kept out of the rows (into the timings).
WALL_CLOCK_FIELDS = ("wall_time_s", "cpu_time_s")
#: Digits kept of every float in a row (m, rad): far below any tolerance, and the same on every
#: worker.
ROW_DIGITS = 12
#: The planar check of a camera run (``part``): the fingers close on the true part along their
#: approach (:mod:`drakegrasp.verification.closing`), so the part moves into the grasp's own
#: equilibrium while they close, as it does in the cell; settling may then move it as far as a
#: disturbance may (``max_displacement``, ``max_rotation``), not only the planned pose's tolerance.
#: What follows (loads, releases, the residual) is judged as in every check.
CAMERA_RUN_CHECK = replace(PlanarCheckParams(), max_settle_displacement=PlanarCheckParams.max_displacement,
                           max_settle_rotation=PlanarCheckParams.max_rotation)
#: Standard deviation (m) of a touch's measured travel in a camera run's planar model of the touch
#: localisation (:mod:`drakegrasp.execution.touch`): twice the largest error of the cell's probed
#: heights (24 to 48 micrometres), whose guarded moves stop on the same force estimate.
TOUCH_ERROR = 50e-6


#: Key of a media run's plots in ``media`` (drawn by :mod:`drakegrasp.suites.media`, not here).
PLOTS = "plots"


def _round(value):
    if isinstance(value, float):
        return round(value, ROW_DIGITS)
    if isinstance(value, dict):
        return {k: _round(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_round(v) for v in value]
    if isinstance(value, np.generic):
        return _round(value.item())
    return value


def _planner_params(settings: dict, example):
    """The run's PlannerParams and spacing: the example's own settings (a real part's from
    :func:`~drakegrasp.catalog.settings.grasp_settings`), the suite's settings winning."""
    from drakegrasp.suites.checks import planner_params

    params = planner_params(settings, example.finger_radius, example.path_displacement, example.n_fingers)
    return params, settings.get("spacing", example.spacing)


def _noisy(image, noise: dict, rng):
    """The camera image as the planner gets it: pixel noise, blur and exposure on the grey levels,
    and the believed camera pose and focal length off by the drawn errors. Returns the image and
    the errors (the names of :data:`~drakegrasp.suites.spec.CAMERA_ERRORS`): the drawn ones
    (exposure, height, x, y, yaw and focal errors) and the fixed ones (pixel and blur sigma)."""
    import cv2

    from drakegrasp.cell.camera import PinholeIntrinsics

    exposure = rng.normal(0.0, noise.get("exposure", 0.0))
    colour = image.color.astype(np.float64) * (1.0 + exposure)
    if noise.get("blur_sigma", 0.0) > 0:
        colour = cv2.GaussianBlur(colour, (0, 0), noise["blur_sigma"])
    colour = colour + rng.normal(0.0, noise.get("pixel_sigma", 0.0), colour.shape)
    X_TC = image.X_TC.copy()
    yaw = rng.normal(0.0, noise.get("yaw_error", 0.0))
    c, s = np.cos(yaw), np.sin(yaw)
    X_TC[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ X_TC[:3, :3]
    xy = rng.normal(0.0, noise.get("xy_error", 0.0), 2)
    X_TC[:2, 3] += xy
    height = rng.normal(0.0, noise.get("height_error", 0.0))
    X_TC[2, 3] += height
    k = image.intrinsics
    focal = rng.normal(0.0, noise.get("focal_error", 0.0))
    f = 1.0 + focal
    errors = {"pixel_sigma": noise.get("pixel_sigma", 0.0), "blur_sigma": noise.get("blur_sigma", 0.0),
              "exposure": exposure, "height_error": height, "x_error": xy[0], "y_error": xy[1],
              "yaw_error": yaw, "focal_error": focal}
    return replace(image, color=np.clip(np.rint(colour), 0, 255).astype(np.uint8), X_TC=X_TC,
                   intrinsics=PinholeIntrinsics(k.width, k.height, k.fx * f, k.fy * f, k.cx, k.cy)), \
        {key: float(value) for key, value in errors.items()}


def _best_geometry(result):
    from drakegrasp.verification.ranking import ranked

    found = ranked(result, 1)
    return found[0] if found else (None, None)


class _UnsimulatedVerdict:
    """The row's ``simulation`` of a grasp with a verdict but no simulated contact: "not simulated"
    (no try of the contact solver could simulate it) or "mobile" (a camera run's fingertip came
    down on the part)."""

    def __init__(self, verdict: str, reason: str):
        self.verdict, self.reason = verdict, reason

    def to_dict(self) -> dict:
        return {"verdict": self.verdict, "reasons": [self.reason]}


def _check(verification: str, body, geometry, finger_radius: float, n_fingers: int, media=None, params=None):
    """The verdict of the suite's ``verification`` on ``geometry`` (None for ``none``), and with
    ``media`` its recording. The one place a run's check is chosen: a 3D check after the
    execution (``verification: full``) is one more branch here, a name in
    :data:`drakegrasp.suites.spec.VERIFICATIONS`, and a recording into ``media`` the same way."""
    if verification == "none" or geometry is None:
        return None
    from drakegrasp.sim.planar_check import PlanarCheck
    from drakegrasp.verification.verdict import NOT_SIMULATED, NotSimulated

    meshcat = None
    if media is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()  # a server on a free port, closed when it is no longer referenced
    try:
        verdict = PlanarCheck(body, finger_radius, n_fingers, params, meshcat=meshcat).check(geometry)
    except NotSimulated as error:  # a verdict of its own (the report counts it apart), not a failed run
        return _UnsimulatedVerdict(NOT_SIMULATED, str(error))
    if meshcat is None:
        return verdict
    from drakegrasp.sim.recording import frame_planar_check

    frame_planar_check(meshcat, body, geometry, finger_radius)
    media["recording.html"] = meshcat.StaticHtml()
    return verdict


def _png_of_image(image: np.ndarray) -> bytes:
    """PNG bytes of a grey (H x W) or RGB (H x W x 3) uint8 image."""
    import cv2

    pixels = image if image.ndim == 2 else cv2.cvtColor(np.ascontiguousarray(image[..., :3]), cv2.COLOR_RGB2BGR)
    ok, data = cv2.imencode(".png", pixels)
    if not ok:
        raise RuntimeError("could not encode the image as PNG")
    return data.tobytes()


def _plan_media(media, model, result, title: str) -> None:
    """The plan plot's data (``plan.png`` under :data:`PLOTS`): the media step draws it, so that
    this Drake-layer module needs no front end."""
    if media is not None:
        media.setdefault(PLOTS, {})["plan.png"] = {"kind": "plan", "model": model, "result": result, "title": title}


def _full_run(spec, rng, row: dict, media=None) -> None:
    """``verification: full``: the part at its drawn pose in the cell, the first image as the
    case's camera errors make it, planned, executed (probing, grasp, lift), loaded and shaken."""
    from drakegrasp.cell.scenario import Scenario
    from drakegrasp.sim.full_check import full_check

    def perceive(view):
        image, row["camera_errors"] = _noisy(view.image, spec.camera_noise, rng)
        if media is not None:
            media["input.png"] = _png_of_image(image.gray)
        return replace(view, image=image)

    meshcat = None
    if media is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    from drakegrasp.execution.params import ExecutionParams

    checked = full_check(Scenario(part=spec.target, seed=spec.seed % (2 ** 31)), meshcat=meshcat,
                         perceive=perceive if spec.kind == "part" else None,
                         execution_params=ExecutionParams(localise_by_touch=spec.settings.get("touch", True)))
    execution = checked.execution
    camera_plan = execution.camera_plan
    row["plan"] = _plan_summary(camera_plan.camera)
    row["pose"] = {"X_TP": camera_plan.view.X_TP.tolist()}
    on_outline = (camera_plan.comparison or {}).get("camera_best_on_outline")
    row["planner_on_true_outline"] = None if not on_outline else \
        ("immobilizing" if on_outline["immobilizing"] else on_outline["failed_step"])
    _plan_media(media, camera_plan.camera_model, camera_plan.camera_in_model_frame(),
                f"{spec.id}: {spec.target} through the palm camera")
    plan = execution.plan
    row["execution"] = {"executable": plan.executable, "grasp_rank": plan.grasp_rank, "reason": plan.reason,
                        "probe_errors": [p.to_dict()["error"] for p in execution.probes],
                        "message": execution.message, "touch": _touch_summary(execution)}
    if camera_plan.camera.best is not None:
        row["simulation"] = checked.verdict.to_dict()
    if meshcat is not None:
        media["recording.html"] = meshcat.StaticHtml()


def _touch_summary(execution) -> Optional[dict]:
    """What the touches of an executed run did, for its row: whether the grasp was carried by
    their correction ("yes", or why not), the correction, and how far they moved the part (m, rad;
    from the simulated part's pose); why there were none where the plan has none, and None where
    the touches were switched off."""
    touching = execution.touching
    if touching is None:
        touches = execution.plan.touches
        return None if touches is None else {"correction_applied": f"no touches: {touches.reason}"}
    correction = None if touching.localisation is None else touching.localisation.correction
    return {"correction_applied": execution.correction_applied,
            "correction": None if correction is None else correction.to_dict(),
            "part_shift": touching.part_shift, "part_turn": touching.part_turn}


def _part_run(spec, rng, row: dict, media=None) -> None:
    from drakegrasp.catalog import get_example
    from drakegrasp.cell.camera import view_of
    from drakegrasp.cell.camera_planning import plan_camera_image, planner_params_for
    from drakegrasp.cell.scenario import Scenario
    from drakegrasp.cell.station import make_station
    from drakegrasp.planning import prepare
    from drakegrasp.planning.check_grasp import check_grasp
    from drakegrasp.planning.result import INSIDE_OUT
    from drakegrasp.geometry.edges import edge_model_from_shape
    from drakegrasp.sim.planar_check import part_body
    import shapely.affinity

    from drakegrasp.execution.facts import fingertip_of
    from drakegrasp.execution.params import ExecutionParams
    from drakegrasp.execution.positions import MaterialQueries, drop_point
    from drakegrasp.execution.touch import corrected_points, corrected_vectors
    from drakegrasp.execution.touch_plan import too_light_to_touch
    from drakegrasp.verification.closing import close_on_part, lowered_onto_part
    from drakegrasp.verification.verdict import MOBILE, GraspGeometry

    station = make_station(Scenario(part=spec.target, seed=spec.seed % (2 ** 31)))
    view = view_of(station)
    image, row["camera_errors"] = _noisy(view.image, spec.camera_noise, rng)
    seen = replace(view, image=image)
    if media is not None:  # the grey image, which is what the vision gets
        media["input.png"] = _png_of_image(image.gray)
    # the part's own settings for the cell's fingertip, as execution plans with them
    overrides = {k: v for k, v in (("finger_radius", spec.settings.get("finger_radius")),
                                   ("path_displacement", spec.settings.get("delta_g")),
                                   ("spacing", spec.settings.get("spacing")),
                                   ("n_fingers", spec.settings.get("fingers"))) if v is not None}
    params, spacing = planner_params_for(seen, **overrides)
    result, model = plan_camera_image(seen, params, spacing)
    row["plan"] = _plan_summary(result)
    row["pose"] = {"X_TP": view.X_TP.tolist()}
    _plan_media(media, model, result, f"{spec.id}: {spec.target} through the palm camera")
    geometry, _ = _best_geometry(result)
    if geometry is None:
        return
    # the best grasp carried to the true part: camera-model frame -> T (believed, + shift) -> P (true
    # pose, p_P = A p_T + t), the points and the camera's outline alike
    shift = seen.image.X_TC[:2, 3]
    X_PT = np.linalg.inv(view.X_TP)
    A, t = X_PT[:2, :2], X_PT[:2, 3]
    contacts = np.array([A @ (np.asarray(c) + shift) + t for c in geometry.contacts])
    normals = np.array([A @ np.asarray(n) for n in geometry.normals])
    believed = GraspGeometry.of(contacts, contacts + params.finger_radius * normals, normals)
    example = get_example(spec.target)
    truth = edge_model_from_shape(example.shape, spacing)
    on_outline = check_grasp(prepare(truth, params), contacts, result.best.type == INSIDE_OUT)
    row["planner_on_true_outline"] = "immobilizing" if on_outline.immobilizing else on_outline.failed_step
    # each finger is lowered at its Drop point, planned on what the camera saw, then closes
    tip = fingertip_of(station.cell.fingertip)
    seen_material = shapely.affinity.affine_transform(model.material, [*A[0], *A[1], *(A @ shift + t)])
    execution = ExecutionParams(localise_by_touch=spec.settings.get("touch", True))
    queries = MaterialQueries(seen_material, tip.radius)
    drops = [drop_point(queries, c, n, tip, execution) for c, n in zip(contacts, normals)]
    body = part_body(example=example)
    light = too_light_to_touch(body.mass_properties.mass, execution)
    if execution.localise_by_touch and light:
        row["touch"] = {"reason": light}
    elif execution.localise_by_touch:  # the fingers touch the true part's edge; the grasp is carried
        localised = _touched(seen_material, truth.material, params.finger_radius, execution, rng)
        row["touch"] = localised.to_dict()
        if localised.correction is not None:  # as the cell carries it: every position moved with the part
            c = localised.correction
            contacts, normals = corrected_points(contacts, c), corrected_vectors(normals, c)
            drops = [None if d is None else corrected_points([d], c)[0] for d in drops]
            believed = GraspGeometry.of(contacts, contacts + params.finger_radius * normals, normals)
    on_part = lowered_onto_part(truth.material, drops, tip.radius)
    row["fingers_lowered_onto_part"] = list(on_part)
    closed, touched = close_on_part(truth.material, believed, params.finger_radius, starts=drops)
    row["fingers_touched"] = list(touched)
    if any(on_part):  # no simulation: a fingertip comes down on the part's top
        verdict = None if spec.verification == "none" else _UnsimulatedVerdict(
            MOBILE, "finger(s) " + ", ".join(str(i + 1) for i, o in enumerate(on_part) if o) +
            " lowered onto the part: the Drop point planned on the camera's outline lies on the true part")
    else:
        verdict = _check(spec.verification, body, closed, params.finger_radius,
                         params.n_fingers, media, CAMERA_RUN_CHECK)
    row["grasp"] = closed.to_dict()
    row["simulation"] = None if verdict is None else verdict.to_dict()


def _touched(believed, true, radius: float, params, rng):
    """The planar model of the touch localisation: the sites chosen on the ``believed`` material,
    each touch's travel to the ``true`` material, with a sensing error of ``TOUCH_ERROR``."""
    from drakegrasp.execution.touch import localisation_of, touch_sites, touched_travel

    sites, singular, model = touch_sites(believed, radius, params)
    grown = true.buffer(radius, quad_segs=32)
    travels = []
    for site in sites:
        travel = touched_travel(grown, site, params)
        travels.append(travel if not travel else travel + float(rng.normal(0.0, TOUCH_ERROR)))
    return localisation_of(believed, radius, sites, singular, model, travels, params)


def _plan_summary(result) -> dict:
    best = result.best
    return {"n_potential": result.n_potential, "n_immobilizing": result.n_immobilizing,
            "best": None if best is None else {"quality": best.quality, "lambda_mean": best.lambda_mean,
                                               "area": best.area, "type": best.type},
            "message": result.message}


def _direct_run(spec, row: dict, media=None) -> None:
    from drakegrasp.catalog import get_example
    from drakegrasp.geometry.edges import edge_model_from_shape
    from drakegrasp.planning import plan
    from drakegrasp.sim.planar_check import part_body
    from drakegrasp.suites.shapes import GENERATORS

    if spec.kind == "example":
        example = get_example(spec.target)
        params, spacing = _planner_params(spec.settings, example)
        model = edge_model_from_shape(example.shape, spacing)
        body = part_body(example=example)
    elif spec.kind == "shapes":
        example = GENERATORS[spec.target](spec.seed)
        params, spacing = _planner_params(spec.settings, example)
        model = edge_model_from_shape(example.shape, spacing)
        body = part_body(example=example)
    else:
        from drakegrasp.inputs import load_planning_input

        path = str(Path(spec.base_dir) / spec.target)
        settings = spec.settings
        keywords = {"finger_radius": settings.get("finger_radius"), "spacing": settings.get("spacing"),
                    "path_displacement": settings.get("delta_g"), "n_fingers": settings.get("fingers")}
        if spec.kind == "image":
            inp = load_planning_input(image=path, pixel_size=settings["pixel_size"], **keywords)
        else:
            inp = load_planning_input(outline=path, units=settings.get("units"), **keywords)
        model, params = inp.model, inp.planner_params
        body = part_body(model=model)
    if media is not None:
        if spec.kind == "image":
            import cv2

            media["input.png"] = _png_of_image(cv2.cvtColor(cv2.imread(path, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB))
        else:
            media.setdefault(PLOTS, {})["input.png"] = {"kind": "outline", "model": model,
                                                        "title": f"{spec.id}: {spec.kind} {spec.target}"}
    result = plan(model, params)
    row.update({"plan": _plan_summary(result), "planner_on_true_outline": None})
    _plan_media(media, model, result, f"{spec.id}: {spec.kind} {spec.target}")
    geometry, verdict_of_planner = _best_geometry(result)
    if geometry is not None:
        row["planner_on_true_outline"] = verdict_of_planner.verdict if spec.kind != "image" else None
        verdict = _check(spec.verification, body, geometry, params.finger_radius, params.n_fingers, media)
        row["grasp"] = geometry.to_dict()
        row["simulation"] = None if verdict is None else verdict.to_dict()


def _run(spec, media=None) -> dict:
    t = time.perf_counter()
    row = {**spec.to_dict(), "error": None}
    try:
        rng = np.random.default_rng(spec.seed)
        if spec.verification == "full":
            _full_run(spec, rng, row, media)
        elif spec.kind == "part":
            _part_run(spec, rng, row, media)
        else:
            _direct_run(spec, row, media)
    except Exception as error:  # noqa: BLE001 - a failed run is a row with its error
        row["error"] = f"{type(error).__name__}: {error}".splitlines()[0]
        row["traceback_tail"] = traceback.format_exc().strip().splitlines()[-3:]
    row = _round(row)
    row["timings_s"] = {"run": time.perf_counter() - t}
    if isinstance(row.get("simulation"), dict):
        for key in WALL_CLOCK_FIELDS:
            row["timings_s"][f"simulation_{key}"] = row["simulation"].pop(key, None)
    return row


def run_one(spec) -> dict:
    """The row of one run (``spec``: a :class:`~drakegrasp.suites.spec.RunSpec`); a failure is a row
    with its error, never an exception."""
    return _run(spec)


def capture_media(spec) -> dict:
    """Run ``spec`` again with media on: ``{"row": its row (timings apart, as the runner writes
    it), "files": {name: bytes or str}, "plots": {name: data}, "seconds": wall time}``. The files
    (whichever the run reached): ``input.png`` (the image the planner got, or a drawing of the
    input outline) and ``recording.html`` (Meshcat's static page of the check's recording); the
    plots: ``plan.png``'s data (``{"kind": "plan", "model", "result", "title"}``) and, for an
    outline run, ``input.png``'s (``{"kind": "outline", "model", "title"}``), which
    :func:`drakegrasp.suites.media.draw_plots` turns into the files on the same worker. A failure
    is in the row, never an exception."""
    t = time.perf_counter()
    files: dict = {}
    row = _run(spec, files)
    row.pop("timings_s", None)
    plots = files.pop(PLOTS, {})
    return {"row": row, "files": files, "plots": plots, "seconds": time.perf_counter() - t}
