"""Benchmark: the warm pipeline image -> edge model -> plan -> finger positions, stage by stage.

One palm camera image (:mod:`drakegrasp.benchmarks.images`: rendered in the station, or read
from a folder of stored images; its grey image and depth image in memory) goes through what
``drakegrasp execute`` does between the first image and the first move, without Drake: the fast
vision with each edge at the depth of its own level (as
:func:`drakegrasp.cell.camera_planning.plan_camera_image` does it), the fast planner, the 20
best grasps in T, and execution planning (:func:`drakegrasp.execution.plan.plan_execution`:
palm, six positions per finger, closed-form IK, the checks) with heights read from the depth
image (:func:`depth_height_at`). The median of ``repeats`` warm runs (after one warm-up) is
reported with the median of each stage, and the pipeline's plan is compared with a plain
:func:`drakegrasp.planning.plan` of the same edge model. The pipeline itself needs numpy, OpenCV
and shapely only (rendering its image needs Drake; a stored image does not). Nothing is printed.
"""

from __future__ import annotations

import math
import statistics
import time
from pathlib import Path
from typing import Callable, Optional

import numpy as np

#: The image of the pipeline (:data:`drakegrasp.benchmarks.images.CASES`, a part: it has a depth image).
DEFAULT_IMAGE = "part1-a"
#: Best grasps handed to execution planning (as ``drakegrasp.sim.execute`` does).
GRASPS_TRIED = 20
#: Stages, in order, of one pipeline run.
STAGES = ("vision", "planning", "grasps", "execution_planning")


def load_case(name: str = DEFAULT_IMAGE, folder: Optional[Path] = None) -> dict:
    """A palm camera image's metadata with its grey image and depth image (rows as the camera gave
    them): rendered in the station, or read from ``folder`` of stored images
    (:func:`drakegrasp.benchmarks.images.palm_image`)."""
    from drakegrasp.benchmarks.images import palm_image
    from drakegrasp.errors import InvalidParameterError

    meta = palm_image(name, folder)
    if meta.get("depth_image") is None:
        raise InvalidParameterError(f"palm camera image {name!r} has no depth image")
    return meta


def depth_height_at(depth: np.ndarray, intrinsics: dict, X_TC: np.ndarray,
                    iterations: int = 3) -> Callable[[np.ndarray], float]:
    """``height_at(p_T) -> z`` (m): the height in T seen by the depth image (metres along +Z_C)
    at the pixel that looks at (x, y) of p_T; 0 outside the image or where nothing is seen.

    The pixel that sees p_T depends on the height there, so it is found by ``iterations``
    fixed-point steps from the table (the same rule as ``drakegrasp.sim.execute.depth_heights``,
    in plain Python per call).
    """
    fx, fy, cx, cy = (float(intrinsics[k]) for k in ("fx", "fy", "cx", "cy"))
    width, height = int(intrinsics["width"]), int(intrinsics["height"])
    X_CT = np.linalg.inv(X_TC)
    R_CT, p_CT = X_CT[:3, :3].tolist(), X_CT[:3, 3].tolist()
    R_TC, p_TC = X_TC[:3, :3].tolist(), X_TC[:3, 3].tolist()
    rows = depth.tolist()

    def height_at(p_T) -> float:
        x, y, z = float(p_T[0]), float(p_T[1]), 0.0
        for _ in range(iterations):
            p_C = [R_CT[i][0] * x + R_CT[i][1] * y + R_CT[i][2] * z + p_CT[i] for i in range(3)]
            u, v = round(fx * p_C[0] / p_C[2] + cx), round(fy * p_C[1] / p_C[2] + cy)
            if not (0 <= u < width and 0 <= v < height):
                return 0.0
            d = rows[v][u]
            if not math.isfinite(d):
                return 0.0
            q = ((u - cx) / fx * d, (v - cy) / fy * d, d)
            z = R_TC[2][0] * q[0] + R_TC[2][1] * q[1] + R_TC[2][2] * q[2] + p_TC[2]
        return z

    return height_at


def pipeline_inputs(case: dict) -> dict:
    """What one pipeline run needs besides the image: scale, vision and planner parameters, the
    part's facts and fingertip, the depth ratio and ``height_at``."""
    from dataclasses import replace

    from drakegrasp.catalog import get_example
    from drakegrasp.catalog.bodies import part_prisms
    from drakegrasp.catalog.settings import grasp_settings
    from drakegrasp.config import PlannerParams, VisionParams
    from drakegrasp.execution.facts import fingertip_of, part_facts
    from drakegrasp.modelgen import default_fingertip
    from drakegrasp.vision import ImageScale
    from drakegrasp.vision.camera import edge_surface_ratio

    name = case["part"]
    example = get_example(name)
    k = case["intrinsics"]
    X_TC = np.asarray(case["X_TC"], float)
    distance = float(case["camera_height_above_top"])
    grey, depth = case["grey"], case["depth_image"]
    tip = fingertip_of(default_fingertip(name))
    prisms, density = part_prisms(name)
    mass = density * sum(p.footprint.area * (p.z_top - p.z_bottom) for p in prisms)
    facts = part_facts(name, mass, tip.name, float(case["part_height"]))
    own = grasp_settings(name, tip.name)
    params = replace(PlannerParams(), finger_radius=own.finger_radius, path_displacement=own.path_displacement,
                     n_fingers=own.n_fingers)
    return {"grey": np.ascontiguousarray(grey[::-1]),
            "scale": ImageScale.from_intrinsics(k["fx"], k["fy"], k["cx"], grey.shape[0] - 1 - k["cy"],
                                                camera_height=distance),
            "vision_params": VisionParams(spacing=example.spacing), "planner_params": params,
            "depth_ratio": edge_surface_ratio(np.ascontiguousarray(depth[::-1]), distance),
            "shift": X_TC[:2, 3].copy(), "facts": facts, "tip": tip,
            "height_at": depth_height_at(depth, k, X_TC)}


def run_pipeline(inputs: dict) -> dict:
    """One run: the edge model, the plan, the grasps in T, the execution plan and each stage's seconds."""
    import shapely.affinity

    from drakegrasp.execution.plan import plan_execution
    from drakegrasp.planning import plan, ranked_grasps
    from drakegrasp.vision import edge_model_from_image

    seconds = {}
    t0 = time.perf_counter()
    model = edge_model_from_image(inputs["grey"], inputs["scale"], inputs["vision_params"], frame="T",
                                  depth_ratio=inputs["depth_ratio"])
    t1 = time.perf_counter()
    result = plan(model, inputs["planner_params"])
    t2 = time.perf_counter()
    shift = inputs["shift"]
    grasps = [(np.array([f.contact for f in g.fingers]) + shift, np.array([f.normal for f in g.fingers]))
              for g in ranked_grasps(result, GRASPS_TRIED)]
    material = shapely.affinity.translate(model.material, *shift)
    t3 = time.perf_counter()
    execution = plan_execution(grasps, material, inputs["facts"], inputs["tip"], inputs["height_at"])
    t4 = time.perf_counter()
    seconds = dict(zip(STAGES, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)))
    return {"model": model, "plan": result, "grasps": grasps, "execution": execution, "seconds": seconds,
            "total_s": t4 - t0}


def same_plan(a, b) -> bool:
    """Whether two plan results agree: counts, rejections, every immobilizing grasp's points,
    metrics and key, and the best grasp."""
    same = (a.n_potential, a.n_immobilizing, a.rejected, a.n_infeasible_contacts) == \
        (b.n_potential, b.n_immobilizing, b.rejected, b.n_infeasible_contacts)
    fa, fb = a.immobilizing, b.immobilizing
    if same and fa is not None and fb is not None:
        same = all(np.array_equal(getattr(fa, k), getattr(fb, k))
                   for k in ("points", "lambda_mean", "area", "quality", "key", "inside_out"))
    return bool(same and a.best == b.best)


def run_pipeline_bench(repeats: int = 7, name: str = DEFAULT_IMAGE, folder: Optional[Path] = None) -> dict:
    """Median seconds of ``repeats`` warm pipeline runs (after one warm-up) and of each stage, on
    the palm camera image ``name`` (from ``folder``, see :func:`load_case`); ``same_plan`` compares the pipeline's plan with a plain plan of the
    same edge model, ``executable`` says whether a grasp could be executed."""
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.planning import plan

    if repeats < 1:
        raise InvalidParameterError(f"repeats must be >= 1, got {repeats}")
    inputs = pipeline_inputs(load_case(name, folder))
    runs = [run_pipeline(inputs) for _ in range(repeats + 1)][1:]
    last = runs[-1]
    plain = plan(last["model"], inputs["planner_params"])
    execution = last["execution"]
    return {"name": name, "repeats": repeats, "total_s": statistics.median(r["total_s"] for r in runs),
            "total_min_s": min(r["total_s"] for r in runs),
            "stages_s": {s: statistics.median(r["seconds"][s] for r in runs) for s in STAGES},
            "planning_split_s": {k: statistics.median(r["plan"].timings_s[k] for r in runs)
                                 for k in last["plan"].timings_s},
            "n_potential": last["plan"].n_potential, "n_immobilizing": last["plan"].n_immobilizing,
            "same_plan": same_plan(last["plan"], plain), "executable": execution.executable,
            "grasp_rank": execution.grasp_rank, "edge_summary": last["model"].summary()}


def summary_lines(report: dict) -> list[str]:
    """The report as lines for people."""
    stages = ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in report["stages_s"].items())
    split = ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in report["planning_split_s"].items())
    return [f"pipeline {report['name']}: image -> edge model -> plan -> finger positions in "
            f"{report['total_s'] * 1e3:.1f} ms (median of {report['repeats']} warm runs, fastest "
            f"{report['total_min_s'] * 1e3:.1f} ms), {report['n_potential']:,} potential grasps",
            f"  stages: {stages}", f"  planning: {split}",
            f"  plan identical to a plain plan: {report['same_plan']}; executable: {report['executable']} "
            f"(grasp rank {report['grasp_rank']})"]
