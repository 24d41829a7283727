"""drakegrasp from Python: the functions the command line calls, by the names a notebook uses.

Each is importable from ``drakegrasp`` itself (loaded on first use, so ``import drakegrasp``
imports neither Drake nor the planner), and each returns a result whose ``to_dict()`` is the
matching command's JSON:

- :func:`plan` an image, an outline drawing or a built-in example -> ``PlanResult`` (``plan``);
- :func:`verify` a plan in the planar contact check -> ``PlanarReport`` (``verify``), or a scene's
  executed grasp in the full check (``check="full"``) -> ``FullCheckResult`` (``verify --check full``);
- :func:`plan_scene` a part in the cell through its palm camera (``plan --scene``);
- :func:`execute` the best executable grasp of a scene (``execute``);
- :func:`run_suite` a suite file into a folder (``suite``) -> the report (report.json);
- :func:`load_scenario`, :class:`Scenario` and :func:`make_station` for the cell itself.

A scene is a :class:`~drakegrasp.cell.scenario.Scenario` or the name of a part or example on the
table (``Scenario(part=name)``). Lengths in metres; planner settings by their ``PlannerParams``
names or the input's (``finger_radius``, ``spacing``, ``path_displacement``, ``n_fingers``, ...).
"""

from __future__ import annotations

import os
from dataclasses import fields, replace
from typing import Optional


def _input(source, example, image, outline, settings: dict):
    """The planning input of exactly one of ``source`` (a file: an outline by its extension, else an
    image), ``example``, ``image`` or ``outline``, with the planner settings in ``settings``."""
    from drakegrasp.config import PlannerParams
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.inputs import is_outline_file, load_planning_input

    if source is not None:
        if image is not None or outline is not None:
            raise InvalidParameterError("give the file once: as the first argument, image= or outline=")
        image, outline = (None, source) if is_outline_file(str(source)) else (source, None)
    names = {f.name for f in fields(PlannerParams)}
    planner_settings = {k: settings.pop(k) for k in list(settings) if k in names and k not in
                        ("finger_radius", "path_displacement", "n_fingers", "weights", "segment_mode", "sampling")}
    keywords = {k: settings.pop(k) for k in list(settings) if k in (
        "units", "pixel_size", "intrinsics", "camera_height", "finger_radius", "spacing",
        "path_displacement", "n_fingers", "weights", "scale", "segment_mode", "threshold_level", "sampling",
        "max_candidates", "max_edge_points")}
    if "depth_image" in settings:  # the image is a depth image (``--depth-image``)
        keywords["depth"] = bool(settings.pop("depth_image"))
    if settings:
        raise InvalidParameterError(f"unknown setting(s): {', '.join(sorted(settings))}")
    base = replace(PlannerParams(), **planner_settings)
    return load_planning_input(image=None if image is None else str(image), example=example,
                               outline=None if outline is None else str(outline), planner_params=base, **keywords)


def _name(source, example, image, outline) -> str:
    return example or os.path.basename(str(source or image or outline))


def _scenario(scene):
    from drakegrasp.cell.scenario import Scenario

    return scene if isinstance(scene, Scenario) else Scenario(part=str(scene))


def plan(source=None, *, example: Optional[str] = None, image=None, outline=None, planner: str = "fast",
         **settings):
    """Plan the optimal immobilizing grasp: ``plan("part.svg")``, ``plan(example="square-2")``,
    ``plan("top.png", pixel_size=2e-4)``."""
    from drakegrasp.planning import plan as plan_model

    inp = _input(source, example, image, outline, dict(settings))
    return plan_model(inp.model, inp.planner_params, planner=planner)


def verify(source=None, *, example: Optional[str] = None, image=None, outline=None, scene=None,
           check: str = "planar", contacts=None, sample: Optional[int] = None, rank: Optional[int] = None,
           seed: int = 0, density: Optional[float] = None, with_friction: Optional[float] = None,
           touch: bool = True, **settings):
    """Check a plan in contact simulation. ``check="planar"`` (an image, outline or example): the
    planar check of the best grasp (or ``rank``, ``contacts`` X1 Y1 ..., a ``sample`` of K), with
    and without the fingertips' friction. ``check="full"`` (a ``scene``): the best executable grasp
    executed in the cell (with the touches that correct the camera's pose unless ``touch`` is
    false), lifted, loaded and shaken."""
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.verification.planar_params import FINGERTIP_FRICTION

    if check not in ("planar", "full"):
        raise InvalidParameterError(f"check must be 'planar' or 'full', got {check!r}")
    if check == "full":
        if scene is None or any(x is not None for x in (source, example, image, outline, contacts, sample)):
            raise InvalidParameterError("check='full' checks a scene: give scene= (and at most rank=)")
        from drakegrasp.execution.params import ExecutionParams
        from drakegrasp.sim.full_check import full_check

        return full_check(_scenario(scene), rank=rank, execution_params=ExecutionParams(localise_by_touch=touch))
    if scene is not None:
        raise InvalidParameterError("a scene is checked with check='full'")
    from drakegrasp.sim.verify_planar import verify_planar

    inp = _input(source, example, image, outline, dict(settings))
    return verify_planar(inp, _name(source, example, image, outline), contacts=contacts, sample=sample, rank=rank,
                         seed=seed, density=density,
                         with_friction=FINGERTIP_FRICTION if with_friction is None else with_friction)


def plan_scene(scene, planner_params=None, **overrides):
    """Plan a part in the cell through its palm camera (``plan --scene``): the camera plan, the
    view, and its comparison with the part's true outline."""
    from drakegrasp.cell.camera_planning import plan_through_camera

    return plan_through_camera(_scenario(scene), planner_params, **overrides)


def execute(scene, rank: Optional[int] = None, meshcat=None, verify_top: Optional[int] = None, touch: bool = True):
    """Plan and execute the grasp of a scene's part (the touches that correct the camera's pose
    error unless ``touch`` is false, probing, six finger positions, lift); ``verify_top`` K
    executes the first of the K best grasps that the cell can execute and that the planar check
    holds (``execute --verify planar --verify-top K``)."""
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.sim.execute import execute as execute_scene
    from drakegrasp.verification.loop import check_top

    if verify_top is not None:  # refused before the cell is built
        if rank is not None:
            raise InvalidParameterError(f"verify_top {verify_top!r} chooses the grasp: give it without rank")
        check_top(verify_top)
    from drakegrasp.execution.params import ExecutionParams

    params = ExecutionParams(localise_by_touch=touch)  # refuses a touch that is not true or false
    return execute_scene(_scenario(scene), params, rank=rank, meshcat=meshcat, verify_top=verify_top)


def run_suite(suite, out, *, workers: Optional[int] = None, scheduler: Optional[str] = None,
              resume: bool = False, overwrite: bool = False, media: bool = True, data_root=None) -> dict:
    """Run a suite file into the folder ``out`` as ``drakegrasp suite`` does (the folder owned, the
    work bounded, everything checked before a file is touched); returns its report (report.json).
    Runs lost with their workers raise :class:`~drakegrasp.errors.RunsLostError` (after the report
    of the others is written; ``resume=True`` makes them), as the command exits with status 1.
    From a script, call it under ``if __name__ == "__main__":``: the local pool's workers start
    by importing the calling script."""
    from drakegrasp.errors import RunsLostError
    from drakegrasp.sim.suite_run import capture_media, run_one
    from drakegrasp.suites.runner import SuiteSession
    from drakegrasp.suites.spec import load_suite

    spec = load_suite(str(suite), data_root=None if data_root is None else str(data_root))
    inputs = [os.path.join(r.base_dir, r.target) for r in spec.runs if r.kind in ("image", "outline")]
    with SuiteSession(spec, str(out), spec.runs, mode="resume" if resume else "fresh", overwrite=overwrite,
                      workers=workers, scheduler=scheduler, dask_local=False, inputs=inputs) as session:
        summary = session.run(run_one, progress=False)
        lost = (f"suite {spec.name}: {summary['lost']} runs were lost with their workers "
                f"({summary['lost_error']})")
        if session.folder_as_it_was:
            raise RunsLostError(f"{lost}; {out} is as it was", summary["lost"])
        if media:
            import logging

            drake_log = logging.getLogger("drake")  # no "Meshcat listening ..." line per recording
            level = drake_log.level
            drake_log.setLevel(max(level, logging.WARNING))
            try:
                session.media(capture_media)
            finally:
                drake_log.setLevel(level)
        report = session.report(media=media)
    if summary["lost"]:
        raise RunsLostError(f"{lost}; resume=True runs them again", summary["lost"], report)
    return report
