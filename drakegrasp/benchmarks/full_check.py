"""Benchmark of the full check (Drake layer): as it was against as it is, side by side.

:func:`run_full_check_bench` runs :func:`drakegrasp.sim.full_check.full_check` on the parts in
each configuration of ``FULL_CHECK_CONFIGS`` one after the other in one process;
:func:`summary_lines` gives the command's lines. Nothing is printed here.
"""

from __future__ import annotations

import statistics


#: The full check's configurations :func:`run_full_check_bench` sets side by side: as it was (the
#: arm's transit simulated, the execution's full lift, the held phases in the cell at its former
#: 1 ms step, the fingertips on the model file's collision mesh, no margins, no touches) and as it is
#: (the defaults: the arm starting at the probing pose, the touches, the fingers probing
#: together, a lift clear of the table, the hand's plant, the gridded contact mesh, the margins),
#: and between them the defaults with the fingers probing one at a time, the execution's own
#: 80 mm lift and hold and no touches (``full-lift``, the check before it probed together and
#: lifted only clear of the table) and the defaults without the touches (``no-touch``: what the
#: touches cost), and the defaults with the cell at its former step (``hand-1ms``: 1 ms and
#: SAP's default near-rigid threshold, what the 2 ms step saves).
FULL_CHECK_CONFIGS = ("cell", "full-lift", "no-touch", "hand-1ms", "hand")
#: The cell's time step (s) and SAP near-rigid threshold before they became
#: ``drakegrasp.cell.scenario.TIME_STEP`` and ``NEAR_RIGID_THRESHOLD``.
FORMER_TIME_STEP, FORMER_NEAR_RIGID_THRESHOLD = 1e-3, 1.0


def _at_former_step(scenario):
    """``scenario`` with the cell's plant at its former time step and near-rigid threshold."""
    from dataclasses import replace

    from pydrake.multibody.plant import MultibodyPlantConfig

    config = scenario.plant_config
    return replace(scenario, plant_config=MultibodyPlantConfig(
        time_step=FORMER_TIME_STEP, discrete_contact_approximation=config.discrete_contact_approximation,
        contact_model=config.contact_model, sap_near_rigid_threshold=FORMER_NEAR_RIGID_THRESHOLD))


def _full_check_config(name: str, scenario):
    """(scenario, FullCheckParams, ExecutionParams, arm_transit) of configuration ``name`` (see
    ``FULL_CHECK_CONFIGS``)."""
    from dataclasses import replace

    from drakegrasp.execution.params import ExecutionParams
    from drakegrasp.verification.full import HELD_IN_CELL, FullCheckParams

    one_at_a_time = ExecutionParams(probe_together=False, localise_by_touch=False)
    execution_lift = {"lift_height": None, "lift_hold": None, "min_settle_time": 0.1}  # as before the 10 mm lift
    if name == "cell":
        return (replace(_at_former_step(scenario), fingertip_contact_cell=0.0),
                FullCheckParams(held_model=HELD_IN_CELL, margins=False, **execution_lift), one_at_a_time, True)
    if name == "full-lift":
        return scenario, FullCheckParams(**execution_lift), one_at_a_time, None
    if name == "no-touch":
        return scenario, FullCheckParams(), ExecutionParams(localise_by_touch=False), None
    if name == "hand-1ms":
        return _at_former_step(scenario), FullCheckParams(), None, None
    return scenario, FullCheckParams(), None, None


def run_full_check_bench(names=("part1", "part2", "part3"), configs=FULL_CHECK_CONFIGS) -> dict:
    """The full check of each part at its named scenario's pose (``models/scenarios.yaml`` where
    there is one, else the default scenario) in each configuration of ``FULL_CHECK_CONFIGS``, one
    after the other in this process: per part and configuration the wall time (s) of the check
    without the margins (``check_s``: first image, plans, execution, nominal loads and shake) and
    of the margins, the simulated time, the verdict and its reasons, the margins; per
    configuration the median ``check_s``; per part whether the verdicts agree. One run each (the
    old configuration takes about a minute a part)."""
    from drakegrasp.cell.scenario_loading import scenario_of
    from drakegrasp.sim.full_check import full_check

    parts = {}
    for name in names:
        base = scenario_of(name)
        runs = {}
        for config in configs:
            scenario, params, execution_params, arm_transit = _full_check_config(config, base)
            checked = full_check(scenario, params, execution_params, arm_transit=arm_transit)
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


def summary_lines(report: dict) -> list[str]:
    """The full check bench (:func:`run_full_check_bench`) as lines for a terminal."""
    lines = []
    for name, part in report["parts"].items():
        for config, r in part["runs"].items():
            margins = "; ".join(f"{f} " + ("above the ceiling" if m["above_ceiling"] else f"{m['capacity']:.3g} {m['unit']}")
                                for f, m in r["margins"].items())
            lines.append(f"{name:6s} {config:9s} check {r['check_s']:5.1f} s wall (to the lift {r['execution_s'] or 0:.1f} s, "
                         f"held {r['held_s'] or 0:.1f} s) + margins {r['margins_s']:.1f} s, {r['simulated_s']:.1f} s "
                         f"simulated: {r['verdict']}" + (f" ({'; '.join(r['reasons'][:2])})" if r["reasons"] else "")
                         + (f"\n       margins: {margins}" if margins else ""))
        lines.append(f"{name:6s} verdicts {'agree' if part['same_verdict'] else 'DIFFER'}")
    lines += [f"median check {config}: {s:.1f} s wall per grasp" for config, s in report["median_check_s"].items()]
    return lines
