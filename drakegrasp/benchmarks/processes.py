"""Benchmark: ``drakegrasp plan`` as a whole process (a fresh interpreter each run: imports, the
stages, the output), of a palm camera image (the vision bench) and of a scene (the scene bench).

Bytecode is cached in a private folder, filled by a first run that is not timed, as an installed
package runs; the image's process is also timed in this process's environment as it is.
Nothing is printed: the reports are returned.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Optional

#: Images whose ``drakegrasp plan`` process is timed, and runs of each.
PROCESS_IMAGES = ("part1-a", "part2-a", "part3-a")
PROCESS_RUNS = 5
#: Wall-clock limit (s) of one ``drakegrasp plan IMAGE.png`` process.
PROCESS_TIMEOUT_S = 120.0
#: Wall-clock limit (s) of one ``drakegrasp plan --scene`` process (it builds a station).
SCENE_PROCESS_TIMEOUT_S = 300.0


def plan_command(meta: dict, image_path: str) -> list[str]:
    """``drakegrasp plan`` of the image ``meta`` written at ``image_path`` (JSON output), in this
    interpreter."""
    return [sys.executable, "-m", "drakegrasp.cli", "plan", image_path, *meta["plan_flags"], "--json"]


def scene_command(name: str) -> list[str]:
    """``drakegrasp plan --scene NAME`` (JSON output), in this interpreter."""
    return [sys.executable, "-m", "drakegrasp.cli", "plan", "--scene", name, "--json"]


def cached_bytecode_env(cache: str) -> dict:
    """This process's environment with bytecode written to and read from the folder ``cache``."""
    env = {**os.environ, "PYTHONPYCACHEPREFIX": cache}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def run_json(argv: list[str], env: dict, timeout_s: float) -> tuple[float, Optional[dict], str]:
    """(wall seconds, the JSON it printed or None on failure, the last line of its stderr on failure)."""
    t = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True, timeout=timeout_s, env=env, check=False)
    seconds = time.perf_counter() - t
    if done.returncode != 0:
        return seconds, None, (done.stderr.strip().splitlines() or [""])[-1]
    return seconds, json.loads(done.stdout), ""


def time_image_process(meta: dict, runs: int = PROCESS_RUNS) -> dict:
    """Median wall-clock seconds of the whole ``drakegrasp plan`` process on one image (written to
    a private folder first), with the stage timings it reports itself (its last run's).

    ``process_s``: with compiled bytecode cached, as an installed package runs;
    ``process_inherited_env_s``: with this process's environment as it is
    (``PYTHONDONTWRITEBYTECODE=1`` compiles every module of a source checkout at each start)."""
    from drakegrasp.benchmarks.images import write_image

    out = {"name": meta["name"], "runs": runs}
    with tempfile.TemporaryDirectory(prefix="drakegrasp-pyc-") as cache, \
            tempfile.TemporaryDirectory(prefix="drakegrasp-image-") as folder:
        argv = plan_command(meta, write_image(meta, folder))
        for key, env, warm_up in (("process_s", cached_bytecode_env(cache), True),
                                  ("process_inherited_env_s", dict(os.environ), False)):
            seconds, report = [], None
            for run in range(runs + warm_up):
                dt, report, error = run_json(argv, env, PROCESS_TIMEOUT_S)
                if report is None:
                    return {**out, "error": error, key: None}
                if run >= warm_up:
                    seconds.append(dt)
            out[key] = statistics.median(seconds)
            out[key.removesuffix("_s") + "_min_s"] = min(seconds)
            if key == "process_s":
                out["timings_s"] = report.get("timings_s", {})
                out["n_potential"] = report.get("n_potential")
    return out


def time_scene_process(name: str, runs: int = PROCESS_RUNS) -> dict:
    """Median wall-clock seconds of ``drakegrasp plan --scene NAME --json`` as a process (bytecode
    cached), with the stage timings of its last run."""
    seconds, report = [], {}
    with tempfile.TemporaryDirectory(prefix="drakegrasp-pyc-") as cache:
        env = cached_bytecode_env(cache)
        for run in range(runs + 1):
            dt, report, error = run_json(scene_command(name), env, SCENE_PROCESS_TIMEOUT_S)
            if report is None:
                return {"name": name, "error": error}
            if run:
                seconds.append(dt)
    return {"name": name, "runs": runs, "process_s": statistics.median(seconds), "process_min_s": min(seconds),
            "process_max_s": max(seconds), "all_s": seconds, "timings_s": report.get("timings_s", {})}
