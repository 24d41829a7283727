"""A suite on a real Dask cluster: a scheduler and two workers started with Dask's own commands
(``dask scheduler``, ``dask worker``, the README's recipe) on this machine, the suite run through
``--scheduler``: the rows are the local pool's, and the worst run's media are made on the workers
(not in this process) and embedded in report.html."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.sim

SUITE = """
name: cluster
seed: 2
verification: planar
media: 1
cases:
  - example: triangle
  - example: square-3
  - shapes: {generator: random-notched, count: 1}
"""
#: Longest the scheduler and its two workers may take to be up (s).
START_SECONDS = 60.0


def _dask(*args: str, log: Path) -> subprocess.Popen:
    command = Path(sys.executable).with_name("dask")
    with log.open("wb") as out:  # the process holds its own copy of the descriptor
        return subprocess.Popen([str(command), *args], stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, cwd=log.parent)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(scheduler address, pids of the two workers' processes)."""
    from distributed import Client

    folder = tmp_path_factory.mktemp("cluster")
    file = folder / "scheduler.json"
    processes = [_dask("scheduler", "--port", "0", "--no-dashboard", "--scheduler-file", str(file),
                       log=folder / "scheduler.log")]
    try:
        deadline = time.monotonic() + START_SECONDS
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        for i in range(2):
            processes.append(_dask("worker", address, "--nthreads", "1", "--no-dashboard", "--name", f"w{i}",
                                   log=folder / f"worker{i}.log"))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=START_SECONDS)
            pids = set(client.run(os.getpid).values())
        yield address, pids
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in reversed(processes):
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def test_a_suite_on_a_dask_cluster_gives_the_pools_rows_and_its_media_come_from_the_workers(cluster, tmp_path):
    from drakegrasp.cli import main

    address, worker_pids = cluster
    suite = tmp_path / "cluster.yaml"
    suite.write_text(SUITE)
    on_cluster, in_pool = tmp_path / "cluster", tmp_path / "pool"
    assert main(["suite", str(suite), "--out", str(on_cluster), "--scheduler", address, "--no-progress"]) == 0
    assert main(["suite", str(suite), "--out", str(in_pool), "--workers", "2", "--no-progress", "--no-media"]) == 0
    rows = lambda out: sorted((out / "results.jsonl").read_text().splitlines())  # noqa: E731
    assert rows(on_cluster) == rows(in_pool) and len(rows(on_cluster)) == 3
    ran_on = {json.loads(line)["worker"].rsplit(":", 1)[1] for line in (on_cluster / "timings.jsonl").read_text()
              .splitlines()}
    assert ran_on <= {str(pid) for pid in worker_pids}
    report = json.loads((on_cluster / "report.json").read_text())
    worst = report["worst_runs"][0]
    assert worst["media"] is not None and worst["media"]["reproduced"] is True
    manifest = json.loads((on_cluster / "media" / worst["id"] / "media.json").read_text())
    made_on = manifest["made_on"]["pid"]
    assert made_on in worker_pids and made_on != os.getpid()  # made on a worker, not in this process
    page = (on_cluster / "report.html").read_text()
    section = page[page.index(f"<section id='media-{worst['id']}'>"):]
    assert len(re.findall(r"<img class='media'[^>]*src='data:image/png;base64,", section)) == 2
    assert "srcdoc=" in section
