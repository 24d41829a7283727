"""The drakegrasp command line: parse, call the API, print.

``drakegrasp plan`` runs the core only (no pydrake import); ``bench`` measures
the planners side by side; the Drake subcommands load the Drake layer on use.
Bad input exits with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from typing import Callable, Optional

from drakegrasp.config import EQUILIBRIUM_TESTS, PLANNER_NAMES, SEGMENT_MODES
from drakegrasp.errors import DrakeGraspError, InvalidParameterError

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2)."""

    def error(self, message: str):
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def _fingers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 3:
        raise argparse.ArgumentTypeError(f"at least 3 fingers are needed, got {value}")
    return value


def write_atomically(path: str, write: Callable[[str], None]) -> None:
    """Write through a temporary file in the same folder, then rename: never half-written."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InvalidParameterError(f"folder of output file does not exist: {path!r}")
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=os.path.splitext(path)[1])
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as a plain open() would have created it
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _check_png_path(path: Optional[str], flag: str) -> None:
    if path is None:
        return
    if not path.lower().endswith(".png"):
        raise InvalidParameterError(f"{flag} must name a .png file, got {path!r}")
    if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise InvalidParameterError(f"folder of {flag} file does not exist: {path!r}")


def add_planner_flags(p: argparse.ArgumentParser) -> None:
    """Flags shared by every command that plans (lengths in metres)."""
    p.add_argument("--finger-radius", type=_positive_float, metavar="M", help="fingertip radius R_f (m)")
    p.add_argument("--spacing", type=_positive_float, metavar="M", help="edge point spacing s (m)")
    p.add_argument("--delta-g", type=_positive_float, metavar="M", help="path displacement dg (m)")
    p.add_argument("--fingers", type=_fingers, metavar="N", help="number of fingers (>= 3)")
    p.add_argument("--weights", type=_float, nargs=2, metavar=("W1", "W2"),
                   help="Q_g weights of lambda_mean and area (>= 0, sum 1)")
    p.add_argument("--scale", type=_positive_float, metavar="K", help="scale an example and its lengths")
    p.add_argument("--mode", choices=SEGMENT_MODES, help="segment selection (default concave-first)")
    p.add_argument("--equilibrium", choices=EQUILIBRIUM_TESTS,
                   help="step-4 equilibrium test (default ceva: frictionless, three fingers)")
    p.add_argument("--mu", type=_positive_float, metavar="MU", help="friction coefficient of --equilibrium friction")
    p.add_argument("--ceva-margin", type=float, metavar="M",
                   help="choose the optimum among grasps whose Ceva residual is at most tau - M (default 0)")
    p.add_argument("--ceva-tangent-error", type=float, metavar="RAD",
                   help="choose the optimum among grasps that pass Ceva's test with every tangent turned "
                   "by RAD either way (default 0, the paper's ranking; for image input see README)")
    p.add_argument("--planner", choices=PLANNER_NAMES, default="fast",
                   help="planner implementation (all return the same result)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    p.add_argument("--plot", metavar="FILE.png", help="draw the edges, the best grasp and Q_g")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="drakegrasp", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, required=True)
    plan = sub.add_parser("plan", help="plan the optimal immobilizing grasp of a part")
    plan.add_argument("image", nargs="?", help="top-down image of a light part on a dark table")
    plan.add_argument("--example", metavar="NAME", help="plan a built-in example instead of an image")
    plan.add_argument("--scene", metavar="NAME", help="plan through the palm camera of a Drake cell holding "
                      "part or example NAME (contacts in the table frame T)")
    add_scene_flags(plan)
    plan.add_argument("--save-image", metavar="FILE.png", help="with --scene: save the palm camera image")
    plan.add_argument("--edges-at-depth", action=argparse.BooleanOptionalAction, default=None,
                      help="with --scene: place each edge at the depth of its own level, read from the "
                      "palm camera's depth image (the default), or with --no-edges-at-depth on the plane "
                      "of the part's top")
    plan.add_argument("--pixel-size", type=_positive_float, metavar="M", help="metres per pixel on the table")
    plan.add_argument("--intrinsics", type=_positive_float, nargs=4, metavar=("FX", "FY", "CX", "CY"),
                      help="camera intrinsics in pixels (with --camera-height)")
    plan.add_argument("--camera-height", type=_positive_float, metavar="M", help="camera height above the table")
    plan.add_argument("--depth", action="store_true", help="the image is a depth image (.npy metres or 16-bit mm)")
    plan.add_argument("--threshold", type=_float, metavar="LEVEL", help="fixed grey threshold (default Otsu)")
    add_planner_flags(plan)
    plan.set_defaults(run=_run_plan)
    bench = sub.add_parser("bench", help="time the fast planner against the reference, side by side")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--plot", metavar="FILE.png", help="log-log plot of time against n_potential")
    bench.add_argument("--repeats", type=int, default=7, help="repeats per case (median reported)")
    bench.add_argument("--quick", action="store_true", help="small sweep (for smoke tests)")
    bench.add_argument("--default-heap", action="store_true",
                       help="leave the allocator's settings as they are (see drakegrasp.heap)")
    bench.set_defaults(run=_run_bench)
    show = sub.add_parser("show", help="draw a Drake cell and its plan in Meshcat (live, or as static HTML)")
    show.add_argument("--scene", metavar="NAME", required=True, help="part or built-in example on the table")
    add_scene_flags(show)
    show.add_argument("--scale", type=_positive_float, metavar="K", help="scale the part and its lengths")
    show.add_argument("--html", metavar="FILE", help="write one self-contained HTML file instead of serving")
    show.add_argument("--port", type=int, help="Meshcat port when live (default: Drake's first free port)")
    show.add_argument("--source", choices=("camera", "outline"), default="camera",
                      help="draw the plan through the camera (default) or from the part's outline")
    show.set_defaults(run=_run_show)
    return parser


def add_scene_flags(p: argparse.ArgumentParser) -> None:
    """Flags that place the part in the Drake cell."""
    p.add_argument("--pose", type=_float, nargs=3, metavar=("X", "Y", "YAW"),
                   help="part pose on the table (m, m, rad); default: drawn from --seed")
    p.add_argument("--seed", type=int, default=None, help="seed of the random part pose (default 0)")
    p.add_argument("--fingertip", choices=("grooved", "plain"), help="fingertips (default: the part's own)")
    p.add_argument("--scenario", metavar="FILE.yaml", help="a scenario file (flags given here override it)")


def _summary(result, name: str) -> str:
    lines = [f"{name}: {result.edge_summary['n_concave_segments']} concave and "
             f"{result.edge_summary['n_non_concave_segments']} non-concave segments, "
             f"{result.n_potential} potential grasps, {result.n_immobilizing} immobilizing"]
    rejected = ", ".join(f"{k} {v}" for k, v in result.rejected.items())
    lines.append(f"rejected: {rejected}; unreachable contacts: {result.n_infeasible_contacts}")
    if result.best is None:
        lines.append(result.message)
    else:
        b = result.best
        lines.append(f"best: {b.type}, Q_g = {b.quality:.3f}, lambda_mean = {b.lambda_mean:.4f}, "
                     f"area = {b.area * 1e6:.2f} mm^2 (frame {result.frame})")
        for i, f in enumerate(b.fingers):
            lines.append(f"  finger {i + 1}: contact ({f.contact[0] * 1e3:.2f}, {f.contact[1] * 1e3:.2f}) mm "
                         f"on segment {f.segment_index} ({f.segment_kind}, {f.edge_kind} edge)")
    planning = sum(v for k, v in result.timings_s.items() if k != "plot")
    plot = f", plot {result.timings_s['plot'] * 1e3:.0f} ms" if "plot" in result.timings_s else ""
    lines.append(f"time: {planning * 1e3:.1f} ms{plot}")
    return "\n".join(lines)


def emit_plan(args, model, result, name: str, extra_timings: dict) -> None:
    """Print (summary or JSON) and plot a plan result."""
    result.timings_s = {**extra_timings, **result.timings_s}
    if args.plot:
        from drakegrasp.plot import plot_plan

        t = time.perf_counter()
        write_atomically(args.plot, lambda tmp: plot_plan(model, result, tmp, title=name))
        result.timings_s["plot"] = time.perf_counter() - t
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(_summary(result, name))
        if args.plot:
            print(f"plot: {args.plot}")


def _base_params(args):
    """PlannerParams of the flags that are not lengths (those depend on the input)."""
    from dataclasses import replace

    from drakegrasp.config import PlannerParams

    if args.mu is not None and args.equilibrium != "friction":
        raise InvalidParameterError(f"--mu {args.mu} applies to --equilibrium friction only")
    base = PlannerParams()
    changes = {"weights": tuple(args.weights) if args.weights else None, "segment_mode": args.mode,
               "equilibrium_test": args.equilibrium, "friction_coefficient": args.mu,
               "ceva_margin": args.ceva_margin, "ceva_tangent_error": args.ceva_tangent_error}
    return replace(base, **{k: v for k, v in changes.items() if v is not None})


def _run_plan(args) -> int:
    from drakegrasp.inputs import load_planning_input
    from drakegrasp.planning import plan

    _check_png_path(args.plot, "--plot")
    _check_png_path(args.save_image, "--save-image")
    sources = [x for x in (args.image, args.example, args.scene) if x is not None]
    if len(sources) != 1:
        raise InvalidParameterError("give exactly one of an IMAGE file, --example NAME or --scene NAME")
    if args.scene is None and (args.pose or args.seed is not None or args.fingertip or args.scenario
                               or args.save_image or args.edges_at_depth is not None):
        raise InvalidParameterError("--pose, --seed, --fingertip, --scenario, --save-image and "
                                    "--edges-at-depth (or --no-edges-at-depth) go with --scene")
    if args.scene is not None:
        return _run_scene_plan(args)
    intrinsics = tuple(args.intrinsics) if args.intrinsics else None
    inp = load_planning_input(
        image=args.image, example=args.example, pixel_size=args.pixel_size, intrinsics=intrinsics,
        camera_height=args.camera_height, depth=args.depth, finger_radius=args.finger_radius,
        spacing=args.spacing, path_displacement=args.delta_g, n_fingers=args.fingers, scale=args.scale,
        threshold_level=args.threshold, planner_params=_base_params(args))
    result = plan(inp.model, inp.planner_params, planner=args.planner)
    name = args.example or os.path.basename(args.image)
    stage = "vision" if args.image is not None else "edge_model"
    emit_plan(args, inp.model, result, name, {stage: inp.seconds})
    return 0


def _scenario(args):
    """The Drake scenario of --scene and its placement flags."""
    from drakegrasp.examples import get_example
    from drakegrasp.scene import PlanarPose, Scenario, load_scenario

    get_example(args.scene)  # unknown names fail here, before Drake loads anything heavy
    if args.scenario is not None and not os.path.isfile(args.scenario):
        raise InvalidParameterError(f"scenario file not found: {args.scenario!r}")
    try:
        scenario = load_scenario(filename=args.scenario) if args.scenario else Scenario()
    except (RuntimeError, ValueError) as error:  # Drake's YAML loader names the bad key
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise InvalidParameterError(f"scenario file {args.scenario!r}: {first_line}") from None
    scenario.part = args.scene
    if args.pose is not None:
        scenario.pose = PlanarPose(*args.pose)
    if args.seed is not None:
        scenario.seed, scenario.pose = args.seed, (scenario.pose if args.pose is not None else None)
    if args.scale is not None:
        scenario.scale = args.scale
    if args.fingertip is not None:
        scenario.fingertip = args.fingertip
    return scenario


def _scene_overrides(args) -> dict:
    given = {"finger_radius": args.finger_radius, "path_displacement": args.delta_g, "spacing": args.spacing,
             "n_fingers": args.fingers}
    return {k: v for k, v in given.items() if v is not None}


def _run_scene_plan(args) -> int:
    from drakegrasp.scene import plan_through_camera

    t = time.perf_counter()
    result = plan_through_camera(_scenario(args), _base_params(args), planner=args.planner,
                                 edges_at_depth=args.edges_at_depth is not False,
                                 **_scene_overrides(args))
    seconds = time.perf_counter() - t
    if args.save_image:
        write_atomically(args.save_image, lambda tmp: result.view.image.save_png(tmp))
    camera = result.camera
    if args.json:
        camera.timings_s = {"scene_and_plans": seconds, **camera.timings_s}
        print(json.dumps({**camera.to_dict(), "scene": result.view.to_dict(), "comparison": result.comparison,
                          "outline": result.outline.to_dict()}))
    else:
        print(_summary(camera, f"{args.scene} through the palm camera"))
        c = result.comparison
        if c.get("best"):
            print(f"outline plan: {result.outline.n_potential} potential, best lambda_mean "
                  f"{c['best']['lambda_mean']['outline']:.4f}, area {c['best']['area']['outline'] * 1e6:.2f} mm^2; "
                  f"the two best grasps' contacts lie within {c['contact_distance']['max'] * 1e3:.2f} mm "
                  f"({c['contact_distance']['max_pixels']:.2f} px)")
        on = c.get("camera_best_on_outline")
        if on:
            verdict = (f"immobilizing there, Q_g {on['quality_ratio']:.3f} of the outline's best"
                       if on["immobilizing"] else f"not immobilizing there (fails {on['failed_step']})")
            print(f"the camera's best grasp on the true outline: {verdict}; its contacts lie within "
                  f"{on['contact_offset_pixels']:.2f} px of the part's edge")
    if args.plot:
        from drakegrasp.plot import plot_plan

        write_atomically(args.plot, lambda tmp: plot_plan(result.camera_model, _in_model_frame(result), tmp,
                                                          title=f"{args.scene} (palm camera)"))
    return 0


def _in_model_frame(result):
    """The camera plan with its grasp moved back into the camera edge model's frame (for plots)."""
    from dataclasses import replace

    import numpy as np

    shift = result.X_T_camera_model[:2, 3]
    best = result.camera.best
    if best is None:
        return result.camera
    fingers = tuple(replace(f, contact=tuple(np.subtract(f.contact, shift)),
                            grasp_point=tuple(np.subtract(f.grasp_point, shift))) for f in best.fingers)
    return replace(result.camera, best=replace(best, fingers=fingers))


def _run_show(args) -> int:
    from drakegrasp.scene.meshcat_view import show_scenario, start_meshcat

    if args.html is not None and not os.path.isdir(os.path.dirname(os.path.abspath(args.html))):
        raise InvalidParameterError(f"folder of --html file does not exist: {args.html!r}")
    scenario = _scenario(args)
    if args.html is not None:
        holder = {}

        def export(tmp):
            holder["plan"] = show_scenario(scenario, html=tmp, source=args.source)[1]

        write_atomically(args.html, export)
        print(f"scene written to {args.html}")
        return 0
    meshcat, _ = show_scenario(scenario, meshcat=start_meshcat(args.port), source=args.source)
    print(f"Meshcat is serving the scene at {meshcat.web_url()} (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0


def _run_bench(args) -> int:
    from drakegrasp.bench import run_bench

    _check_png_path(args.plot, "--plot")
    if args.repeats < 1:
        raise InvalidParameterError(f"--repeats must be >= 1, got {args.repeats}")
    return run_bench(args)


def main(argv: Optional[list[str]] = None) -> int:
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "default_heap", False):
            from drakegrasp.heap import keep_freed_memory

            args.freed_memory_kept = keep_freed_memory()
        return int(args.run(args) or 0)
    except _UsageError as error:
        print(str(error), file=sys.stderr)
        return EXIT_BAD_INPUT
    except DrakeGraspError as error:
        print(f"drakegrasp: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
