"""The worst runs' media: each repeated alone, from its seed, with media on, on the suite's workers.

After the runs, the worst runs (:func:`~drakegrasp.suites.report.worst_runs`) are repeated with
``capture`` (the CLI passes :func:`drakegrasp.sim.suite_run.capture_media`: the image the
planner got, the plan plot's data and a Meshcat recording of the check) on the same executor as
the runs (a local pool or Dask's workers), concurrently, and each plot is drawn there from its
run's data (:func:`draw_plots`: the Drake layer draws no figure); this process only writes the files they
return into ``DIR/media/RUN_ID/`` (:class:`~drakegrasp.suites.folder.SuiteFolder`), with a
``media.json`` that names the row they were made for (a digest of it), where they were made and
whether the repeat gave the same row. A resumed suite whose worst runs already have their media
for the same rows does no work; media of runs no longer among the worst are removed (only what
the suite made); a run whose media folder is not the suite's (the user's own) gets none.
"""

from __future__ import annotations

import io
import time
from typing import Callable, Optional

from drakegrasp.suites.executors import on_worker
from drakegrasp.suites.folder import MEDIA_MANIFEST, SuiteFolder, claimed
from drakegrasp.suites.report import row_digest, suite_rows, worst_runs

#: Resolution (dots per inch) of the plots drawn for the media (the plan plot, an outline drawing).
PLOT_DPI = 80


def _png(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=PLOT_DPI)
    return buffer.getvalue()


def draw_plots(got: dict) -> dict:
    """``got`` (what a capture returned) with its ``plots`` drawn into its files: each
    ``{name: {"kind": "plan", "model", "result", "title"}}`` becomes the PNG ``name`` of
    :func:`drakegrasp.viz.plot.plan_figure`, each ``{"kind": "outline", "model", "title"}`` that of
    :func:`drakegrasp.viz.plot.outline_figure`; the drawing's time is added to ``seconds``."""
    plots = got.get("plots") or {}
    if not plots:
        return got
    from drakegrasp.viz.plot import outline_figure, plan_figure

    t = time.perf_counter()
    files = dict(got["files"])
    for name, data in plots.items():
        title = data.get("title", "")
        if data.get("kind") == "plan":
            figure = plan_figure(data["model"], data["result"], title=title)
        elif data.get("kind") == "outline":
            figure = outline_figure(data["model"], title=title)
        else:
            raise ValueError(f"plot {name!r}: unknown kind {data.get('kind')!r}")
        files[name] = _png(figure)
    out = {key: value for key, value in got.items() if key != "plots"}
    out.update(files=files, seconds=got["seconds"] + time.perf_counter() - t)
    return out


class _Drawn:
    """``capture`` followed by :func:`draw_plots`, as one picklable callable for a worker."""

    def __init__(self, capture: Callable):
        self.capture = capture

    def __call__(self, spec) -> dict:
        return draw_plots(self.capture(spec))


def make_media(spec, folder, capture: Callable, count: Optional[int] = None, executor=None) -> dict:
    """Media of the ``count`` (default: the suite's ``media``) worst runs (module docstring) in
    ``folder`` (a :class:`SuiteFolder`, or the path of the suite's folder). ``capture``: a
    RunSpec -> ``{"row", "files", "seconds"}`` and optionally ``"plots"`` (:func:`draw_plots`); ``executor``: where it runs (default: here, one
    after the other). Returns ``{"captured", "kept", "blocked", "lost", "seconds", "made_on"}``
    (``made_on``: the hosts and processes that made them)."""
    with claimed(spec, folder) as folder:
        return _make_media(spec, folder, capture, count, executor)


def _make_media(spec, folder: SuiteFolder, capture: Callable, count: Optional[int], executor) -> dict:
    count = spec.media if count is None else count
    by_id = {r.id: r for r in spec.runs}
    chosen = worst_runs(suite_rows(spec, folder), count)
    summary = {"captured": 0, "kept": 0, "blocked": 0, "lost": 0, "seconds": 0.0, "made_on": []}
    t = time.perf_counter()
    keep = {r["id"] for r in chosen}
    for run_id in folder.media_ids():
        if run_id not in keep:
            folder.remove_media(run_id)
    todo = []
    for row in chosen:
        digest = row_digest(row)
        manifest = folder.media_manifest(row["id"])
        if manifest is not None and manifest.get("row_digest") == digest:
            summary["kept"] += 1
        elif not folder.media_free(row["id"]):
            summary["blocked"] += 1
        else:
            todo.append((row, digest))
    capture = _Drawn(capture)
    if executor is None:
        done = ((row, digest, on_worker(capture, by_id[row["id"]])) for row, digest in todo)
    else:
        futures = {executor.submit(capture, by_id[row["id"]]): (row, digest) for row, digest in todo}
        done = _results(executor, futures, summary)
    for row, digest, made in done:
        got = made["result"]
        target = folder.media_dir(row["id"])
        if target is None:
            summary["blocked"] += 1
            continue
        files = dict(got["files"])
        files[MEDIA_MANIFEST] = _manifest_text(row, digest, got, made)
        folder.write_media(row["id"], target, files)
        summary["captured"] += 1
        summary["made_on"].append({"id": row["id"], "host": made["host"], "pid": made["pid"]})
    summary["seconds"] = time.perf_counter() - t
    return summary


def _results(executor, futures: dict, summary: dict):
    for future in executor.completed(list(futures)):
        row, digest = futures[future]
        try:
            made = future.result()
        except Exception:  # noqa: BLE001 - the worker was lost: no media for this run
            summary["lost"] += 1
            continue
        yield row, digest, made


def _manifest_text(row: dict, digest: str, got: dict, made: dict) -> str:
    import json

    return json.dumps({"id": row["id"], "row_digest": digest, "files": sorted(got["files"]),
                       "seconds": got["seconds"], "reproduced": got["row"] == row, "error": got["row"].get("error"),
                       "made_on": {"host": made["host"], "pid": made["pid"]}}, indent=1)
