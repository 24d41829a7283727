"""Running a suite: local worker processes or a Dask cluster, rows written as runs finish, resumable.

``results.jsonl`` gets one line per run as it finishes (a failed run is a row with its error);
the runs' timings go to ``timings.jsonl`` beside it, so that the rows themselves are the same
whoever ran them and in whatever order. ``resume`` skips the runs already in ``results.jsonl``.
The run function is passed in (the CLI passes :func:`drakegrasp.sim.suite_run.run_one`), so this
module needs no Drake. A progress bar (tqdm) shows runs done, failed, the rate and the time
left on a terminal, and nothing otherwise.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path
from typing import Callable, Iterable, Optional

from drakegrasp.errors import InvalidParameterError

RESULTS = "results.jsonl"
TIMINGS = "timings.jsonl"
#: Folder of the worst runs' media (:func:`drakegrasp.suites.report.make_media`) and the manifest
#: in each run's folder; a suite run afresh (not resumed) removes them with the rows.
MEDIA = "media"
MANIFEST = "media.json"


def done_ids(out_dir: Path) -> set[str]:
    """Ids of the runs already in ``out_dir/results.jsonl`` (a torn last line is ignored)."""
    path = out_dir / RESULTS
    ids = set()
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                ids.add(json.loads(line)["id"])
            except (json.JSONDecodeError, KeyError, TypeError):
                continue
    return ids


def read_rows(out_dir: Path) -> list[dict]:
    """Every complete row of ``out_dir/results.jsonl``, in the order written."""
    rows = []
    path = Path(out_dir) / RESULTS
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


def _executor(workers: int, scheduler: Optional[str], dask_local: bool):
    """(submit, as_completed, close) over a local process pool or a Dask client."""
    if scheduler is not None or dask_local:
        try:
            from distributed import Client, LocalCluster, as_completed
        except ImportError:
            raise InvalidParameterError("Dask is not installed: pip install 'dask[distributed]'") from None
        if dask_local:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as error:
                raise InvalidParameterError(f"no Dask scheduler answers at {scheduler!r}: {error}") from None
            cluster = None

        def close():
            client.close()
            if cluster is not None:
                cluster.close()

        return (lambda fn, arg: client.submit(fn, arg, pure=False)), (lambda fs: as_completed(fs)), \
            (lambda f: f.result()), close
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    return pool.submit, as_completed, (lambda f: f.result()), (lambda: pool.shutdown(wait=True))


def run_suite(runs: Iterable, out_dir: str, run_one: Callable, workers: Optional[int] = None,
              scheduler: Optional[str] = None, dask_local: bool = False, resume: bool = False,
              progress: Optional[bool] = None) -> dict:
    """Run ``runs`` (RunSpecs) with ``run_one``; append their rows to ``out_dir``; a summary dict.

    ``workers``: local processes (default: the number of cores), or Dask workers with
    ``dask_local``; ``scheduler``: the address of a running Dask scheduler (``tcp://...``).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InvalidParameterError(f"--out {str(out_dir)!r} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise InvalidParameterError(f"--workers must be >= 1, got {workers}")
    runs = list(runs)
    skip = done_ids(out) if resume else set()
    if not resume and (out / RESULTS).exists():
        (out / RESULTS).unlink()
        (out / TIMINGS).unlink(missing_ok=True)
        if (out / MEDIA).is_dir():
            for folder in (out / MEDIA).iterdir():
                if (folder / MANIFEST).is_file():
                    shutil.rmtree(folder)
    todo = [r for r in runs if r.id not in skip]
    summary = {"runs": len(runs), "skipped": len(runs) - len(todo), "done": 0, "failed": 0}
    if not todo:
        return summary
    show = sys.stderr.isatty() if progress is None else progress
    from tqdm import tqdm

    bar = tqdm(total=len(todo), disable=not show, unit="run", dynamic_ncols=True)
    submit, completed, result_of, close = _executor(workers, scheduler, dask_local)
    try:
        futures = [submit(run_one, run) for run in todo]
        with open(out / RESULTS, "a") as results, open(out / TIMINGS, "a") as timings:
            for future in completed(futures):
                row = result_of(future)
                timing = row.pop("timings_s", {})
                results.write(json.dumps(row, sort_keys=True) + "\n")
                results.flush()
                timings.write(json.dumps({"id": row["id"], **timing}) + "\n")
                timings.flush()
                summary["done"] += 1
                summary["failed"] += row.get("error") is not None
                bar.update(1)
                bar.set_postfix(failed=summary["failed"])
    finally:
        bar.close()
        close()
    return summary
