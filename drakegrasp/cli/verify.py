"""``drakegrasp verify``: a grasp checked in a contact simulation against the planner's verdict.

``verify (IMAGE | OUTLINE | --example NAME | --scene NAME) [--grasp best | --rank K | --contacts
X1 Y1 ... | --sample K [--seed S]] [--check planar|full] [--json]`` plans as ``plan`` does, then
checks the chosen grasp in a contact simulation and reports the planner's verdict and the
simulation's side by side:

- ``--check planar`` (the default) holds the part with the grasp in the planar check
  (:mod:`drakegrasp.sim.planar_check`); ``--sample K`` checks K immobilizing grasps and K
  rejected candidates and reports how far planner and simulation agree. Contacts are in the
  model's frame (m). A scene is planned through its palm camera and checked on the camera's
  outline extruded to the check's part height.
- ``--check full`` (a scene only) executes the grasp in the cell, lifts the part and loads and
  shakes it (:mod:`drakegrasp.sim.full_check`): the best executable grasp, or ``--rank K``.

Its shared flags (input, scene, planner, outputs) are :mod:`drakegrasp.cli.flags`'s, as in ``plan``.
"""

from __future__ import annotations

import json
import os

from drakegrasp.cli.common import (MAX_DENSITY, base_params, check_outputs, count, density, finite_float,
                                   sample_size)
from drakegrasp.cli.flags import IMAGE_FLAGS, PLANNER_FLAGS, SCENE_FLAGS, add_flags
from drakegrasp.errors import InvalidParameterError
from drakegrasp.verification.planar_params import FINGERTIP_FRICTION, MAX_FINGERTIP_FRICTION

#: The checks: the planar check, and the full check of the executed grasp in the cell.
CHECKS = ("planar", "full")


def add_parser(sub) -> None:
    p = sub.add_parser("verify", help="check a grasp in a contact simulation against the planner's verdict")
    p.add_argument("image", nargs="?", metavar="FILE",
                   help="top-down image of a light part on a dark table, or an outline drawing (.dxf, .svg)")
    add_flags(p, "--example", "--scene", *[f for f in SCENE_FLAGS if f != "--seed"], *IMAGE_FLAGS, *PLANNER_FLAGS,
              "--json")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--grasp", choices=("best",), help="the planner's optimum (the default)")
    which.add_argument("--rank", type=count, metavar="K", help="the K-th best immobilizing grasp by Q_g")
    which.add_argument("--contacts", type=finite_float, nargs="+", metavar="X Y",
                       help="contact points X1 Y1 X2 Y2 ... in the model's frame (m), carried to the nearest "
                       "edge points")
    which.add_argument("--sample", type=sample_size, metavar="K",
                       help="check K immobilizing grasps and K rejected candidates; report the agreement")
    add_flags(p, "--seed", helps={"--seed": "seed of --sample (default 0); with --scene, of the part's random pose"})
    p.add_argument("--check", choices=CHECKS, default="planar",
                   help="planar: the part in the plane between servoed fingertips (default); full: the grasp "
                   "executed in the cell (--scene), the part lifted, loaded in and out of the plane and shaken")
    add_flags(p, "--html", "--no-touch", helps={"--html": "with --check full: write the simulation as a Meshcat "
                                                          "recording in one HTML file",
                                                "--no-touch": "with --check full: execute without touching the "
                                                "part's edge first (the grasp goes where the camera puts the part)"})
    p.add_argument("--density", type=density, metavar="KG_M3",
                   help=f"density of the part (default: the catalog's; at most {MAX_DENSITY:g})")
    p.add_argument("--with-friction", type=finite_float, default=FINGERTIP_FRICTION, metavar="MU",
                   help="with --check planar: check each grasp again with this fingertip friction, beside the "
                   f"frictionless verdict (default {FINGERTIP_FRICTION:g}, the hand's; 0: only the frictionless "
                   "check)")
    p.set_defaults(run=run)


#: Flags of a scene only, and flags a scene does not take (its part is planned through the palm camera).
SCENE_ONLY = (("--pose", "pose"), ("--fingertip", "fingertip"), ("--scenario", "scenario"), ("--html", "html"))
NOT_FOR_SCENES = (("--pixel-size", "pixel_size"), ("--intrinsics", "intrinsics"),
                  ("--camera-height", "camera_height"), ("--depth-image", "depth_image"),
                  ("--threshold", "threshold"), ("--units", "units"), ("--scale", "scale"),
                  ("--max-candidates", "max_candidates"), ("--max-edge-points", "max_edge_points"),
                  ("--sample", "sample"))


def _is_scene(args) -> bool:
    return args.scene is not None or (args.scenario_name is not None and args.image is None
                                      and args.example is None)


def _check_flags(args) -> None:
    sources = [x for x in (args.image, args.example, args.scene) if x is not None]
    if len(sources) != 1 and not (args.scenario_name and not sources):
        raise InvalidParameterError("give exactly one of an IMAGE or outline FILE (.dxf, .svg), --example NAME "
                                    "or --scene NAME")
    if _is_scene(args):
        given = [flag for flag, key in NOT_FOR_SCENES if getattr(args, key, None) not in (None, False)]
        given += ["--sampling centred"] if args.sampling == "centred" else []
        if given:
            raise InvalidParameterError(f"{', '.join(given)}: not for --scene, whose part is planned through the "
                                        "palm camera and checked one grasp at a time")
        if args.check == "full" and args.contacts is not None:
            raise InvalidParameterError("--contacts goes with --check planar: the full check executes a grasp of "
                                        "the camera plan (the best executable, or --rank K)")
    else:
        given = [flag for flag, key in SCENE_ONLY + (("--scenario-name", "scenario_name"),)
                 if getattr(args, key, None) not in (None, False)]
        if given:
            raise InvalidParameterError(f"{', '.join(given)}: go with --scene")
        if args.check == "full":
            raise InvalidParameterError("--check full executes the grasp in the Drake cell: give --scene NAME "
                                        "(a part or built-in example on the table)")
    if args.html is not None and args.check != "full":
        raise InvalidParameterError("--html goes with --check full")
    if args.seed is not None and args.sample is None and not _is_scene(args):
        raise InvalidParameterError(f"--seed {args.seed} goes with --sample K or --scene NAME")
    if not 0 <= args.with_friction <= MAX_FINGERTIP_FRICTION:
        raise InvalidParameterError(f"--with-friction {args.with_friction:g}: must be from 0 to "
                                    f"{MAX_FINGERTIP_FRICTION:g}")
    if args.contacts is not None and len(args.contacts) % 2:
        raise InvalidParameterError(f"--contacts needs X Y pairs, got {len(args.contacts)} numbers")


def _limits(args) -> dict:
    """The work limits of the planner flags that have them (``--max-candidates``, ``--max-edge-points``)."""
    return {key: getattr(args, key) for key in ("max_candidates", "max_edge_points")
            if getattr(args, key, None) is not None}


def run(args) -> int:
    _check_flags(args)
    if _is_scene(args):
        check_outputs({"--html": args.html}, inputs={"--scenario": args.scenario}, suffixes={"--html": ".html"})
        from drakegrasp.cli.verify_scene import run_scene

        return run_scene(args)
    from drakegrasp.inputs import is_outline_file, load_planning_input
    from drakegrasp.sim.verify_planar import verify_planar

    outline = args.image if args.image is not None and is_outline_file(args.image) else None
    inp = load_planning_input(
        image=None if outline else args.image, outline=outline, units=args.units, example=args.example,
        pixel_size=args.pixel_size,
        intrinsics=tuple(args.intrinsics) if args.intrinsics else None, camera_height=args.camera_height,
        depth=args.depth_image, finger_radius=args.finger_radius, spacing=args.spacing,
        path_displacement=args.delta_g, n_fingers=args.fingers, scale=args.scale, threshold_level=args.threshold,
        planner_params=base_params(args), **_limits(args))
    report = verify_planar(inp, args.example or os.path.basename(args.image), contacts=args.contacts,
                           sample=args.sample, rank=args.rank, seed=args.seed or 0, density=args.density,
                           with_friction=args.with_friction, planner=args.planner)
    out, verified = report.to_dict(), report.verified
    if args.json:
        print(json.dumps(out))
    else:
        print(_summary(out, verified))
    return 0


def _summary(out: dict, verified) -> str:
    lines = [f"{out['part']}: {out['plan']['message']}",
             f"planar check of a {out['body']['mass'] * 1e3:.4g} g body ({out['body']['source']}), "
             f"r_g {out['body']['radius_of_gyration'] * 1e3:.3g} mm"]
    if not verified and not out.get("not_simulated"):
        lines.append("  nothing to verify")
    for f in out.get("not_simulated", ()):
        lines.append(f"  {f['label']}: not simulated: {f['reason']}")
    for v in verified:
        s, p = v.simulation, v.planner
        planner = p.verdict + (f" ({p.failed_step})" if p.failed_step else "") + \
            (f" ({p.reason})" if p.verdict == "not a candidate" else "")
        worst = max(s.disturbances, key=lambda d: d.peak_displacement, default=None)
        turned = max((d.peak_rotation for d in s.disturbances), default=0.0)
        detail = "" if worst is None else (f"; largest displacement {worst.peak_displacement * 1e3:.3g} mm "
                                           f"({worst.name}), rotation {turned:.3g} rad")
        rough = "" if v.with_friction is None else f"; with friction {v.with_friction.verdict}"
        rough += " (held only with friction)" if v.held_by == "friction" else ""
        lines.append(f"  {v.label}: planner {planner}; simulation {s.verdict}{detail}{rough}; "
                     f"{s.wall_time_s:.2f} s")
        if s.reasons:
            lines.append(f"    why: {'; '.join(s.reasons[:3])}")
    if "agreement" in out:
        a = out["agreement"]
        rate = "n/a" if a["rate"] is None else f"{a['rate']:.3f}"
        lines.append(f"agreement {rate} over {a['n']}: immobilizing held {a['immobilizing_held']}, escaped "
                     f"{a['immobilizing_escaped']}; rejected held {a['rejected_held']}, "
                     f"escaped {a['rejected_escaped']}")
        if a["stiffness_rank_correlation"] is not None:
            lines.append(f"Spearman lambda_mean vs measured stiffness: {a['stiffness_rank_correlation']:.3f} "
                         f"over {a['n_correlated']} grasps")
    lines.append(f"time: {out['timings_s']['total']:.2f} s")
    return "\n".join(lines)
