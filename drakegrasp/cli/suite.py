"""``drakegrasp suite``: run a verification suite (YAML) and write its rows and report."""

from __future__ import annotations

from drakegrasp.cli.common import count


def add_parser(sub) -> None:
    p = sub.add_parser("suite", help="run a scripted verification suite: rows, report.json and report.html")
    p.add_argument("suite", metavar="SUITE.yaml", help="the suite file")
    p.add_argument("--out", metavar="DIR", required=True, help="folder of results.jsonl and the report")
    p.add_argument("--workers", type=count, metavar="N", help="worker processes (default: the cores)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:port)")
    where.add_argument("--dask-local", action="store_true", help="start a local Dask cluster for the runs")
    p.add_argument("--resume", action="store_true", help="skip the runs already in DIR/results.jsonl")
    p.add_argument("--only", metavar="RUN_ID", help="run one run alone (its id from results.jsonl)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar, even on a terminal")
    p.add_argument("--no-media", action="store_true",
                   help="no media of the worst runs in the report (the suite's media: N repeats them with "
                        "their camera image, plan plot and a recording of the check)")
    p.set_defaults(run=run)


def run(args) -> int:
    from drakegrasp.sim.suite_run import capture_media, run_one
    from drakegrasp.suites.report import build_report, make_media
    from drakegrasp.suites.runner import run_suite
    from drakegrasp.suites.spec import load_suite, only

    spec = load_suite(args.suite)
    runs = only(spec, args.only)
    summary = run_suite(runs, args.out, run_one, workers=args.workers, scheduler=args.scheduler,
                        dask_local=args.dask_local, resume=args.resume or args.only is not None,
                        progress=False if args.no_progress else None)
    media = None
    if not args.no_media:
        import logging

        from drakegrasp.cli.scene import drake_log_deferred

        with drake_log_deferred(min_level=logging.WARNING):  # no "Meshcat listening ..." per recording
            media = make_media(spec, args.out, capture_media)
    report = build_report(spec, args.out, media=not args.no_media)
    c = report["counts"]
    print(f"suite {spec.name}: {summary['done']} runs done, {summary['skipped']} already there, "
          f"{c['failed']} failed; {c['held']} held, {c['escaped']} escaped, {c['no_grasp']} without a grasp; "
          + ("no media" if media is None else
             f"media of {media['captured']} runs made ({media['seconds']:.1f} s), {media['kept']} already there")
          + f"; report in {args.out}/report.html")
    return 0
