"""``drakegrasp plan``: the optimal immobilizing grasp of an image, an outline drawing, an example or a scene.

An image, an outline drawing (``.dxf``, ``.svg``: by the input's extension) or an
example plans with the core only (no pydrake import); ``--scene`` loads the Drake
cell and plans through its palm camera. Every flag that does not apply to the
input is refused, and output files are checked before the work.
"""

from __future__ import annotations

import argparse
import json
import os
import time

from drakegrasp.cli.common import base_params, check_outputs, save_figure, write_atomically
from drakegrasp.cli.flags import IMAGE_FLAGS, PLANNER_FLAGS, SCENE_FLAGS, add_flags, outline_default_helps, verify_top
from drakegrasp.errors import InvalidParameterError



def add_parser(sub) -> None:
    from drakegrasp.inputs import OUTLINE_FINGER_RADIUS, OUTLINE_PATH_DISPLACEMENT, OUTLINE_SPACING

    plan = sub.add_parser("plan", help="plan the optimal immobilizing grasp of a part")
    outline = {"--spacing": OUTLINE_SPACING, "--delta-g": OUTLINE_PATH_DISPLACEMENT,
               "--finger-radius": OUTLINE_FINGER_RADIUS}
    plan.add_argument("image", nargs="?", metavar="FILE",
                      help="top-down image of a light part on a dark table, or the part's outline drawing "
                      "(.dxf or .svg), planned by default with the real parts' settings: "
                      + ", ".join(f"{flag} {value * 1e3:g} mm" for flag, value in outline.items()))
    add_flags(plan, "--example", "--scene", *SCENE_FLAGS)
    plan.add_argument("--save-image", metavar="FILE.png", help="with --scene: save the palm camera image")
    plan.add_argument("--edges-at-depth", action=argparse.BooleanOptionalAction, default=None,
                      help="with --scene: place each edge at the depth of its own level, read from the "
                      "palm camera's depth image (the default), or with --no-edges-at-depth on the plane "
                      "of the part's top")
    add_flags(plan, *IMAGE_FLAGS)
    add_flags(plan, *PLANNER_FLAGS, "--json", "--plot", helps=outline_default_helps(outline))
    add_flags(plan, "--verify", "--verify-top")
    plan.set_defaults(run=run)


def summary(result, name: str) -> str:
    """The plan as a few lines for people (mm in text, SI in JSON)."""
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


def emit_plan(args, model, result, name: str, extra_timings: dict, loop=None) -> None:
    """Print (summary or JSON) and plot a plan result (with ``loop``, the verification in the loop)."""
    result.timings_s = {**extra_timings, **result.timings_s}
    if args.plot:
        from drakegrasp.viz.plot import plan_figure

        t = time.perf_counter()
        save_figure(args.plot, plan_figure(model, result, title=name), "--plot")
        result.timings_s["plot"] = time.perf_counter() - t
    if args.json:
        print(json.dumps({**result.to_dict(), **({"verification": loop.to_dict()} if loop else {})}))
    else:
        print(summary(result, name))
        if loop is not None:
            print(f"verified: {loop.message}")
        if args.plot:
            print(f"plot: {args.plot}")


#: Flags of image, outline and example input that a scene (its palm camera) does not take.
NOT_FOR_SCENES = (("--pixel-size", "pixel_size"), ("--intrinsics", "intrinsics"),
                  ("--camera-height", "camera_height"), ("--depth-image", "depth_image"), ("--threshold", "threshold"),
                  ("--units", "units"), ("--max-candidates", "max_candidates"),
                  ("--max-edge-points", "max_edge_points"))


def run(args) -> int:
    from drakegrasp.inputs import is_outline_file, load_planning_input
    from drakegrasp.planning import plan

    sources = [x for x in (args.image, args.example, args.scene) if x is not None]
    if len(sources) != 1 and not (args.scenario_name and not sources):
        raise InvalidParameterError("give exactly one of a FILE (an IMAGE, or an outline drawing .dxf or .svg), "
                                    "--example NAME or --scene NAME")
    check_outputs({"--plot": args.plot, "--save-image": args.save_image},
                  inputs={"FILE": args.image, "--scenario": args.scenario},
                  suffixes={"--plot": ".png", "--save-image": ".png"})
    scene_flags = (args.pose or args.seed is not None or args.fingertip or args.scenario or args.scenario_name
                   or args.save_image or args.edges_at_depth is not None)
    if args.scene is None and args.scenario_name is None and scene_flags:
        raise InvalidParameterError("--pose, --seed, --fingertip, --scenario, --scenario-name, --save-image and "
                                    "--edges-at-depth (or --no-edges-at-depth) go with --scene")
    top = verify_top(args)
    if args.scene is not None or args.scenario_name is not None:
        if args.verify:
            raise InvalidParameterError("--verify goes with a FILE or --example; a scene's grasp is checked by "
                                        "drakegrasp verify --scene NAME")
        given = [flag for flag, key in NOT_FOR_SCENES if getattr(args, key) not in (None, False)]
        given += ["--sampling centred"] if args.sampling == "centred" else []
        if given:
            raise InvalidParameterError(f"{', '.join(given)}: not for --scene, whose part is planned through the "
                                        "palm camera (images, outline files and examples take them)")
        return _run_scene(args)
    outline = args.image if args.image is not None and is_outline_file(args.image) else None
    image = args.image if outline is None else None
    intrinsics = tuple(args.intrinsics) if args.intrinsics else None
    limits = {k: v for k, v in (("max_candidates", args.max_candidates), ("max_edge_points", args.max_edge_points))
              if v is not None}
    inp = load_planning_input(
        image=image, example=args.example, outline=outline, units=args.units, pixel_size=args.pixel_size,
        intrinsics=intrinsics, camera_height=args.camera_height, depth=args.depth_image,
        finger_radius=args.finger_radius, spacing=args.spacing, path_displacement=args.delta_g,
        n_fingers=args.fingers, scale=args.scale, threshold_level=args.threshold,
        planner_params=base_params(args), **limits)
    result = plan(inp.model, inp.planner_params, planner=args.planner)
    name = args.example or os.path.basename(args.image)
    stage = "vision" if image is not None else "edge_model"
    loop = _verify_in_loop(inp, result, top) if args.verify else None
    emit_plan(args, inp.model, result, name, {stage: inp.seconds}, loop)
    return 0


def _verify_in_loop(inp, result, top: int):
    """The planner's ``top`` best grasps in the planar check until one holds (Drake)."""
    from drakegrasp.sim.planar_check import PlanarCheck, part_body
    from drakegrasp.verification.loop import first_that_holds

    t = time.perf_counter()
    params = inp.planner_params
    check = PlanarCheck(part_body(inp.model, inp.example), params.finger_radius, params.n_fingers)
    loop = first_that_holds(result, check, top)
    result.timings_s["verification"] = time.perf_counter() - t
    return loop


def _scene_overrides(args) -> dict:
    given = {"finger_radius": args.finger_radius, "path_displacement": args.delta_g, "spacing": args.spacing,
             "n_fingers": args.fingers}
    return {k: v for k, v in given.items() if v is not None}


def _run_scene(args) -> int:
    from drakegrasp.cell.camera_planning import plan_through_camera
    from drakegrasp.cli.scene import drake_log_deferred, scenario_from_args

    t = time.perf_counter()
    with drake_log_deferred():
        scenario = scenario_from_args(args)
        result = plan_through_camera(scenario, base_params(args), planner=args.planner,
                                     edges_at_depth=args.edges_at_depth is not False, **_scene_overrides(args))
    seconds = time.perf_counter() - t
    if args.save_image:
        write_atomically(args.save_image, lambda tmp: result.view.image.save_png(tmp), "--save-image")
    camera = result.camera
    name = scenario.part
    if args.json:
        camera.timings_s = {"scene_and_plans": seconds, **camera.timings_s}
        print(json.dumps({**camera.to_dict(), "scene": result.view.to_dict(), "comparison": result.comparison,
                          "outline": result.outline.to_dict()}))
    else:
        print(summary(camera, f"{name} through the palm camera"))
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
        from drakegrasp.viz.plot import plan_figure

        save_figure(args.plot, plan_figure(result.camera_model, result.camera_in_model_frame(),
                                           title=f"{name} (palm camera)"), "--plot")
    return 0
