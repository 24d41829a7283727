"""``drakegrasp bench``: the planners side by side in one process, medians and ratios."""

from __future__ import annotations

import json

from drakegrasp.cli.common import check_output_path, save_figure
from drakegrasp.errors import InvalidParameterError


def add_parser(sub) -> None:
    bench = sub.add_parser("bench", help="time the fast planner against the reference, side by side")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--plot", metavar="FILE.png", help="log-log plot of time against n_potential")
    bench.add_argument("--repeats", type=int, default=7, help="repeats per case (median reported)")
    bench.add_argument("--quick", action="store_true", help="small sweep (for smoke tests)")
    bench.add_argument("--default-heap", action="store_true",
                       help="leave the allocator's settings as they are (see drakegrasp.heap)")
    bench.set_defaults(run=run)


def run(args) -> int:
    from drakegrasp.bench import run_bench

    check_output_path(args.plot, "--plot", ".png")
    if args.repeats < 1:
        raise InvalidParameterError(f"--repeats must be >= 1, got {args.repeats}")
    report = run_bench(args.repeats, quick=args.quick, progress=None if args.json else print,
                       freed_memory_kept=bool(getattr(args, "freed_memory_kept", False)))
    if args.plot:
        from drakegrasp.viz.plot import sweep_figure

        save_figure(args.plot, sweep_figure(report["sweep"]))
    if args.json:
        print(json.dumps(report))
    identical = all(c["identical"] for c in report["cases"]) and all(p["identical"] for p in report["sweep"])
    return 0 if identical else 1
