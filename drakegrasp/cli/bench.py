"""``drakegrasp bench``: the planners side by side in one process, medians and ratios; with one flag
another stage. A thin caller of :mod:`drakegrasp.benchmarks`: parse, run, print."""

from __future__ import annotations

import argparse
import json

from drakegrasp.cli.common import check_outputs, save_figure
from drakegrasp.cli.flags import add_flags

#: Most repeats per case ``--repeats`` takes (a full bench at 7 takes minutes; beyond this, hours).
MAX_REPEATS = 100


def repeats(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 1 <= value <= MAX_REPEATS:
        raise argparse.ArgumentTypeError(f"must be from 1 to {MAX_REPEATS}, got {text!r}")
    return value


def add_parser(sub) -> None:
    bench = sub.add_parser("bench", help="time the fast planner against the reference, side by side")
    add_flags(bench, "--json", "--plot", helps={"--plot": "log-log plot of time against n_potential (with "
                                                "--finger-counts: for each finger count; with --vision: vision "
                                                "time against image size)"})
    bench.add_argument("--repeats", type=repeats, default=7, help=f"repeats per case, 1 to {MAX_REPEATS} "
                       "(median reported)")
    bench.add_argument("--quick", action="store_true", help="small sweep (for smoke tests)")
    bench.add_argument("--default-heap", action="store_true",
                       help="leave the allocator's settings as they are (see drakegrasp.heap)")
    stage = bench.add_mutually_exclusive_group()
    stage.add_argument("--execution", action="store_true",
                       help="time execution planning of the parts instead (with --simulate: and a simulated "
                       "execution of each, about a minute apiece)")
    stage.add_argument("--vision", action="store_true",
                       help="time the fast vision against the readable one on the palm camera images (rendered "
                       "in the station), and drakegrasp plan IMAGE.png as a process, instead")
    stage.add_argument("--pipeline", action="store_true",
                       help="time the warm pipeline image -> edge model -> plan -> finger positions on part1's "
                       "palm camera image, rendered in the station (median and the split per stage) instead")
    stage.add_argument("--scene-planning", action="store_true",
                       help="time drakegrasp plan --scene part1 as a process, and compare the palm camera's windowed "
                       "supersampling with the whole view's on the parts and squares, instead")
    stage.add_argument("--planar-check", action="store_true",
                       help="time the planar contact check on the examples and parts instead")
    stage.add_argument("--full-check", action="store_true",
                       help="time the full check (execution, lift, loads, shake, margins) of part1, part2 and part3 "
                       "instead, as it was (held in the cell) and as it is (held in the hand's plant), side by side "
                       "(one run each, about a minute each)")
    stage.add_argument("--finger-counts", action="store_true",
                       help="time three, four and five fingers (fast planner against the vectorized and reference "
                       "planners) and the friction test alone, instead; --plot draws time against candidates")
    bench.add_argument("--simulate", action="store_true", help="with --execution: simulate each execution too")
    bench.add_argument("--supersampling", type=int, choices=range(1, 9), metavar="K",
                       help="with --scene-planning: render the stations' windowed images at K x K samples per "
                       "pixel (the whole-view reference stays at 3)")
    bench.set_defaults(run=run)


def _run_stage(args) -> int:
    """``--vision``, ``--finger-counts``, ``--pipeline``, ``--scene-planning``, ``--execution``, ``--planar-check`` or
    ``--full-check``: medians of that stage, as lines or JSON."""
    if args.finger_counts:
        from drakegrasp.benchmarks.fingers import fingers_figure, run_fingers_bench, summary_lines

        check_outputs({"--plot": args.plot}, suffixes={"--plot": ".png"})
        report = run_fingers_bench(args.repeats, quick=args.quick,
                                   freed_memory_kept=bool(getattr(args, "freed_memory_kept", False)))
        if args.plot:
            save_figure(args.plot, fingers_figure(report), "--plot")
        print(json.dumps(report) if args.json else "\n".join(summary_lines(report)))
        return 0 if all(c["identical"] for c in report["cases"] + report["friction_test"]) else 1
    if args.vision:
        from drakegrasp.benchmarks.vision import run_vision_bench, summary_lines

        check_outputs({"--plot": args.plot}, suffixes={"--plot": ".png"})
        report = run_vision_bench(args.repeats, freed_memory_kept=bool(getattr(args, "freed_memory_kept", False)),
                                  sizes=bool(args.plot))
        if args.plot:
            from drakegrasp.benchmarks.vision import sizes_figure

            save_figure(args.plot, sizes_figure(report), "--plot")
        print(json.dumps(report) if args.json else "\n".join(summary_lines(report)))
        return 0 if all(c["same_structure"] for c in report["cases"] + report.get("sizes", [])) else 1
    if args.pipeline:
        from drakegrasp.benchmarks.pipeline import run_pipeline_bench, summary_lines

        report = run_pipeline_bench(args.repeats)
        print(json.dumps(report) if args.json else "\n".join(summary_lines(report)))
        return 0 if report["same_plan"] and report["executable"] else 1
    if args.scene_planning:
        from drakegrasp.benchmarks.scene import run_scene_bench, summary_lines

        report = run_scene_bench(process_runs=args.repeats, supersampling=args.supersampling)
        print(json.dumps(report) if args.json else "\n".join(summary_lines(report)))
        return 0 if report["all_same_best"] else 1
    if args.execution:
        from drakegrasp.benchmarks.execution import run_execution_bench, summary_lines

        report = run_execution_bench(args.repeats, simulate=args.simulate)
    elif args.full_check:
        from drakegrasp.benchmarks.full_check import run_full_check_bench, summary_lines

        report = run_full_check_bench()
    else:
        from drakegrasp.benchmarks.planar_check import summary_lines, time_planar_check

        report = time_planar_check()
    lines = summary_lines(report)
    print(json.dumps(report) if args.json else "\n".join(lines))
    return 0


def run(args) -> int:
    from drakegrasp.benchmarks.planners import run_bench
    from drakegrasp.errors import InvalidParameterError

    if args.simulate and not args.execution:
        raise InvalidParameterError("--simulate goes with --execution")
    if args.supersampling is not None and not args.scene_planning:
        raise InvalidParameterError("--supersampling goes with --scene-planning")
    if (args.execution or args.planar_check or args.full_check or args.vision or args.finger_counts or args.pipeline
            or args.scene_planning):
        return _run_stage(args)

    check_outputs({"--plot": args.plot}, suffixes={"--plot": ".png"})
    report = run_bench(args.repeats, quick=args.quick, progress=None if args.json else print,
                       freed_memory_kept=bool(getattr(args, "freed_memory_kept", False)))
    if args.plot:
        from drakegrasp.benchmarks.planners import sweep_figure

        save_figure(args.plot, sweep_figure(report["sweep"]), "--plot")
    if args.json:
        print(json.dumps(report))
    identical = all(c["identical"] for c in report["cases"]) and all(p["identical"] for p in report["sweep"])
    return 0 if identical else 1
