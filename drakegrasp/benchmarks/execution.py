"""Benchmark of execution planning (pure) and, on request, of the simulated execution.

:func:`run_execution_bench` times :func:`drakegrasp.execution.plan.plan_execution` on the real
parts and square-1, on their analytic outlines at a fixed pose, with the true heights (medians of
``repeats`` runs after one warm-up), and with ``simulate`` one whole simulated execution per part
in the station (wall time, simulated time, outcome). Nothing is printed here.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

#: The cases and the pose (x, y, yaw in T) they are planned at.
CASES = ("part1", "part2", "part3", "square-1")
POSE = (0.01, -0.005, 0.4)


def _inputs(name: str):
    """(grasps in T best first, material in T, PartFacts, Fingertip, height_at) of a catalog part."""
    import shapely.affinity

    from drakegrasp.catalog import get_example
    from drakegrasp.catalog.bodies import part_prisms, top_height_at
    from drakegrasp.execution.facts import fingertip_of, part_facts
    from drakegrasp.inputs import load_planning_input
    from drakegrasp.modelgen import default_fingertip
    from drakegrasp.planning import plan, ranked_grasps

    x, y, yaw = POSE
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    t = np.array([x, y])
    tip = fingertip_of(default_fingertip(name))
    prisms, density = part_prisms(name)
    mass = density * sum(p.footprint.area * (p.z_top - p.z_bottom) for p in prisms)
    facts = part_facts(name, mass, tip.name, get_example(name).height)
    inp = load_planning_input(example=name, finger_radius=tip.contact_radius(facts))
    result = plan(inp.model, inp.planner_params)
    grasps = [(np.array([R @ f.contact + t for f in g.fingers]), np.array([R @ f.normal for f in g.fingers]))
              for g in ranked_grasps(result, 20)]
    material = shapely.affinity.translate(shapely.affinity.rotate(get_example(name).shape.polygon(1e-4), yaw,
                                                                  origin=(0, 0), use_radians=True), x, y)
    return grasps, material, facts, tip, (lambda p: top_height_at(name, R.T @ (np.asarray(p) - t)))


def run_execution_bench(repeats: int = 7, simulate: bool = False) -> dict:
    """Medians (s) of execution planning per case, and with ``simulate`` one simulated execution each."""
    from drakegrasp.execution.plan import plan_execution

    cases = []
    for name in CASES:
        grasps, material, facts, tip, height_at = _inputs(name)
        plan_execution(grasps, material, facts, tip, height_at)  # warm-up
        seconds = []
        for _ in range(repeats):
            t = time.perf_counter()
            ep = plan_execution(grasps, material, facts, tip, height_at)
            seconds.append(time.perf_counter() - t)
        case = {"name": name, "execution_planning_s": statistics.median(seconds), "executable": ep.executable,
                "grasp_rank": ep.grasp_rank}
        if simulate:
            from drakegrasp.cell.scenario import PlanarPose, Scenario
            from drakegrasp.sim.execute import execute

            t = time.perf_counter()
            run = execute(Scenario(part=name, pose=PlanarPose(*POSE)))
            case.update({"execution_wall_s": time.perf_counter() - t, "simulation_s": run.timings_s.get("simulation"),
                         "simulated_s": run.timings_s.get("simulated_s"), "lifted": run.lifted,
                         "slip_m": run.slip_m,
                         "probe_errors_m": [p.probed_height - p.true_height for p in run.probes
                                            if p.probed_height is not None]})
        cases.append(case)
    return {"cases": cases, "repeats": repeats}


#: The full check's configurations :func:`run_full_check_bench` sets side by side: as it was (the
#: arm's transit simulated, the held phases in the cell at its 1 ms step, the fingertips on the
#: model file's collision mesh, no margins) and as it is (the defaults: the arm starting at the
#: probing pose, the hand's plant, the gridded contact mesh, the margins).
FULL_CHECK_CONFIGS = ("cell", "hand")


def _full_check_config(name: str, scenario):
    """(scenario, FullCheckParams, arm_transit) of configuration ``name`` (see ``FULL_CHECK_CONFIGS``)."""
    from dataclasses import replace

    from drakegrasp.verification.full import HELD_IN_CELL, FullCheckParams

    if name == "cell":
        return (replace(scenario, fingertip_contact_cell=0.0), FullCheckParams(held_model=HELD_IN_CELL, margins=False),
                True)
    return scenario, FullCheckParams(), None


def run_full_check_bench(names=("part1", "part2", "part3"), configs=FULL_CHECK_CONFIGS) -> dict:
    """The full check of each part at its named scenario's pose (``models/scenarios.yaml`` where
    there is one, else the default scenario) in each configuration of ``FULL_CHECK_CONFIGS``, one
    after the other in this process: per part and configuration the wall time (s) of the check
    without the margins (``check_s``: first image, plans, execution, nominal loads and shake) and
    of the margins, the simulated time, the verdict and its reasons, the margins; per
    configuration the median ``check_s``; per part whether the verdicts agree. One run each (the
    old configuration takes about a minute a part)."""
    from drakegrasp.cell.scenario import Scenario, load_scenario, named_scenarios
    from drakegrasp.sim.full_check import full_check

    parts = {}
    for name in names:
        base = load_scenario(scenario_name=name) if name in named_scenarios() else Scenario(part=name)
        runs = {}
        for config in configs:
            scenario, params, arm_transit = _full_check_config(config, base)
            checked = full_check(scenario, params, arm_transit=arm_transit)
            v, t = checked.verdict, checked.timings_s
            margins = t.get("margins", 0.0)
            runs[config] = {"wall_s": v.wall_time_s, "check_s": v.wall_time_s - margins, "margins_s": margins,
                            "execution_s": t.get("execution"), "held_s": t.get("held"),
                            "simulated_s": v.sim_time_s, "verdict": v.verdict, "reasons": list(v.reasons),
                            "margins": {f: {"capacity": m["capacity"], "above_ceiling": m["above_ceiling"],
                                            "unit": m["unit"]} for f, m in (v.margins or {}).items()
                                        if not m.get("not_measured")}}
        parts[name] = {"runs": runs, "same_verdict": len({r["verdict"] for r in runs.values()}) == 1}
    medians = {c: statistics.median(p["runs"][c]["check_s"] for p in parts.values()) for c in configs} \
        if parts else {}
    return {"parts": parts, "median_check_s": medians}


def full_check_lines(report: dict) -> list[str]:
    """The full check bench (:func:`run_full_check_bench`) as lines for a terminal."""
    lines = []
    for name, part in report["parts"].items():
        for config, r in part["runs"].items():
            margins = "; ".join(f"{f} " + ("above the ceiling" if m["above_ceiling"] else f"{m['capacity']:.3g} {m['unit']}")
                                for f, m in r["margins"].items())
            lines.append(f"{name:6s} {config:4s} check {r['check_s']:5.1f} s wall (to the lift {r['execution_s'] or 0:.1f} s, "
                         f"held {r['held_s'] or 0:.1f} s) + margins {r['margins_s']:.1f} s, {r['simulated_s']:.1f} s "
                         f"simulated: {r['verdict']}" + (f" ({'; '.join(r['reasons'][:2])})" if r["reasons"] else "")
                         + (f"\n       margins: {margins}" if margins else ""))
        lines.append(f"{name:6s} verdicts {'agree' if part['same_verdict'] else 'DIFFER'}")
    lines += [f"median check {config}: {s:.1f} s wall per grasp" for config, s in report["median_check_s"].items()]
    return lines
