"""Benchmark: the fast planner against the reference (and the vectorized) planner, side by side.

"fast" is the fast planner as ``plan`` runs it (with the compiled kernel where it was built,
reported as ``compiled_kernel``), "fast-numpy" the same algorithm in numpy only.

Every case is planned by each implementation in the same process, in rounds
that alternate the implementations so that machine noise hits all of them
alike; within a round each runs a few times in a row, and medians of those
warm runs are reported beside the median of each round's first (cold) run.
"Planning core" is the immobilization tests, metrics and ranking on a prepared
edge model (``prepare`` once: grasp points, feasibility, grown object), which is
the part that grows with n_potential; preparation is timed separately.
"""

from __future__ import annotations

import platform
import statistics
import time

import numpy as np

from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.catalog import get_example
from drakegrasp.planning import kernel
from drakegrasp.planning.evaluation import rank
from drakegrasp.planning.planner import implementations, prepare

#: Examples timed by default, with the planners timed on each.
CASES = ("bench-1m", "triangle", "square-1", "square-2", "square-3", "square-plain", "plate-holes")
#: Edge point spacings (m) of bench-1m for the scaling sweep; n_potential grows about as s^-3,
#: from about 1e3 (8 mm) to 1e8 (0.17 mm).
SWEEP_SPACINGS = (8e-3, 5.5e-3, 3.7e-3, 2.5e-3, 1.7e-3, 1.15e-3, 0.8e-3, 0.55e-3, 0.37e-3, 0.25e-3, 0.172e-3)
QUICK_SWEEP_SPACINGS = (8e-3, 4e-3, 2e-3)
#: Consecutive runs of one planner per round. The first of them is reported as "cold"; the
#: others as "warm" (the caches take a run to settle: with 3, the second run was still about
#: 10 % slower than the later ones).
RUNS_PER_ROUND = 5
#: Largest n_potential on which the reference planner is still run in the sweep.
REFERENCE_SWEEP_LIMIT = 30_000
#: Largest n_potential on which the vectorized planner is still run in the sweep.
VECTORIZED_SWEEP_LIMIT = 3_000_000
#: Parts whose whole ``plan`` is timed with the robust choice and without it (``robust_samples=0``).
ROBUST_CASES = ("part1",)


def seconds_key(planner: str) -> str:
    """The report's key of a planner's median seconds: "fast-numpy" -> "fast_numpy_s"."""
    return f"{planner.replace('-', '_')}_s"


def _context(name: str, spacing: float | None = None):
    ex = get_example(name)
    model = edge_model_from_shape(ex.shape, ex.spacing if spacing is None else spacing)
    params = PlannerParams(finger_radius=ex.finger_radius, path_displacement=ex.path_displacement,
                           n_fingers=ex.n_fingers)
    t = time.perf_counter()
    ctx = prepare(model, params)
    return ctx, time.perf_counter() - t


def _peak_rss_mb() -> float:
    """Peak resident memory of this process so far (the sweep runs in ascending size)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def time_evaluation(ctx, implementation):
    """(seconds, evaluation, index of the optimum) of one run of a planner implementation on ``ctx``."""
    t = time.perf_counter()
    evaluation = implementation(ctx)
    best = rank(evaluation.found, ctx.params)
    return time.perf_counter() - t, evaluation, best


def _same(a, b) -> bool:
    """Same counts, same immobilizing set and optimum, metrics equal to rounding."""
    ea, ba = a
    eb, bb = b
    return (ea.n_potential == eb.n_potential and ea.n_trials == eb.n_trials and ea.rejected == eb.rejected
            and np.array_equal(ea.found.key, eb.found.key) and ba == bb
            and np.allclose(ea.found.lambda_mean, eb.found.lambda_mean, rtol=1e-12, atol=0)
            and np.allclose(ea.found.area, eb.found.area, rtol=1e-12, atol=0))


def time_case(ctx, planners: list[str], repeats: dict, runs_per_round: dict | None = None) -> dict:
    """Median seconds per planner and whether all results agree.

    Rounds alternate the planners (so that drift of a shared machine hits all alike); in each
    round a planner runs ``runs_per_round[p]`` times in a row. Its first run of a round starts
    with the caches and heap the other planners left ("cold"); the following ones are "warm",
    as when a cell plans part after part. ``medians`` are of the warm runs where there are
    any, ``cold_medians`` of the first runs.
    """
    impls = implementations()
    runs_per_round = runs_per_round or {}
    cold = {p: [] for p in planners}
    warm = {p: [] for p in planners}
    results = {}
    for i in range(max(repeats.values())):
        for p in planners:
            if i >= repeats[p]:
                continue
            for j in range(runs_per_round.get(p, 1)):
                dt, evaluation, best = time_evaluation(ctx, impls[p])
                (warm if j else cold)[p].append(dt)
                results[p] = (evaluation, best)
    medians = {p: statistics.median(warm[p] or cold[p]) for p in planners}
    identical = all(_same(results[planners[0]], results[p]) for p in planners[1:])
    return {"medians": medians, "cold_medians": {p: statistics.median(cold[p]) for p in planners},
            "identical": identical, "evaluation": results[planners[0]][0]}


def time_robust_choice(name: str, repeats: int) -> dict:
    """The whole ``plan`` of a built-in part (grasp points to ranking) with the robust choice and
    without it, alternating in each round; medians, their ratio, and both optima."""
    from dataclasses import replace

    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import plan

    inp = load_planning_input(example=name)
    variants = {"robust": inp.planner_params, "paper": replace(inp.planner_params, robust_samples=0)}
    times = {k: [] for k in variants}
    best = {}
    for _ in range(repeats):
        for key, params in variants.items():
            t = time.perf_counter()
            result = plan(inp.model, params)
            times[key].append(time.perf_counter() - t)
            best[key] = None if result.best is None else result.best.quality
    m = {k: statistics.median(v) for k, v in times.items()}
    return {"name": name, "robust_s": m["robust"], "paper_s": m["paper"], "ratio": m["robust"] / m["paper"],
            "robust_best_quality": best["robust"], "paper_best_quality": best["paper"], "repeats": repeats}


def run_bench(repeats: int = 7, quick: bool = False, progress=None, freed_memory_kept: bool = False) -> dict:
    """Time the planners side by side on the cases and the sweep; the report as a dict.

    ``progress`` (e.g. ``print``) receives one line per case and sweep point as they finish.
    """
    cases = []
    for name in (CASES[1:] if quick else CASES):
        ctx, prep_s = _context(name)
        big = ctx.n_potential() > 1_000_000
        rounds = {"fast": repeats, "fast-numpy": repeats, "vectorized": repeats, "reference": 3 if big else repeats}
        runs = {"fast": RUNS_PER_ROUND, "fast-numpy": RUNS_PER_ROUND, "vectorized": 1 if big else RUNS_PER_ROUND,
                "reference": 1}
        r = time_case(ctx, ["fast", "fast-numpy", "vectorized", "reference"], rounds, runs)
        m, cold = r["medians"], r["cold_medians"]
        case = {"name": name, "n_potential": r["evaluation"].n_potential, "n_trials": r["evaluation"].n_trials,
                "n_immobilizing": len(r["evaluation"].found), "fast_s": m["fast"], "reference_s": m["reference"],
                "ratio": m["reference"] / m["fast"], "fast_numpy_s": m["fast-numpy"],
                "ratio_fast_numpy": m["fast-numpy"] / m["fast"], "vectorized_s": m["vectorized"],
                "ratio_vectorized": m["vectorized"] / m["fast"], "fast_cold_s": cold["fast"],
                "fast_numpy_cold_s": cold["fast-numpy"], "prepare_s": prep_s, "identical": r["identical"],
                "rounds": rounds, "runs_per_round": runs}
        cases.append(case)
        if progress is not None:
            progress(f"{name:13s} n_pg {case['n_potential']:>10,d}  fast {m['fast'] * 1e3:7.2f} ms "
                  f"(cold {case['fast_cold_s'] * 1e3:6.2f})  fast-numpy {m['fast-numpy'] * 1e3:7.2f} ms  "
                  f"vectorized {m['vectorized'] * 1e3:9.2f} ms  reference {m['reference'] * 1e3:10.1f} ms  "
                  f"ratio {case['ratio']:7.0f}x  identical {case['identical']}")
    sweep = []
    for k in (QUICK_SWEEP_SPACINGS if quick else SWEEP_SPACINGS):
        ctx, prep_s = _context("bench-1m", k)
        n = ctx.n_potential()
        planners = ["fast", "fast-numpy"] + (["vectorized"] if n <= VECTORIZED_SWEEP_LIMIT else []) + \
                   (["reference"] if n <= REFERENCE_SWEEP_LIMIT else [])
        r = time_case(ctx, planners, {p: (3 if p.startswith("fast") else 1) for p in planners},
                      {"fast": RUNS_PER_ROUND, "fast-numpy": RUNS_PER_ROUND})
        point = {"spacing": k, "n_potential": n, "prepare_s": prep_s, "identical": r["identical"],
                 "peak_rss_mb": _peak_rss_mb(),
                 **{seconds_key(p): s for p, s in r["medians"].items()}}
        sweep.append(point)
        if progress is not None:
            times = "  ".join(f"{p} {s * 1e3:9.2f} ms" for p, s in r["medians"].items())
            progress(f"sweep s={k * 1e3:<6.3f}mm n_pg {n:>12,d}  {times}  peak RSS {point['peak_rss_mb']:.0f} MB")
    robust = []
    for name in () if quick else ROBUST_CASES:
        r = time_robust_choice(name, repeats)
        robust.append(r)
        if progress is not None:
            progress(f"robust choice {name}: plan {r['robust_s'] * 1e3:.0f} ms with it, {r['paper_s'] * 1e3:.0f} ms "
                     f"without (ratio {r['ratio']:.3f}, medians of {repeats})")
    report = {"cases": cases, "sweep": sweep, "robust_choice": robust,
              "machine": {"python": platform.python_version(), "processor": platform.machine(),
                          "numpy": np.__version__},
              "compiled_kernel": kernel.available(),
              "freed_memory_kept": freed_memory_kept}
    return report


def sweep_figure(sweep: list[dict]):
    """A log-log Figure of the sweep (the report's ``"sweep"``): planning time against n_potential,
    per planner, with a line linear in n_potential through the fast planner's largest case."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 5))
    ax = fig.subplots()
    for planner, style in (("fast", "o-"), ("fast-numpy", "d-"), ("vectorized", "s--"), ("reference", "^:")):
        key = seconds_key(planner)
        pts = [(p["n_potential"], p[key]) for p in sweep if key in p]
        if pts:
            n, s = zip(*pts)
            ax.loglog(n, s, style, label=planner)
    n = np.array([p["n_potential"] for p in sweep], float)
    ax.loglog(n, n * (sweep[-1]["fast_s"] / n[-1]), "k-", lw=0.5, alpha=0.5, label="linear in n_potential")
    ax.set_xlabel("n_potential")
    ax.set_ylabel("planning core time (s, median)")
    ax.set_title("bench-1m at spacings 8 to 0.17 mm: planning time against n_potential")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig
