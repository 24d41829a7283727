"""Running a suite: everything checked first, then the folder claimed, the runs run, rows written as
they finish; media and report after.

A :class:`SuiteSession` opens in this order, and refuses with one error before anything is
written: the output folder (:class:`~drakegrasp.suites.folder.SuiteFolder`: writable, whose
outputs are this suite's or replaceable, no link among them, no input among them), the
executor (:func:`~drakegrasp.suites.executors.make_executor`: a scheduler address is checked
to answer as a Dask scheduler with workers), then the folder is made and locked.

``results.jsonl`` gets one line per run as it finishes (a failed run is a row with its error);
the runs' timings go to ``timings.jsonl`` beside it (with the host and process that ran each), so
that the rows themselves are the same whoever ran them and in whatever order. Modes:

- ``fresh``: every run; the new rows replace the old ones when the first of them is written;
- ``resume``: the runs without a row, or whose row was made for other settings (an edited
  suite), repeated; a torn last line is cut off first;
- ``only``: the given runs repeated, their rows replacing their old ones, the others kept.

A run whose worker was lost (a crash, a killed process, a cluster going away) has no row (so
that ``--resume`` runs it again) and is counted in the summary's ``lost``. The run function is
passed in (the CLI passes :func:`drakegrasp.sim.suite_run.run_one`), so this module needs no
Drake. A progress bar (tqdm) shows runs done, failed, the rate and the time left on a
terminal, and nothing otherwise.
"""

from __future__ import annotations

import math
import sys
from typing import Callable, Iterable, Optional

from drakegrasp.suites.executors import make_executor
from drakegrasp.suites.folder import SuiteFolder, identity

#: The ways a suite runs into its folder (module docstring).
MODES = ("fresh", "resume", "only")
#: Relative agreement of a row's settings with its run's for the row to count as that run's on
#: resume (the rows keep 12 digits of every float).
SETTINGS_TOLERANCE = 1e-9


def same_run(row: dict, run) -> bool:
    """Whether ``row`` was made for ``run`` as the suite now gives it (same id, seed, input and
    settings)."""
    def same(a, b) -> bool:
        if isinstance(a, bool) or isinstance(b, bool):
            return a is b
        if isinstance(a, (int, float)) and isinstance(b, (int, float)):
            return math.isclose(a, b, rel_tol=SETTINGS_TOLERANCE, abs_tol=1e-15)
        if isinstance(a, dict) and isinstance(b, dict):
            return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
        if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
            return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
        return a == b

    return all(same(row.get(key), value) for key, value in run.to_dict().items())


class SuiteSession:
    """One suite at work in its folder: ``with SuiteSession(...) as s: s.run(...); s.media(...);
    s.report(...)``. Construction checks everything and claims the folder (module docstring)."""

    def __init__(self, spec, out: str, runs: Optional[Iterable] = None, mode: str = "fresh",
                 overwrite: bool = False, workers: Optional[int] = None, scheduler: Optional[str] = None,
                 dask_local: bool = False, inputs: Iterable[str] = ()):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.spec, self.mode = spec, mode
        self.runs = list(spec.runs if runs is None else runs)
        inputs = [spec.path, *inputs]
        self.folder = SuiteFolder(out, identity(spec))
        self.folder.check(mode, overwrite, inputs)
        self.executor = make_executor(workers, scheduler, dask_local)
        try:
            self.fresh = self.folder.claim(mode, overwrite, inputs)
        except BaseException:
            self.executor.close()
            raise

    def __enter__(self) -> "SuiteSession":
        return self

    def __exit__(self, kind, *exc) -> None:
        self.close(abandon=kind is not None and not issubclass(kind, Exception))

    def close(self, abandon: bool = False) -> None:
        """Release the executor and the folder; ``abandon`` (an interrupt): without waiting for
        the runs under way."""
        try:
            self.executor.close(abandon)
        finally:
            self.folder.release()

    def todo(self) -> list:
        """The runs to run in this mode."""
        if self.fresh or self.mode == "only":
            return list(self.runs)
        self.folder.repair()
        rows = {r["id"]: r for r in self.folder.rows()}
        return [r for r in self.runs if not (r.id in rows and same_run(rows[r.id], r))]

    def run(self, run_one: Callable, progress: Optional[bool] = None) -> dict:
        """Run the runs with ``run_one`` (a RunSpec -> row) and write their rows; a summary dict."""
        todo = self.todo()
        summary = {"runs": len(self.runs), "skipped": len(self.runs) - len(todo), "done": 0, "failed": 0,
                   "lost": 0, "lost_error": None, "executor": self.executor.name}
        self.rows_written = 0
        if not todo:
            if not self.fresh:
                self.folder.compact()
            return summary
        from tqdm import tqdm

        show = sys.stderr.isatty() if progress is None else progress
        bar = tqdm(total=len(todo), disable=not show, unit="run", dynamic_ncols=True)
        writer = self.folder.writer(self.fresh)
        try:
            futures = {self.executor.submit(run_one, run): run for run in todo}
            for future in self.executor.completed(list(futures)):
                try:
                    made = future.result()
                except Exception as error:  # noqa: BLE001 - the worker was lost: no row, --resume repeats it
                    summary["lost"] += 1
                    summary["lost_error"] = summary["lost_error"] or f"{type(error).__name__}: {error}".splitlines()[0]
                    continue
                row = made["result"]
                timing = {**row.pop("timings_s", {}), "worker": f"{made['host']}:{made['pid']}"}
                writer.write(row, timing)
                summary["done"] += 1
                summary["failed"] += row.get("error") is not None
                bar.update(1)
                bar.set_postfix(failed=summary["failed"])
        finally:
            bar.close()
            writer.close()
            self.rows_written = writer.written
        if not self.fresh:
            self.folder.compact()
        return summary

    @property
    def folder_as_it_was(self) -> bool:
        """Whether a fresh run wrote no row, so that the folder is still the previous run's (its
        report and media too, which are then left as they are)."""
        return self.fresh and getattr(self, "rows_written", 0) == 0

    def media(self, capture: Callable, count: Optional[int] = None) -> dict:
        """The worst runs' media, made on the executor's workers (:mod:`drakegrasp.suites.media`)."""
        from drakegrasp.suites.media import make_media

        return make_media(self.spec, self.folder, capture, count, executor=self.executor)

    def report(self, media: bool = True) -> dict:
        """``report.json`` and ``report.html`` of the folder's rows (:mod:`drakegrasp.suites.report`)."""
        from drakegrasp.suites.report import build_report

        return build_report(self.spec, self.folder, media=media)


def run_suite(spec, out: str, run_one: Callable, runs: Optional[Iterable] = None, mode: str = "fresh",
              overwrite: bool = False, workers: Optional[int] = None, scheduler: Optional[str] = None,
              dask_local: bool = False, progress: Optional[bool] = None) -> dict:
    """Run a suite's runs (or ``runs`` of it) into ``out`` in ``mode``: the rows only, no media or
    report; a summary dict (:meth:`SuiteSession.run`)."""
    with SuiteSession(spec, out, runs, mode, overwrite, workers, scheduler, dask_local) as session:
        return session.run(run_one, progress)
