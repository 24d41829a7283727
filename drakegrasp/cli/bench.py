"""``drakegrasp bench``: the planners side by side in one process, medians and ratios."""

from __future__ import annotations

import argparse
import json

from drakegrasp.cli.common import check_outputs, save_figure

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
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--plot", metavar="FILE.png", help="log-log plot of time against n_potential")
    bench.add_argument("--repeats", type=repeats, default=7, help=f"repeats per case, 1 to {MAX_REPEATS} "
                       "(median reported)")
    bench.add_argument("--quick", action="store_true", help="small sweep (for smoke tests)")
    bench.add_argument("--default-heap", action="store_true",
                       help="leave the allocator's settings as they are (see drakegrasp.heap)")
    bench.set_defaults(run=run)


def run(args) -> int:
    from drakegrasp.bench import run_bench

    check_outputs({"--plot": args.plot}, suffixes={"--plot": ".png"})
    report = run_bench(args.repeats, quick=args.quick, progress=None if args.json else print,
                       freed_memory_kept=bool(getattr(args, "freed_memory_kept", False)))
    if args.plot:
        from drakegrasp.viz.plot import sweep_figure

        save_figure(args.plot, sweep_figure(report["sweep"]), "--plot")
    if args.json:
        print(json.dumps(report))
    identical = all(c["identical"] for c in report["cases"]) and all(p["identical"] for p in report["sweep"])
    return 0 if identical else 1
