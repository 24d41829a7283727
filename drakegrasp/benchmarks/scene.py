"""Benchmark: scene start-up, and the windowed supersampling of the palm camera against the whole view.

``drakegrasp plan --scene NAME`` is timed as a whole process
(:func:`drakegrasp.benchmarks.processes.time_scene_process`). Then, for each scene, the station's colour
image (supersampled only in the window where that can change a pixel,
:class:`drakegrasp.cell.station_systems.SupersampledColor`) is rendered beside the k x k finer
render of the whole view binned as before, and both are planned: the report says how many
pixels differ and by how much, how the two edge models differ
(:func:`drakegrasp.benchmarks.vision.compare_models`), how far each model's points lie from the
part's true outline, and whether the best grasps are the same. Nothing is printed: the report
is returned (Drake layer: it builds stations).
"""

from __future__ import annotations

import os
import time
from typing import Optional

import numpy as np

#: Scenes compared (named scenarios of ``models/scenarios.yaml``, or part and example names at the
#: scenario's default pose) and the scene whose ``plan --scene`` process is timed.
SCENES = ("part1", "part2-random", "part3", "square-1", "square-2", "square-3")
PROCESS_SCENE = "part1"
PROCESS_RUNS = 5
#: Samples per pixel and axis of the bench's whole-view reference render (the scenario's default).
REFERENCE_SUPERSAMPLING = 3
#: Two best grasps are the same when each contact of one lies within this many pixels' footprint
#: of a contact of the other (edge points are about two pixels apart, so a neighbouring edge
#: point is a different grasp) and they are of the same type.
SAME_GRASP_TOLERANCE_PX = 0.25


def outline_distance(model, view, depth_free: bool = True) -> dict:
    """Distances (m) of a camera edge model's points (in T, shifted by the camera's x, y; see
    :class:`drakegrasp.cell.camera_planning.CameraPlan`) from the part's true outline posed at
    ``view.X_TP``: the largest and the median over all points."""
    from shapely import points as shapely_points

    from drakegrasp.catalog import get_example

    shape = get_example(view.part).shape
    outline = shape.polygon(1e-4)
    X_PT = np.linalg.inv(view.X_TP)
    p_T = np.vstack([e.points for e in model.edges]) + view.image.X_TC[:2, 3]
    p_P = p_T @ X_PT[:2, :2].T + X_PT[:2, 3]
    d = outline.boundary.distance(shapely_points(p_P))
    return {"max_m": float(d.max()), "median_m": float(np.median(d))}


def quality_in(result, contacts: np.ndarray, footprint: float) -> Optional[float]:
    """Q_g, over ``result``'s best Q_g, of the first immobilizing grasp of ``result`` in rank order
    (the best, then by decreasing Q_g as :func:`drakegrasp.planning.ranked_grasps` orders them)
    whose contacts lie within ``SAME_GRASP_TOLERANCE_PX`` of ``contacts`` (N x 2, in the result's
    model frame), or None when it has none: how good one plan's choice is in the other plan.

    Read from the immobilizing set's arrays: building every grasp (and its robustness) would
    take gigabytes on a part's hundreds of thousands of grasps."""
    from drakegrasp.planning.planner import best_index

    found, ctx = result.immobilizing, result.context
    if result.best is None or found is None or ctx is None or len(found) == 0:
        return None
    c = ctx.points.contacts[found.points]  # (grasps, fingers, 2)
    if c.shape[1] != len(contacts):
        return None
    offsets = np.linalg.norm(c[:, :, None] - np.asarray(contacts)[None, None], axis=3).min(axis=2).max(axis=1)
    close = offsets <= SAME_GRASP_TOLERANCE_PX * footprint
    best = best_index(result)
    if close[best]:
        return float(found.quality[best]) / result.best.quality
    order = np.lexsort((found.key, -found.quality))
    matches = order[close[order]]
    return float(found.quality[matches[0]]) / result.best.quality if len(matches) else None


def compare_scene(name: str, supersampling: Optional[int] = None,
                  reference_supersampling: Optional[int] = None) -> dict:
    """The windowed and the whole-view supersampled first image of one scene, side by side:
    render seconds, pixel differences, edge models, distance to the true outline, best grasps.

    The station's windowed image is rendered at the scenario's supersampling, or at
    ``supersampling`` when given; the whole view at ``reference_supersampling`` (None: the
    same factor as the windowed image), so that another factor can be measured against the
    default's whole view."""
    from dataclasses import replace

    from drakegrasp.benchmarks.vision import compare_models
    from drakegrasp.cell.camera import render_palm_camera, view_of
    from drakegrasp.cell.camera_planning import plan_camera_image, planner_params_for
    from drakegrasp.cell.station import make_station
    from drakegrasp.cell.scenario_loading import scenario_of
    from drakegrasp.cell.station_systems import block_means, window_camera

    scenario = scenario_of(name)
    if supersampling is not None:
        scenario.supersampling = supersampling
    station = make_station(scenario)
    reference = reference_supersampling or scenario.supersampling
    view = view_of(station)
    context = station.CreateDefaultContext()
    station.hold_defaults(context)
    t = time.perf_counter()
    windowed = render_palm_camera(station, context)
    windowed_s = time.perf_counter() - t
    system = station.GetSubsystemByName("palm_camera.supersampling")
    sub = system.GetMyContextFromRoot(context)
    info = system.get_input_port(0).Eval(sub).data.shape
    t = time.perf_counter()
    query = system.GetInputPort("query_object").Eval(sub)
    camera = window_camera(system.camera, reference, (0, 0, info[1], info[0]))
    whole = block_means(query.RenderColorImage(camera, system.parent_frame_id, system.X_PB).data, reference)[:, :, :3]
    whole_s = time.perf_counter() - t
    window = system.window(system.get_input_port(0).Eval(sub).data)
    diff = np.abs(windowed.color.astype(int) - whole.astype(int)).max(axis=2)
    params, spacing = planner_params_for(view, None)
    plans = {}
    for key, color in (("windowed", windowed.color), ("whole", whole)):
        image = replace(view.image, color=np.ascontiguousarray(color))
        plans[key] = plan_camera_image(replace(view, image=image), params, spacing)
    (rw, mw), (rv, mv) = plans["windowed"], plans["whole"]
    best = lambda r: None if r.best is None else [f.contact for f in r.best.fingers]
    footprint = view.image.pixel_footprint(view.part_height)
    if rw.best is None or rv.best is None:
        offset_px, same, metrics = None, rw.best is None and rv.best is None, None
    else:
        a, b = np.array(best(rw)), np.array(best(rv))
        offset_px = float(np.linalg.norm(a[:, None] - b[None], axis=2).min(axis=1).max() / footprint)
        same = offset_px <= SAME_GRASP_TOLERANCE_PX and rw.best.type == rv.best.type
        metrics = {k: getattr(rw.best, k) / getattr(rv.best, k) - 1 for k in ("lambda_mean", "area", "quality")}
        metrics["windowed_best_in_whole"] = quality_in(rv, a - view.image.X_TC[:2, 3], footprint)
    u0, v0, u1, v1 = window
    return {"name": name, "part": view.part, "supersampling": scenario.supersampling,
            "reference_supersampling": reference, "image_shape": list(windowed.color.shape[:2]),
            "pixel_footprint_m": view.image.pixel_footprint(view.part_height),
            "window": list(window), "window_fraction": (u1 - u0) * (v1 - v0) / (info[0] * info[1]),
            "windowed_s": windowed_s, "whole_s": whole_s, "ratio": whole_s / windowed_s,
            "pixels_differing": int(np.count_nonzero(diff)), "max_level_difference": int(diff.max()),
            "models": compare_models(mw, mv),
            "outline_distance": {"windowed": outline_distance(mw, view), "whole": outline_distance(mv, view)},
            "n_potential": {"windowed": rw.n_potential, "whole": rv.n_potential},
            "n_immobilizing": {"windowed": rw.n_immobilizing, "whole": rv.n_immobilizing},
            "same_best": bool(same), "best_contact_offset_px": offset_px, "best_relative_difference": metrics,
            "best": {"windowed": best(rw), "whole": best(rv)}}


def run_scene_bench(scenes: tuple[str, ...] = SCENES, process_runs: int = PROCESS_RUNS,
                    supersampling: Optional[int] = None) -> dict:
    """The scene process timed (none with ``process_runs`` 0) and every scene compared (at
    ``supersampling``, see :func:`compare_scene`); the report."""
    from drakegrasp.benchmarks.processes import time_scene_process

    process = time_scene_process(PROCESS_SCENE, process_runs) if process_runs > 0 else None
    cases = [compare_scene(name, supersampling, REFERENCE_SUPERSAMPLING) for name in scenes]
    return {"process": process, "cases": cases, "all_same_best": all(c["same_best"] for c in cases),
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}


def summary_lines(report: dict) -> list[str]:
    """The report as lines for people."""
    lines = []
    p = report["process"]
    if p and p.get("error"):
        lines.append(f"plan --scene {p['name']}: failed: {p['error']}")
    elif p:
        lines.append(f"plan --scene {p['name']} as a process: median {p['process_s']:.2f} s of {p['runs']} "
                     f"({p['process_min_s']:.2f} to {p['process_max_s']:.2f} s)")
    for c in report["cases"]:
        od = c["outline_distance"]
        m = c["models"]
        lines.append(
            f"{c['name']:12s} k {c['supersampling']}: window {c['window_fraction']:.2f} of the image: render {c['windowed_s']:.3f} s "
            f"against {c['whole_s']:.3f} s whole at k {c['reference_supersampling']} ({c['ratio']:.1f}x); {c['pixels_differing']} pixels differ "
            f"(at most {c['max_level_difference']} levels); same edge structure {m['same_structure']}, points "
            f"within {m['max_difference']['points_m'] * 1e6:.2f} um; outline distance max "
            f"{od['windowed']['max_m'] * 1e3:.3f} mm (whole {od['whole']['max_m'] * 1e3:.3f}), median "
            f"{od['windowed']['median_m'] * 1e3:.4f} mm (whole {od['whole']['median_m'] * 1e3:.4f}); "
            f"same best grasp {c['same_best']}"
            + (f" (contacts within {c['best_contact_offset_px']:.3f} px, lambda_mean "
               f"{c['best_relative_difference']['lambda_mean']:+.2%}, area {c['best_relative_difference']['area']:+.2%}; "
               f"the windowed best in the whole view's plan: Q_g "
               + (f"{c['best_relative_difference']['windowed_best_in_whole']:.4f} of its best)"
                  if c['best_relative_difference'].get('windowed_best_in_whole') is not None else "not immobilizing)")
               if c.get("best_relative_difference") else ""))
    return lines
