"""Stand-ins for a suite's Drake runs, shared by the suite tests (core: no Drake).

``fake_run`` makes a row as :func:`drakegrasp.sim.suite_run.run_one` does (the spec's fields, a
plan, a verdict drawn from the seed), ``fake_capture`` its media; both are module functions, so
that spawned pool workers can import them. ``InlineExecutor`` runs them in the calling process
(the suite's logic without the cost of starting workers). Run as a script, this module is the
``drakegrasp`` command with the stand-ins (``slow`` as its first argument: each run takes
``SLOW_SECONDS``), for tests that need a real process to kill.
"""

from __future__ import annotations

import hashlib
import os
import sys
import time
from concurrent.futures import Future
from pathlib import Path

from drakegrasp.suites.executors import Executor, on_worker

#: How long a run of the slow stand-in takes (s): far longer than any test waits.
SLOW_SECONDS = 120.0


def fake_row(spec) -> dict:
    held = spec.seed % 3 != 0
    return {**spec.to_dict(), "error": None, "planner_on_true_outline": "immobilizing",
            "plan": {"best": {"quality": round((spec.seed % 1000) / 1000, 6)}, "message": "fake"},
            "simulation": {"verdict": "immobilized" if held else "mobile", "escaped_during": None,
                           "disturbances": [{"peak_displacement": (spec.seed % 97) * 1e-6}],
                           "settle": {"displacement": 0.0}}}


def fake_run(spec) -> dict:
    return {**fake_row(spec), "timings_s": {"run": 0.001}}


def slow_run(spec) -> dict:
    time.sleep(SLOW_SECONDS)
    return fake_run(spec)


def fake_capture(spec) -> dict:
    return {"row": fake_row(spec), "seconds": 0.01,
            "files": {"input.png": b"\x89PNG-fake", "plan.png": b"\x89PNG-fake-plan",
                      "recording.html": f"<html><body>recording of {spec.id}</body></html>"}}


class InlineExecutor(Executor):
    """Runs each task at once, in this process."""

    name = "this process"

    def submit(self, fn, arg):
        future = Future()
        try:
            future.set_result(on_worker(fn, arg))
        except Exception as error:  # noqa: BLE001 - as a worker's would, the future holds it
            future.set_exception(error)
        return future

    def completed(self, futures):
        return iter(list(futures))

    def close(self, abandon: bool = False) -> None:
        pass


class LosingExecutor(InlineExecutor):
    """Every task's worker is lost (its future fails)."""

    def submit(self, fn, arg):
        future = Future()
        future.set_exception(RuntimeError("worker lost"))
        return future


def use_stand_ins(monkeypatch, executor=InlineExecutor, run=fake_run) -> None:
    """Make ``drakegrasp suite`` run the stand-ins, on ``executor`` (a class) instead of a local
    pool or cluster (a ``--scheduler`` is checked and used as given)."""
    from drakegrasp.suites.executors import make_executor

    monkeypatch.setattr("drakegrasp.cli.suite.run_functions", lambda: (run, fake_capture))
    if executor is not None:
        monkeypatch.setattr("drakegrasp.suites.runner.make_executor",
                            lambda workers, scheduler, dask_local: make_executor(workers, scheduler, dask_local)
                            if scheduler is not None else executor())


def folder_state(root: Path) -> dict:
    """Every path under ``root`` (links not followed) with a digest of what it is: a file's bytes,
    a link's target, a folder."""
    state = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            path = Path(dirpath) / name
            rel = str(path.relative_to(root))
            if path.is_symlink():
                state[rel] = "link:" + os.readlink(path)
            elif path.is_dir():
                state[rel] = "folder"
            elif path.is_file():
                state[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
            else:
                state[rel] = "special"
    return state


def _main(argv: list[str]) -> int:
    from drakegrasp.cli import main
    import drakegrasp.cli.suite as suite

    run = slow_run if argv[:1] == ["slow"] else fake_run
    argv = argv[1:] if argv[:1] == ["slow"] else argv
    suite.run_functions = lambda: (run, fake_capture)
    return main(argv)


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    sys.exit(_main(sys.argv[1:]))
