"""Benchmark: the fast vision against the readable one, on the palm camera images.

Each image (:mod:`drakegrasp.benchmarks.images`: rendered in the station on the fly, or read from
a folder of stored ones) is turned into an edge model by both implementations in one process,
in rounds that alternate them (so that machine noise hits both alike); within a round the fast
one runs a few times in a row, and the median of those warm runs is reported beside the median
of the readable runs, their ratio, and whether the two edge models agree (to the last bit, and
the largest differences). Then ``drakegrasp plan IMAGE.png --intrinsics ... --camera-height ...``
is timed as a whole process on a few of the images
(:func:`drakegrasp.benchmarks.processes.time_image_process`). Nothing is printed: the report is
returned.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from pathlib import Path
from typing import Optional

import numpy as np

from drakegrasp.benchmarks.processes import PROCESS_IMAGES, PROCESS_RUNS

#: Consecutive fast runs per round; the first is left out of the warm median (its caches
#: start from the readable run's).
FAST_RUNS_PER_ROUND = 4
#: The image resampled for the scaling sweep, and the factors of its side lengths: OpenCV's area
#: resampling below 1, bicubic above (the part's edges stay sharp to about a pixel either way).
SIZES_IMAGE = "part1-a"
SIZE_FACTORS = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0)


def vision_inputs(meta: dict):
    """Grey image, scale and parameters of an image, as ``drakegrasp plan`` builds them."""
    from drakegrasp.config import VisionParams
    from drakegrasp.vision import ImageScale

    grey = meta["grey"]
    k = meta["intrinsics"]
    scale = ImageScale.from_intrinsics(k["fx"], k["fy"], k["cx"], k["cy"], meta["camera_height_above_top"])
    return grey, scale, VisionParams(spacing=meta["spacing"])


def compare_models(a, b) -> dict:
    """How two edge models agree: ``same_structure`` (edges, kinds, counts, segments and their
    point indices), the largest differences of points (m), tangents and normals, and
    curvature (relative), and ``identical`` (all of it equal to the last bit)."""
    same = len(a.edges) == len(b.edges) and len(a.segments) == len(b.segments)
    same = same and all(ea.kind == eb.kind and len(ea.points) == len(eb.points) for ea, eb in zip(a.edges, b.edges))
    same = same and all((sa.kind, sa.edge_index, sa.edge_kind) == (sb.kind, sb.edge_index, sb.edge_kind)
                        and np.array_equal(sa.point_indices, sb.point_indices)
                        for sa, sb in zip(a.segments, b.segments))
    worst = {"points_m": 0.0, "tangents": 0.0, "normals": 0.0, "curvature_relative": 0.0}
    if same:
        for ea, eb in zip(a.edges, b.edges):
            for key, name in (("points_m", "points"), ("tangents", "tangents"), ("normals", "normals")):
                worst[key] = max(worst[key], float(np.abs(getattr(ea, name) - getattr(eb, name)).max(initial=0.0)))
            scale = np.maximum(np.abs(eb.curvature), 1e-300)
            worst["curvature_relative"] = max(worst["curvature_relative"],
                                              float((np.abs(ea.curvature - eb.curvature) / scale).max(initial=0.0)))
    identical = same and not any(worst.values()) and a.material.equals_exact(b.material, 0.0)
    return {"same_structure": same, "identical": bool(identical), "max_difference": worst,
            "summary": a.summary()}


def _rounds(image, scale, params, repeats: int) -> tuple[list[float], list[float], dict]:
    """``repeats`` rounds side by side, each one readable vision then FAST_RUNS_PER_ROUND fast
    ones (the first of which is not timed: it warms the caches the readable run evicted): the
    readable and fast seconds, and the last edge model of each."""
    from drakegrasp.vision import edge_model_from_image

    readable, fast, models = [], [], {}
    for _ in range(repeats):
        t = time.perf_counter()
        models["readable"] = edge_model_from_image(image, scale, params, implementation="readable")
        readable.append(time.perf_counter() - t)
        for run in range(FAST_RUNS_PER_ROUND):
            t = time.perf_counter()
            models["fast"] = edge_model_from_image(image, scale, params, implementation="fast")
            if run:
                fast.append(time.perf_counter() - t)
    return readable, fast, models


def time_image(meta: dict, repeats: int) -> dict:
    """Median seconds of the readable and the fast vision on one image, side by side."""
    grey, scale, params = vision_inputs(meta)
    readable, fast, models = _rounds(grey, scale, params, repeats)
    r, f = statistics.median(readable), statistics.median(fast)
    return {"name": meta["name"], "part": meta["part"], "held_out": meta["held_out"],
            "image_shape": list(grey.shape), "readable_s": r, "fast_s": f, "ratio": r / f,
            "fast_min_s": min(fast), **compare_models(models["fast"], models["readable"])}


def resampled(meta: dict, factor: float) -> tuple[np.ndarray, object]:
    """The image resampled by ``factor`` per side, and its scale (the intrinsics resampled
    with it: focal lengths times the factor, pixel centres kept where they are on the sensor)."""
    import cv2

    from drakegrasp.vision import ImageScale

    grey, _, _ = vision_inputs(meta)
    h, w = grey.shape
    size = (max(1, round(w * factor)), max(1, round(h * factor)))
    fx, fy = size[0] / w, size[1] / h
    image = grey if factor == 1.0 else cv2.resize(grey, size, interpolation=cv2.INTER_AREA if factor < 1
                                                   else cv2.INTER_CUBIC)
    k = meta["intrinsics"]
    scale = ImageScale.from_intrinsics(k["fx"] * fx, k["fy"] * fy, (k["cx"] + 0.5) * fx - 0.5,
                                       (k["cy"] + 0.5) * fy - 0.5, meta["camera_height_above_top"])
    return image, scale


def time_sizes(meta: dict, repeats: int, factors: tuple[float, ...] = SIZE_FACTORS) -> list[dict]:
    """The fast and the readable vision on the image resampled to each size, side by side
    (medians as in :func:`time_image`)."""
    from drakegrasp.config import VisionParams
    from drakegrasp.vision import edge_model_from_image

    params = VisionParams(spacing=meta["spacing"])
    out = []
    for factor in factors:
        image, scale = resampled(meta, factor)
        for implementation in ("readable", "fast"):  # warm-up: lazy imports, caches at this size
            edge_model_from_image(image, scale, params, implementation=implementation)
        readable, fast, models = _rounds(image, scale, params, repeats)
        r, f = statistics.median(readable), statistics.median(fast)
        out.append({"name": f"{meta['name']} x{factor:g}", "factor": factor, "image_shape": list(image.shape),
                    "pixels": int(image.size), "readable_s": r, "fast_s": f, "ratio": r / f,
                    **compare_models(models["fast"], models["readable"])})
    return out


def sizes_figure(report: dict):
    """A log-log Figure: vision time against the image's pixel count, fast and readable."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.8))
    ax = fig.subplots()
    rows = sorted(report.get("sizes", []), key=lambda c: c["pixels"])
    x = [c["pixels"] for c in rows]
    for key, label, style in (("fast_s", "fast (default)", "o-"), ("readable_s", "readable", "s--")):
        ax.loglog(x, [c[key] for c in rows], style, label=label)
    for c in rows:
        ax.annotate("x".join(str(v) for v in c["image_shape"][::-1]), (c["pixels"], c["fast_s"]),
                    textcoords="offset points", xytext=(4, -12), fontsize=7)
    if len(x) > 1:  # a line of slope 1 through the fast vision's largest image: linear growth
        ax.loglog([x[0], x[-1]], [rows[-1]["fast_s"] * x[0] / x[-1], rows[-1]["fast_s"]], ":", color="grey",
                  label="linear in pixels")
    ax.set_xlabel("image size (pixels)")
    ax.set_ylabel("vision time (s, median, warm)")
    ax.set_title(f"edge model from {rows[0]['name'].split()[0] if rows else 'an image'} resampled")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def run_vision_bench(repeats: int = 7, folder: Optional[Path] = None, process_runs: int = PROCESS_RUNS,
                     process_images: tuple[str, ...] = PROCESS_IMAGES, freed_memory_kept: bool = False,
                     sizes: bool = False, size_factors: tuple[float, ...] = SIZE_FACTORS) -> dict:
    """Time the readable and the fast vision side by side on every palm camera image (rendered in
    the station, or the stored images of ``folder``: :func:`drakegrasp.benchmarks.images.palm_images`),
    and the whole ``drakegrasp plan`` process on ``process_images`` (none with ``process_runs`` 0);
    with ``sizes``, also both on ``SIZES_IMAGE`` resampled by each of ``size_factors``
    (:func:`time_sizes`, the report's ``"sizes"``). The report as a dict. ``freed_memory_kept``
    records whether the caller kept freed heap memory (:func:`drakegrasp.heap.keep_freed_memory`,
    as the command does)."""
    from drakegrasp.benchmarks.images import palm_images
    from drakegrasp.benchmarks.processes import time_image_process
    from drakegrasp.errors import InvalidParameterError

    if repeats < 1:
        raise InvalidParameterError(f"repeats must be >= 1, got {repeats}")
    images = palm_images(folder)
    if not images:
        raise InvalidParameterError(f"no stored images (NAME.json) in {folder}")
    cases = [time_image(meta, repeats) for meta in images]
    by_name = {meta["name"]: meta for meta in images}
    processes = [time_image_process(by_name[name], process_runs) for name in process_images
                 if name in by_name and process_runs > 0]
    parts = [c for c in cases if c["part"].startswith("part")]
    size_cases = time_sizes(by_name[SIZES_IMAGE], repeats, size_factors) if sizes and SIZES_IMAGE in by_name else []
    return {
        "cases": cases,
        "sizes": size_cases,
        "processes": processes,
        "parts_fast_s_max": max((c["fast_s"] for c in parts), default=None),
        "all_identical": all(c["identical"] for c in cases),
        "repeats": repeats, "fast_runs_per_round": FAST_RUNS_PER_ROUND, "freed_memory_kept": freed_memory_kept,
        "machine": {"python": platform.python_version(), "processor": platform.machine(),
                    "numpy": np.__version__, "cpus": os.cpu_count(),
                    "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None},
    }


def summary_lines(report: dict) -> list[str]:
    """The report as lines for people (the command prints them; this module prints nothing)."""
    lines = []
    for c in report["cases"]:
        shape = "x".join(str(v) for v in c["image_shape"][::-1])
        lines.append(f"{c['name']:13s} {shape:9s} readable {c['readable_s'] * 1e3:7.1f} ms  fast "
                     f"{c['fast_s'] * 1e3:6.2f} ms  ratio {c['ratio']:5.1f}x  identical {c['identical']}"
                     f"{'  (held out)' if c['held_out'] else ''}")
    for c in report.get("sizes", []):
        shape = "x".join(str(v) for v in c["image_shape"][::-1])
        lines.append(f"{c['name']:13s} {shape:9s} readable {c['readable_s'] * 1e3:7.1f} ms  fast "
                     f"{c['fast_s'] * 1e3:6.2f} ms  ratio {c['ratio']:5.1f}x  identical {c['identical']}  (resampled)")
    for p in report["processes"]:
        if p.get("error"):
            lines.append(f"plan {p['name']}: failed: {p['error']}")
            continue
        stages = ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in p["timings_s"].items())
        lines.append(f"plan {p['name']}.png as a process: {p['process_s']:.3f} s (bytecode cached), "
                     f"{p['process_inherited_env_s']:.3f} s (this environment); in it: {stages}")
    return lines
