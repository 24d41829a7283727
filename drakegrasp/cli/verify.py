"""``drakegrasp verify``: a grasp checked in a contact simulation against the planner's verdict.

``verify (IMAGE | --example NAME) [--grasp best | --rank K | --contacts X1 Y1 ... | --sample K
[--seed S]] [--depth planar] [--json]`` plans as ``plan`` does, then holds the part with the
chosen grasp in the planar check (:mod:`drakegrasp.sim.planar_check`) and reports both
verdicts; ``--sample K`` checks K immobilizing grasps and K rejected candidates and reports how
far planner and simulation agree. Contacts are in the model's frame (m). The image's depth-image
flag is ``--depth-image`` here (``--depth`` is the verification's depth).
"""

from __future__ import annotations

import json
import os
import time

from drakegrasp.cli.common import add_planner_flags, base_params, count, finite_float, positive_float, seed
from drakegrasp.errors import DrakeGraspError, InvalidParameterError

#: Verification depths: the planar check (built) and the full grasp simulation (needs the execution stage).
DEPTHS = ("planar", "full")


def add_parser(sub) -> None:
    p = sub.add_parser("verify", help="check a grasp in a contact simulation against the planner's verdict")
    p.add_argument("image", nargs="?", help="top-down image of a light part on a dark table")
    p.add_argument("--example", metavar="NAME", help="verify on a built-in example instead of an image")
    p.add_argument("--pixel-size", type=positive_float, metavar="M", help="metres per pixel on the table")
    p.add_argument("--intrinsics", type=positive_float, nargs=4, metavar=("FX", "FY", "CX", "CY"),
                   help="camera intrinsics in pixels (with --camera-height)")
    p.add_argument("--camera-height", type=positive_float, metavar="M", help="camera height above the table")
    p.add_argument("--depth-image", action="store_true", help="the image is a depth image (.npy metres or 16-bit mm)")
    p.add_argument("--threshold", type=finite_float, metavar="LEVEL", help="fixed grey threshold (default Otsu)")
    add_planner_flags(p)
    which = p.add_mutually_exclusive_group()
    which.add_argument("--grasp", choices=("best",), help="the planner's optimum (the default)")
    which.add_argument("--rank", type=count, metavar="K", help="the K-th best immobilizing grasp by Q_g")
    which.add_argument("--contacts", type=finite_float, nargs="+", metavar="X Y",
                       help="contact points X1 Y1 X2 Y2 ... in the model's frame (m), carried to the nearest "
                       "edge points")
    which.add_argument("--sample", type=count, metavar="K",
                       help="check K immobilizing grasps and K rejected candidates; report the agreement")
    p.add_argument("--seed", type=seed, default=None, help="seed of --sample (default 0)")
    p.add_argument("--depth", choices=DEPTHS, default="planar",
                   help="planar: the part in the plane between servoed fingertips (default); full: not built yet")
    p.add_argument("--density", type=positive_float, metavar="KG_M3",
                   help="density of the part (default: the catalog's)")
    p.set_defaults(run=run)


def _check_flags(args) -> None:
    if (args.image is None) == (args.example is None):
        raise InvalidParameterError("give exactly one of an IMAGE file or --example NAME")
    if args.depth == "full":
        raise InvalidParameterError("--depth full needs the execution stage (palm placement, finger positions "
                                    "and the grasp simulation in the cell), which is not built yet; "
                                    "use --depth planar")
    if args.plot:
        raise InvalidParameterError(f"--plot {args.plot!r}: verify draws no figure")
    if args.seed is not None and args.sample is None:
        raise InvalidParameterError(f"--seed {args.seed} goes with --sample K")
    if args.contacts is not None and len(args.contacts) % 2:
        raise InvalidParameterError(f"--contacts needs X Y pairs, got {len(args.contacts)} numbers")


def _selection(args, result):
    """(label, geometry, planner verdict) of each grasp to check."""
    from drakegrasp.verification import contacts_verdict, ranked, sample

    if args.contacts is not None:
        geometry, verdict = contacts_verdict(result, args.contacts)
        return [("contacts", geometry, verdict)]
    if args.sample is not None:
        return sample(result, args.sample, seed=args.seed or 0)
    k = args.rank or 1
    grasps = ranked(result, count=k)
    if not grasps and args.rank is None:  # no immobilizing grasp: a result (the plan's message says why)
        return []
    if len(grasps) < k:
        raise InvalidParameterError(f"--rank {k}: there are only {len(grasps)} immobilizing grasps")
    geometry, verdict = grasps[k - 1]
    return [("best" if k == 1 else f"rank {k}", geometry, verdict)]


def _limits(args) -> dict:
    """The work limits of the planner flags that have them (``--max-candidates``, ``--max-edge-points``)."""
    return {key: getattr(args, key) for key in ("max_candidates", "max_edge_points")
            if getattr(args, key, None) is not None}


def run(args) -> int:
    _check_flags(args)
    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import plan

    t_start = time.perf_counter()
    inp = load_planning_input(
        image=args.image, example=args.example, pixel_size=args.pixel_size,
        intrinsics=tuple(args.intrinsics) if args.intrinsics else None, camera_height=args.camera_height,
        depth=args.depth_image, finger_radius=args.finger_radius, spacing=args.spacing,
        path_displacement=args.delta_g, n_fingers=args.fingers, scale=args.scale, threshold_level=args.threshold,
        planner_params=base_params(args), **_limits(args))
    t = time.perf_counter()
    result = plan(inp.model, inp.planner_params, planner=args.planner)
    timings = {"vision" if args.image else "edge_model": inp.seconds, "planning": time.perf_counter() - t}
    t = time.perf_counter()
    chosen = _selection(args, result)
    timings["selection"] = time.perf_counter() - t
    from drakegrasp.sim.planar_check import PlanarCheck, part_body
    from drakegrasp.verification.verdict import Agreement, PlanarCheckParams, VerifiedGrasp

    t = time.perf_counter()
    check_params = PlanarCheckParams(density=args.density)
    params = inp.planner_params
    body = part_body(inp.model, inp.example, check_params)
    check = PlanarCheck(body, params.finger_radius, params.n_fingers, check_params)
    timings["build"] = time.perf_counter() - t
    verified, failures = [], []
    for label, geometry, verdict in chosen:
        try:
            verified.append(VerifiedGrasp(label, geometry, verdict, check.check(geometry)))
        except DrakeGraspError as error:  # the contact solver gave up on this one: say so, go on
            if args.sample is None:
                raise
            failures.append({"label": label, "error": str(error)})
    timings["checks"] = [v.simulation.wall_time_s for v in verified]
    timings["total"] = time.perf_counter() - t_start
    name = args.example or os.path.basename(args.image)
    out = {"part": name, "frame": inp.model.frame, "depth": args.depth,
           "plan": {"n_potential": result.n_potential, "n_immobilizing": result.n_immobilizing,
                    "rejected": dict(result.rejected), "message": result.message},
           "body": {"source": body.source, "density": body.density, "mass": check.mass,
                    "radius_of_gyration": check.radius_of_gyration},
           "check_params": check_params.to_dict(),
           "verdicts": [v.to_dict() for v in verified]}
    if failures:
        out["not_simulated"] = failures
    if args.sample is not None:
        agreement = Agreement.of(verified, check_params, params.ceva_tolerance)
        out["agreement"] = agreement.to_dict()
    out["timings_s"] = timings
    if args.json:
        print(json.dumps(out))
    else:
        print(_summary(out, verified))
    return 0


def _summary(out: dict, verified) -> str:
    lines = [f"{out['part']}: {out['plan']['message']}",
             f"planar check of a {out['body']['mass'] * 1e3:.4g} g body ({out['body']['source']}), "
             f"r_g {out['body']['radius_of_gyration'] * 1e3:.3g} mm"]
    if not verified:
        lines.append("  nothing to verify")
    for v in verified:
        s, p = v.simulation, v.planner
        planner = p.verdict + (f" ({p.failed_step})" if p.failed_step else "") + \
            (f" ({p.reason})" if p.verdict == "not a candidate" else "")
        worst = max(s.disturbances, key=lambda d: d.peak_displacement, default=None)
        turned = max((d.peak_rotation for d in s.disturbances), default=0.0)
        detail = "" if worst is None else (f"; largest displacement {worst.peak_displacement * 1e3:.3g} mm "
                                           f"({worst.name}), rotation {turned:.3g} rad")
        lines.append(f"  {v.label}: planner {planner}; simulation {s.verdict}{detail}; "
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
