"""``drakegrasp suite``: run a verification suite (YAML) and write its rows and report.

Everything is checked before a file is touched or Drake is loaded: the flags, the suite file
and its inputs (:func:`drakegrasp.suites.spec.load_suite`), the output folder and the executor
(:class:`drakegrasp.suites.runner.SuiteSession`). Exit status 0 when every run has its row,
1 when some runs were lost with their workers (their rows are missing: ``--resume`` runs them),
2 for bad input, 130 when interrupted (the workers ended at once, the rows so far kept).
"""

from __future__ import annotations

import os
import sys

from drakegrasp.cli.common import bounded_count
from drakegrasp.suites.executors import MAX_WORKERS

#: Exit status of a suite some of whose runs were lost with their workers.
EXIT_RUNS_LOST = 1
#: Exit status of an interrupted suite (a shell's for SIGINT: 128 + 2).
EXIT_INTERRUPTED = 130


def add_parser(sub) -> None:
    p = sub.add_parser("suite", help="run a scripted verification suite: rows, report.json and report.html")
    p.add_argument("suite", metavar="SUITE.yaml", help="the suite file")
    p.add_argument("--out", metavar="DIR", required=True, help="folder of results.jsonl and the report")
    p.add_argument("--workers", type=bounded_count(MAX_WORKERS, "the most worker processes a suite starts"),
                   metavar="N", help=f"worker processes (default: the cores; at most {MAX_WORKERS})")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:port)")
    where.add_argument("--dask-local", action="store_true", help="start a local Dask cluster for the runs")
    again = p.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help="skip the runs already in DIR/results.jsonl (made with the same settings)")
    again.add_argument("--overwrite", action="store_true",
                       help="run afresh into a folder that holds another suite's results (or files of the "
                            "same names): they are replaced when the first new row is written")
    p.add_argument("--only", metavar="RUN_ID", help="repeat one run alone (its id from results.jsonl): its row "
                   "replaces its old one, the others stay")
    p.add_argument("--data-root", metavar="DIR", help="the folder the suite's image and outline files may lie in "
                   "(default: the suite file's own folder)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar, even on a terminal")
    p.add_argument("--no-media", action="store_true",
                   help="no media of the worst runs in the report (the suite's media: N repeats them with "
                        "their camera image, plan plot and a recording of the check)")
    p.set_defaults(run=run)


def run_functions():
    """The run and media functions of a suite's runs (Drake layer, loaded once all is checked)."""
    from drakegrasp.sim.suite_run import capture_media, run_one

    return run_one, capture_media


def run(args) -> int:
    from drakegrasp.errors import InvalidParameterError

    try:
        return _run(args)
    except KeyboardInterrupt:  # the workers are ended, the lock released (SuiteSession.close)
        print(f"drakegrasp: suite interrupted: the rows written so far are in {args.out!r}; --resume runs the "
              "others", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as error:  # the folder failed under the suite (a full disk, a folder removed)
        where = error.filename or args.out
        raise InvalidParameterError(f"--out {args.out!r}: {where!r}: {error.strerror or error}") from None


def _run(args) -> int:
    from drakegrasp.suites.runner import SuiteSession
    from drakegrasp.suites.spec import load_suite, only

    spec = load_suite(args.suite, data_root=args.data_root)
    runs = only(spec, args.only)
    mode = "only" if args.only is not None else "resume" if args.resume else "fresh"
    inputs = [os.path.join(r.base_dir, r.target) for r in spec.runs if r.kind in ("image", "outline")]
    with SuiteSession(spec, args.out, runs, mode=mode, overwrite=args.overwrite, workers=args.workers,
                      scheduler=args.scheduler, dask_local=args.dask_local, inputs=inputs) as session:
        run_one, capture_media = run_functions()
        summary = session.run(run_one, progress=False if args.no_progress else None)
        if session.folder_as_it_was:  # not one new row: the old rows, media and report stay as they were
            print(f"drakegrasp: suite {spec.name}: all {summary['lost']} runs were lost with their workers "
                  f"({summary['lost_error']}); {args.out} is as it was", file=sys.stderr)
            return EXIT_RUNS_LOST
        media = None
        if not args.no_media:
            import logging

            from drakegrasp.cli.scene import drake_log_deferred

            with drake_log_deferred(min_level=logging.WARNING):  # no "Meshcat listening ..." per recording
                media = session.media(capture_media)
        report = session.report(media=not args.no_media)
    c = report["counts"]
    made = "no media" if media is None else (
        f"media of {media['captured']} runs made ({media['seconds']:.1f} s), {media['kept']} already there"
        + (f", {media['blocked']} not made (their folder in media/ is not the suite's)" if media["blocked"] else "")
        + (f", {media['lost']} lost with their workers" if media["lost"] else ""))
    print(f"suite {spec.name}: {summary['done']} runs done, {summary['skipped']} already there, "
          f"{c['failed']} failed; {c['held']} held, {c['escaped']} escaped, {c['no_grasp']} without a grasp, "
          f"{c['not_simulated']} not simulated; {made}; report in {os.path.join(args.out, 'report.html')}")
    if summary["lost"]:
        print(f"drakegrasp: suite {spec.name}: {summary['lost']} runs were lost with their workers "
              f"({summary['lost_error']}); --resume runs them again", file=sys.stderr)
        return EXIT_RUNS_LOST
    return 0
