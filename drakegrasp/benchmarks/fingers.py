"""Benchmark: planning time against the number of fingers, and the friction test alone.

``run_fingers_bench`` plans three, four and five fingers (Ceva's test for three,
the friction test for all) on a few shapes at several edge spacings, the fast
planner (compiled kernel) beside its numpy code and the vectorized and
reference planners where they finish in reasonable time, side by side in one
process; rounds alternate the planners so that a shared machine's drift hits
them alike. The 47 x 26 mm rectangle with mu = 0.3 at 1 mm (1,322,500
candidates, four fingers) is among the cases. Times are the planning core (the
immobilization tests, metrics and ranking on a prepared edge model), medians;
``identical`` says whether every planner timed gave the fast planner's result.

The friction test is also timed alone, on the candidates that reach step 4:
compiled and numpy (:mod:`.planning.friction_fast`), the basic-solution test it
replaced and the linear program (:mod:`.planning.friction`) on samples.

``fingers_figure(report)`` draws time against candidates, log-log, one line per
finger count. Nothing is printed: the report is returned as a dict.
"""

from __future__ import annotations

import math
import platform
import statistics
import time
import numpy as np

from drakegrasp.benchmarks.planners import time_evaluation
from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.geometry.shapes import Shape, polygon_loop
from drakegrasp.planning import kernel
from drakegrasp.planning.planner import implementations, prepare

MM = 1e-3
#: The shapes planned: the issue's plain rectangle, and a regular hexagon (six sides: five fingers).
SHAPES = {
    "rectangle-47x26": Shape("rectangle-47x26", polygon_loop([(0, 0), (47 * MM, 0), (47 * MM, 26 * MM), (0, 26 * MM)])),
    "hexagon-r20": Shape("hexagon-r20", polygon_loop([(20 * MM * math.cos(k * math.pi / 3), 20 * MM * math.sin(k * math.pi / 3))
                                                      for k in range(6)])),
}
#: (shape, n_fingers, equilibrium test, edge spacings in mm): about 1e2 to 1.5e6 candidates each.
CASES = (
    ("rectangle-47x26", 3, "ceva", (4, 2, 1)),
    ("rectangle-47x26", 3, "friction", (4, 2, 1)),
    ("rectangle-47x26", 4, "friction", (4, 2, 1.5, 1)),
    ("hexagon-r20", 3, "friction", (6, 3, 1.5, 1)),
    ("hexagon-r20", 4, "friction", (6, 3, 2, 1.5)),
    ("hexagon-r20", 5, "friction", (6, 4, 3, 2, 1.5)),
)
QUICK_CASES = (("rectangle-47x26", 3, "ceva", (4,)), ("rectangle-47x26", 4, "friction", (4, 3)),
               ("hexagon-r20", 5, "friction", (6, 4)))
#: (shape, n_fingers, edge spacing in mm) of the friction test timed alone: the rectangle at 1 mm is the issue's.
FRICTION_CASES = (("hexagon-r20", 3, 1), ("rectangle-47x26", 4, 1), ("hexagon-r20", 5, 2))
QUICK_FRICTION_CASES = (("rectangle-47x26", 4, 4), ("hexagon-r20", 5, 4))
#: Friction coefficient of the friction cases (dimensionless).
FRICTION_COEFFICIENT = 0.3
#: Largest candidate count the reference planner (one LP per step-4 candidate) is timed on.
REFERENCE_LIMIT = 3_000
#: Largest candidate count the vectorized planner is timed on.
VECTORIZED_LIMIT = 400_000
#: Above this candidate count the numpy planners run once per round, not ``repeats`` times.
LARGE_CASE = 300_000
#: Sample sizes (grasps) of the friction test alone: numpy, the basic-solution test, the LP.
FRICTION_SAMPLES = {"numpy": 50_000, "basic_solutions": 20_000, "lp": 300}


def _context(shape: str, n: int, test: str, spacing_mm: float):
    params = PlannerParams(n_fingers=n, equilibrium_test=test, friction_coefficient=FRICTION_COEFFICIENT,
                           segment_mode="all")
    return prepare(edge_model_from_shape(SHAPES[shape], spacing_mm * MM), params)


def _same(a, b) -> bool:
    """Same counts, immobilizing set (keys, rows), optimum; metrics equal to rounding."""
    (ea, ba), (eb, bb) = a, b
    return ((ea.n_potential, ea.n_trials, ea.rejected) == (eb.n_potential, eb.n_trials, eb.rejected)
            and np.array_equal(ea.found.key, eb.found.key) and np.array_equal(ea.found.points, eb.found.points)
            and ba == bb and np.allclose(ea.found.lambda_mean, eb.found.lambda_mean, rtol=1e-12, atol=0)
            and np.allclose(ea.found.area, eb.found.area, rtol=1e-12, atol=0))


def time_planners(ctx, repeats: int) -> dict:
    """Median seconds of each planner that fits the case, in alternating rounds, and whether all agree."""
    n = ctx.n_potential()
    planners = ["fast", "fast-numpy"] + (["vectorized"] if n <= VECTORIZED_LIMIT else []) + \
               (["reference"] if n <= REFERENCE_LIMIT else [])
    rounds = {p: (repeats if p == "fast" or n <= LARGE_CASE else 1) for p in planners}
    rounds["reference"] = 1
    impls = implementations()
    times, results = {p: [] for p in planners}, {}
    if n <= LARGE_CASE:  # a run of each first, untimed: lazy imports and caches fill once per process
        for p in planners:
            if p != "reference":
                time_evaluation(ctx, impls[p])
    for i in range(max(rounds.values())):
        for p in planners:
            if i < rounds.get(p, 0):
                dt, evaluation, best = time_evaluation(ctx, impls[p])
                times[p].append(dt)
                results[p] = (evaluation, best)
    evaluation = results["fast"][0]
    medians = {p: statistics.median(t) for p, t in times.items()}
    return {"n_potential": evaluation.n_potential, "n_trials": evaluation.n_trials,
            "n_immobilizing": len(evaluation.found), "rejected": dict(evaluation.rejected),
            "seconds": medians, "candidates_per_s": {p: evaluation.n_potential / s for p, s in medians.items()},
            "runs": {p: len(t) for p, t in times.items()},
            "identical": all(_same(results["fast"], results[p]) for p in planners[1:])}


def time_friction_test(ctx) -> dict:
    """The friction test alone on the candidates of ``ctx`` that pass steps 1 to 3: grasps per second of
    the compiled and numpy versions, the basic-solution test and the LP (samples), and their agreement."""
    from drakegrasp.planning import fast_fingers
    from drakegrasp.planning.friction import friction_equilibrium as basic_solutions, lp_equilibria
    from drakegrasp.planning.friction_fast import equilibrium_rows

    pts, params = ctx.points, ctx.params
    rows = fast_fingers.step3_survivors(ctx)
    arrays = lambda r: (pts.g[r] - params.finger_radius * pts.normals[r], pts.tangents[r], pts.normals[r])
    mu, f = params.friction_coefficient, params.min_push_fraction
    out = {"n_fingers": params.n_fingers, "n_grasps": len(rows)}
    timed = {}
    if kernel.available():
        t = time.perf_counter()
        verdicts = equilibrium_rows(pts, rows, params, compiled=True)
        timed["compiled"] = (len(rows), time.perf_counter() - t)
    else:
        verdicts = None
    sample = rows[:FRICTION_SAMPLES["numpy"]]
    t = time.perf_counter()
    numpy_verdicts = equilibrium_rows(pts, sample, params, compiled=False)
    timed["numpy"] = (len(sample), time.perf_counter() - t)
    small = rows[:FRICTION_SAMPLES["basic_solutions"]]
    t = time.perf_counter()
    basic = basic_solutions(*arrays(small), mu, f)
    timed["basic_solutions"] = (len(small), time.perf_counter() - t)
    tiny = rows[:FRICTION_SAMPLES["lp"]]
    t = time.perf_counter()
    lp = lp_equilibria(*arrays(tiny), mu, f)
    timed["lp"] = (len(tiny), time.perf_counter() - t)
    out["grasps_per_s"] = {k: count / max(s, 1e-12) for k, (count, s) in timed.items()}
    out["sample_sizes"] = {k: count for k, (count, _) in timed.items()}
    out["in_equilibrium"] = float(numpy_verdicts.mean()) if len(sample) else 0.0
    out["identical"] = bool((verdicts is None or np.array_equal(verdicts[:len(sample)], numpy_verdicts))
                            and np.array_equal(numpy_verdicts[:len(small)], basic)
                            and np.array_equal(numpy_verdicts[:len(tiny)], lp))
    return out


def run_fingers_bench(repeats: int = 5, quick: bool = False, freed_memory_kept: bool = False) -> dict:
    """Time the cases (``quick``: a few small ones) and the friction test; the report as a dict.
    ``freed_memory_kept`` only records whether the caller applied :func:`drakegrasp.heap.keep_freed_memory`
    (the ``drakegrasp`` command does; page faults cost the large cases 10 to 30 %)."""
    cases = []
    for shape, n, test, spacings in (QUICK_CASES if quick else CASES):
        for spacing in spacings:
            t = time.perf_counter()
            ctx = _context(shape, n, test, spacing)
            prepare_s = time.perf_counter() - t
            if ctx.n_potential() == 0:
                continue
            cases.append({"shape": shape, "n_fingers": n, "equilibrium_test": test, "spacing_mm": spacing,
                          "friction_coefficient": FRICTION_COEFFICIENT if test == "friction" else None,
                          "prepare_s": prepare_s, **time_planners(ctx, repeats)})
    friction = []
    for shape, n, spacing in (QUICK_FRICTION_CASES if quick else FRICTION_CASES):
        friction.append({"shape": shape, "spacing_mm": spacing, **time_friction_test(_context(shape, n, "friction", spacing))})
    return {"cases": cases, "friction_test": friction, "compiled_kernel": kernel.available(), "repeats": repeats,
            "freed_memory_kept": freed_memory_kept,
            "machine": {"python": platform.python_version(), "processor": platform.machine(), "numpy": np.__version__}}


def summary_lines(report: dict) -> list[str]:
    """One line per case and per friction test measurement (for the ``drakegrasp bench`` command)."""
    lines = []
    for c in report["cases"]:
        times = "  ".join(f"{p} {s * 1e3:9.2f} ms" for p, s in c["seconds"].items())
        lines.append(f"{c['shape']:16s} {c['n_fingers']} fingers {c['equilibrium_test']:8s} s={c['spacing_mm']:<4g}mm "
                     f"n_pg {c['n_potential']:>10,d}  {times}  fast {c['candidates_per_s']['fast'] / 1e6:6.2f} M/s  "
                     f"identical {c['identical']}")
    for f in report["friction_test"]:
        rates = "  ".join(f"{k} {v:,.0f}/s" for k, v in f["grasps_per_s"].items())
        lines.append(f"friction test, {f['shape']} {f['n_fingers']} fingers, {f['n_grasps']:,d} grasps at step 4: "
                     f"{rates}  identical {f['identical']}")
    return lines


def fingers_figure(report: dict):
    """A log-log Figure: planning time against candidates, one line per finger count and shape (colour:
    finger count, marker: shape) for the fast planner (solid); its numpy code (dashed), the vectorized
    (dotted) and reference (dash-dotted) planners thin; the friction test except where marked Ceva."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    fig = Figure(figsize=(8, 5.5))
    ax = fig.subplots()
    colors = {3: "tab:blue", 4: "tab:orange", 5: "tab:green"}
    markers = {name: m for name, m in zip(SHAPES, "so^vD")}
    styles = {"fast": "-", "fast-numpy": "--", "vectorized": ":", "reference": "-."}
    for n, shape, test in sorted({(c["n_fingers"], c["shape"], c["equilibrium_test"]) for c in report["cases"]}):
        for planner, style in styles.items():
            pts = sorted((c["n_potential"], c["seconds"][planner]) for c in report["cases"]
                         if (c["n_fingers"], c["shape"], c["equilibrium_test"]) == (n, shape, test)
                         and planner in c["seconds"])
            if not pts or (test != "friction" and planner != "fast"):
                continue
            x, y = zip(*pts)
            fast = planner == "fast"
            label = f"{n} fingers, {shape}" + ("" if test == "friction" else f", {test}") if fast else None
            ax.loglog(x, y, style, marker=markers.get(shape, "x"), color=colors.get(n, "k"), lw=1.6 if fast else 0.8,
                      ms=6 if fast else 3, alpha=1.0 if fast else 0.5, mfc="white" if test != "friction" else None,
                      label=label)
    ax.set_xlabel("candidates (n_potential)")
    ax.set_ylabel("planning core time (s, median)")
    ax.set_title(f"planning time against candidates (friction: mu = {FRICTION_COEFFICIENT})")
    ax.grid(True, which="both", alpha=0.3)
    first = ax.legend(fontsize=7, loc="upper left", title="fast planner", title_fontsize=7)
    ax.add_artist(first)
    ax.legend([Line2D([], [], color="k", ls=st, lw=1.2) for st in styles.values()], list(styles), fontsize=7,
              loc="lower right", title="planner", title_fontsize=7)
    fig.tight_layout()
    return fig
