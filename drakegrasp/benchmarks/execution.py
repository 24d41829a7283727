"""Benchmark of execution planning (pure) and, on request, of the simulated execution (Drake layer).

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
    inp = load_planning_input(example=name)  # R_f: the part's own (catalog.settings), the tip's contact radius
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


def summary_lines(report: dict) -> list[str]:
    """One line per case of :func:`run_execution_bench`'s report (with the simulated execution where
    it ran one)."""
    return [f"{c['name']:9s} execution planning {c['execution_planning_s'] * 1e3:6.1f} ms (median of "
            f"{report['repeats']}), grasp rank {c['grasp_rank']}"
            + (f"; simulated execution {c['execution_wall_s']:.1f} s wall for {c['simulated_s']:.1f} s "
               f"simulated, lifted {c['lifted']}, slip {c['slip_m'] * 1e3:.2f} mm" if "execution_wall_s" in c else "")
            for c in report["cases"]]
