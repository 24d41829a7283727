"""``drakegrasp verify --scene NAME``: a scene's grasp, planned through its palm camera, checked in
the planar check (``--check planar``) or executed and checked in the cell (``--check full``)."""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

from drakegrasp.cli.common import write_atomically
from drakegrasp.errors import InvalidParameterError


def run_scene(args) -> int:
    from drakegrasp.cli.common import base_params
    from drakegrasp.cli.scene import drake_log_deferred, scenario_from_args

    t_start = time.perf_counter()
    with drake_log_deferred(min_level=logging.WARNING):
        scenario = scenario_from_args(args)
        out = (_full if args.check == "full" else _planar)(args, scenario, base_params(args))
    out["timings_s"]["total"] = time.perf_counter() - t_start
    if args.json:
        print(json.dumps(out))
    else:
        print(_summary(out))
    return 0


def _planar(args, scenario, planner_params):
    from drakegrasp.cell.camera_planning import plan_through_camera
    from drakegrasp.verification.selection import select_grasps
    from drakegrasp.sim.planar_check import PlanarCheck, part_body
    from drakegrasp.verification.planar_params import PlanarCheckParams
    from drakegrasp.verification.verdict import VerifiedGrasp

    t = time.perf_counter()
    camera_plan = plan_through_camera(scenario, planner_params)
    result = camera_plan.camera
    timings = {"scene_and_plans": time.perf_counter() - t}
    chosen = select_grasps(result, contacts=args.contacts, rank=args.rank)
    t = time.perf_counter()
    check_params = PlanarCheckParams(density=args.density)
    body = part_body(camera_plan.camera_model, None, check_params)
    params = result.context.params
    check = PlanarCheck(body, params.finger_radius, params.n_fingers, check_params)
    timings["build"] = time.perf_counter() - t
    verified = [VerifiedGrasp(label, geometry, verdict, check.check(geometry)) for label, geometry, verdict in chosen]
    timings["checks"] = [v.simulation.wall_time_s for v in verified]
    out = {"part": scenario.part, "frame": "camera model", "check": "planar", "plan": _plan_dict(result),
           "body": {"source": body.source, "density": body.density, "mass": check.mass,
                    "radius_of_gyration": check.radius_of_gyration},
           "check_params": check_params.to_dict(), "verdicts": [v.to_dict() for v in verified], "timings_s": timings}
    return out


def _plan_dict(result) -> dict:
    return {"n_potential": result.n_potential, "n_immobilizing": result.n_immobilizing,
            "rejected": dict(result.rejected), "message": result.message}


def _full(args, scenario, planner_params):
    from drakegrasp.sim.full_check import full_check
    from drakegrasp.verification.ranking import ranked

    if args.density is not None:
        raise InvalidParameterError(f"--density {args.density}: the full check's part is the cell's model, "
                                    "with its own mass")
    meshcat = None
    if args.html is not None:
        from drakegrasp.viz.meshcat import start_meshcat

        meshcat = start_meshcat()
    from drakegrasp.execution.params import ExecutionParams

    rank = args.rank
    checked = full_check(scenario, planner_params=planner_params, meshcat=meshcat, rank=rank,
                         execution_params=ExecutionParams(localise_by_touch=not args.no_touch))
    if args.html is not None:
        write_atomically(args.html, lambda tmp: Path(tmp).write_text(meshcat.StaticHtml()), "--html")
    execution, verdict = checked.execution, checked.verdict
    camera = execution.camera_plan.camera
    verdicts = []
    executed = execution.plan.grasp_rank
    if executed is not None:
        grasps = ranked(camera, count=executed + 1)
        geometry, planner = grasps[executed]
        label = "best" if executed == 0 else f"rank {executed + 1}"
        verdicts.append({"label": label, "grasp": geometry.to_dict(), "planner": planner.to_dict(),
                         "simulation": verdict.to_dict(), "agrees": planner.immobilizing == verdict.held})
    out = {"part": scenario.part, "frame": "camera model", "check": "full", "plan": _plan_dict(camera),
           "check_params": checked.params.to_dict(), "verdicts": verdicts,
           "execution": execution.to_dict(), "timings_s": {**execution.timings_s, "check": verdict.wall_time_s}}
    if not verdicts:
        out["not_executed"] = {"verdict": verdict.verdict, "reasons": list(verdict.reasons)}
    if args.html is not None:
        out["html"] = args.html
    return out


def _summary(out: dict) -> str:
    lines = [f"{out['part']} through the palm camera: {out['plan']['message']}"]
    if out["check"] == "planar":
        checked = [_planar_line(v) for v in out["verdicts"]] or ["  nothing to verify"]
        return "\n".join(lines + checked + [f"time: {out['timings_s']['total']:.2f} s"])
    if not out["verdicts"]:
        return "\n".join(lines + [f"full check: {out['not_executed']['verdict']}: "
                                  + "; ".join(out["not_executed"]["reasons"]),
                                  f"time: {out['timings_s']['total']:.1f} s"])
    v = out["verdicts"][0]
    s = v["simulation"]
    mu = "the model's friction" if s["fingertip_friction"] is None else f"fingertip friction {s['fingertip_friction']:g}"
    lines.append(f"  {v['label']}: planner {v['planner']['verdict']}; full check ({mu}) {s['verdict']}")
    lines.append(f"    lifted {s['lift']['height'] * 1e3:.1f} mm (slip {s['lift']['slip'] * 1e3:.2f} mm); in the plane: "
                 f"displacement {s['in_plane']['peak_displacement'] * 1e3:.3g} mm, rotation "
                 f"{s['in_plane']['peak_rotation']:.3g} rad; out of it: displacement "
                 f"{s['out_of_plane']['peak_displacement'] * 1e3:.3g} mm, tilt {s['out_of_plane']['peak_tilt']:.3g} rad")
    shake = next((p for p in s["phases"] if p["kind"] == "shake"), None)
    if shake is not None:
        lines.append(f"    shake ({s['scales']['shake_peak_acceleration']:.2g} m/s^2): displacement "
                     f"{shake['peak_displacement'] * 1e3:.3g} mm")
    grip = s.get("grip") or {}
    if grip.get("basis") == "nominal friction":
        lines.append(f"    grip planned at the hardware's friction {grip['friction']:.2g} (the fingertips' own is "
                     f"too low to plan with)")
    margins = _margins_line(s.get("margins") or {})
    if margins:
        lines.append(f"    margins: {margins}")
    if s["reasons"]:
        lines.append(f"    why: {'; '.join(s['reasons'][:3])}")
    if "html" in out:
        lines.append(f"recording written to {out['html']}")
    lines.append(f"time: {out['timings_s']['total']:.1f} s ({s['sim_time_s']:.1f} s simulated)")
    return "\n".join(lines)


def _margins_line(margins: dict) -> str:
    """Each load family's capacity beside its nominal load, or why the margins were not measured."""
    if not margins:
        return ""
    first = next(iter(margins.values()))
    if first.get("not_measured"):
        return f"not measured ({first['not_measured']})"
    parts = []
    for family, m in margins.items():
        held = f"above the ceiling {m['ceiling']:.3g}" if m["above_ceiling"] else f"{m['capacity']:.3g}"
        parts.append(f"{family.replace('_', ' ')} {held} {m['unit']} (nominal {m['nominal']:.2g})")
    return "; ".join(parts)


def _planar_line(v: dict) -> str:
    s, p = v["simulation"], v["planner"]
    planner = p["verdict"] + (f" ({p['failed_step']})" if p["failed_step"] else "")
    worst = max((d["peak_displacement"] for d in s["disturbances"]), default=0.0)
    return f"  {v['label']}: planner {planner}; planar check {s['verdict']}; largest displacement {worst * 1e3:.3g} mm"
