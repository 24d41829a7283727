"""``drakegrasp execute``: plan through the palm camera, then probe, grasp and lift in the simulated cell."""

from __future__ import annotations

import json
import logging

from drakegrasp.cli.common import check_outputs, write_atomically
from drakegrasp.cli.flags import REQUIRED_SCENE_HELP, SCENE_FLAGS, SCENE_USAGE, add_flags, verify_top


def add_parser(sub) -> None:
    p = sub.add_parser("execute", help="plan a scene's grasp and execute it in simulation: probe, grasp, lift",
                       usage=SCENE_USAGE.format(command="execute"))
    add_flags(p, "--scene", *SCENE_FLAGS, "--verify", "--verify-top", "--no-touch", "--json", "--html",
              helps={"--scene": REQUIRED_SCENE_HELP,
                     "--verify": "check the camera plan's best grasps in the planar contact check (Drake) and "
                     "execute the best one that the cell can execute and that holds, with why each better one "
                     "was passed over"})
    p.set_defaults(run=run)


def summary(result) -> str:
    lines = [result.camera_plan.camera.message]
    if result.verification is not None:
        lines.append(f"verified: {result.verification['message']}")
    plan = result.plan
    if not plan.executable:
        return "\n".join(lines + [result.message])
    x, y, z = plan.palm.X_TH[:3, 3]
    lines.append(f"executing grasp of rank {plan.grasp_rank} ({len(plan.skipped)} better ones not executable); "
                 f"palm at ({x * 1e3:.1f}, {y * 1e3:.1f}, {z * 1e3:.1f}) mm, yaw {plan.palm.yaw:.3f} rad")
    for probe in result.probes:
        found = "nothing" if probe.probed_height is None else f"{probe.probed_height * 1e3:.2f} mm"
        lines.append(f"  finger {probe.finger}: probed {found} (true {probe.true_height * 1e3:.2f} mm), "
                     f"largest probe force {probe.max_force:.1f} N")
    if result.touching is not None:
        c = result.touching.localisation.correction
        found = "no correction" if c is None else \
            (f"the part is {c.dx * 1e3:+.2f}, {c.dy * 1e3:+.2f} mm, {c.dtheta * 1e3:+.1f} mrad and "
             f"{c.dscale * 1e2:+.2f} % in scale from where the camera put it")
        lines.append(f"touches: {found}; grasp carried: {result.correction_applied}")
    elif plan.touches is not None:
        lines.append(f"touches: none made ({plan.touches.reason})")
    lines.append(f"outcome: {result.message}")
    if result.touches_before_grasp:
        lines.append("touches before the grasp: " + "; ".join(result.touches_before_grasp))
    t = result.timings_s
    lines.append(f"time: execution planning {t['execution_planning'] * 1e3:.0f} ms, simulation "
                 f"{t.get('simulation', 0.0):.1f} s for {t.get('simulated_s', 0.0):.1f} s simulated")
    return "\n".join(lines)


def run(args) -> int:
    from drakegrasp.cli.scene import drake_log_deferred, scenario_from_args
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.execution.params import ExecutionParams
    from drakegrasp.sim.execute import execute

    if args.scene is None and args.scenario_name is None:
        raise InvalidParameterError("execute needs --scene NAME or --scenario-name NAME")
    top = verify_top(args)
    check_outputs({"--html": args.html}, inputs={"--scenario": args.scenario})
    with drake_log_deferred(min_level=logging.WARNING):  # no INFO lines ("Meshcat listening ...")
        scenario = scenario_from_args(args)
        meshcat = None
        if args.html is not None:
            from drakegrasp.viz.meshcat import start_meshcat

            meshcat = start_meshcat()
        result = execute(scenario, params=ExecutionParams(localise_by_touch=not args.no_touch), meshcat=meshcat,
                         verify_top=top)
    if args.html is not None:
        from pathlib import Path

        write_atomically(args.html, lambda tmp: Path(tmp).write_text(meshcat.StaticHtml()), "--html")
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(summary(result))
        if args.html:
            print(f"recording written to {args.html}")
    return 0
