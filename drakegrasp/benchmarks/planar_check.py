"""Benchmark of the planar contact check (Drake layer): its wall time per grasp on built-in shapes.

:func:`time_planar_check` builds the check (:class:`drakegrasp.sim.planar_check.PlanarCheck`) once
per shape and checks its best grasps one after the other; :func:`summary_lines` prints nothing
itself, it gives the command's lines.
"""

from __future__ import annotations

import time
from typing import Optional

import numpy as np

#: Built-in shapes whose planar check is timed: the numerical examples, the plate and the parts.
NAMES = ("square-1", "square-2", "square-3", "triangle", "plate-holes", "part1", "part2", "part3")
#: Best grasps checked per shape.
N_GRASPS = 3


def time_planar_check(names=NAMES, n_grasps: int = N_GRASPS, params=None) -> dict:
    """Wall time of the planar check on built-in shapes: for each, the check built once, then its
    ``n_grasps`` best grasps checked one after the other (``params``: a
    :class:`~drakegrasp.verification.planar_params.PlanarCheckParams`, None for the defaults). Returns,
    per name, the build time and each check's wall time and processor time (s), their medians,
    the plant's time step (s) and the simulated time (s) of a check."""
    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import plan
    from drakegrasp.sim.planar_check import PlanarCheck, part_body
    from drakegrasp.verification.ranking import ranked

    out = {}
    for name in names:
        inp = load_planning_input(example=name)
        result = plan(inp.model, inp.planner_params)
        t = time.perf_counter()
        check = PlanarCheck(part_body(inp.model, inp.example, params), inp.planner_params.finger_radius,
                            inp.planner_params.n_fingers, params)
        build = time.perf_counter() - t
        verdicts = [check.check(geometry) for geometry, _ in ranked(result, n_grasps)]
        walls = [v.wall_time_s for v in verdicts]
        cpus = [v.cpu_time_s for v in verdicts]
        out[name] = {"build_s": build, "check_s": walls, "median_s": _median(walls),
                     "cpu_s": cpus, "median_cpu_s": _median(cpus),
                     "time_step_s": check.time_step, "sim_time_s": verdicts[0].sim_time_s if verdicts else None,
                     "verdicts": [v.verdict for v in verdicts]}
    return out


def _median(values: list) -> Optional[float]:
    return float(np.median(values)) if values else None


def summary_lines(report: dict) -> list[str]:
    """One line per shape of :func:`time_planar_check`'s report."""
    return [f"{name:12s} planar check {r['median_s']:.2f} s wall per grasp (median of {len(r['check_s'])}), "
            f"build {r['build_s']:.2f} s, verdicts {r['verdicts']}" for name, r in report.items()]
