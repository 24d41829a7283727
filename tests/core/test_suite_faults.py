"""A suite's folder loses nothing: faults, hostile inputs and bounded work, class by class.

Each bad input is refused as every command refuses one (exit status 2, one line on stderr naming
the value, nothing on stdout, no traceback, within ``CASE_SECONDS``) and leaves every file of the
folder as it was (:func:`suite_support.folder_state`, links not followed). The runs are the
stand-ins of tests/suite_support.py (no Drake), in this process unless a test needs the pool.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from drakegrasp.cli import main
from drakegrasp.suites.folder import LOCK, MANIFEST, MEDIA, RESULTS, TIMINGS, SuiteFolder, identity
from drakegrasp.suites.spec import MAX_RUNS, load_suite
from suite_support import InlineExecutor, LosingExecutor, fake_row, folder_state, use_stand_ins

#: Longest a refused suite may take (s).
CASE_SECONDS = 10.0
#: Longest the pool's workers may outlive a killed main process (s).
WORKER_END_SECONDS = 10.0

SUITE = """
name: small
seed: 5
media: 2
cases:
  - example: square-1
  - shapes: {generator: random-notched, count: 3}
"""


def run(capsys, argv):
    t = time.perf_counter()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err, time.perf_counter() - t


def assert_refused(capsys, argv, needle):
    code, out, err, seconds = run(capsys, argv)
    lines = err.strip().splitlines()
    assert code == 2 and out == "", (argv, code, out, err)
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err, (argv, needle, err)
    assert seconds < CASE_SECONDS, (argv, seconds)
    return lines[0]


@pytest.fixture
def suite(tmp_path, monkeypatch):
    use_stand_ins(monkeypatch)
    path = tmp_path / "small.yaml"
    path.write_text(SUITE)
    return path


@pytest.fixture
def finished(capsys, suite, tmp_path):
    """A finished suite's folder (rows, timings, report, media, manifest)."""
    out = tmp_path / "out"
    code, said, err, _ = run(capsys, ["suite", suite, "--out", out, "--no-progress"])
    assert code == 0 and err == "" and "4 runs done" in said, (said, err)
    return out


def rows_of(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / RESULTS).read_text().splitlines()]


# --- a finished suite's folder, before anything can fail -----------------------------------------


class Silent(threading.Thread):
    """A TCP server that accepts and then says nothing (or ``greeting``): not a Dask scheduler."""

    def __init__(self, greeting: bytes = b""):
        super().__init__(daemon=True)
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port, self.greeting, self.conns = self.server.getsockname()[1], greeting, []

    def run(self):
        while True:
            try:
                conn, _ = self.server.accept()
            except OSError:
                return
            self.conns.append(conn)
            if self.greeting:
                conn.sendall(self.greeting)

    def close(self):
        self.server.close()
        for conn in self.conns:
            conn.close()


@pytest.mark.parametrize("address, needle", [
    ("tcp://127.0.0.1:1", "no Dask scheduler answers"),
    ("not a url", "not a scheduler address"),
    ("http://127.0.0.1:8786", "not a scheduler address"),
    ("tcp://127.0.0.1:99999", "not a scheduler address"),
    ("tcp://:8786", "not a scheduler address"),
    ("silent", "did not answer as a Dask scheduler"),
    ("http-server", "does not speak Dask's protocol"),
])
def test_a_bad_scheduler_is_refused_before_the_rows_are_touched(capsys, suite, finished, address, needle):
    before = folder_state(finished)
    server = None
    if address in ("silent", "http-server"):
        server = Silent(b"HTTP/1.0 200 OK\r\n\r\nhello\n" if address == "http-server" else b"")
        server.start()
        address = f"tcp://127.0.0.1:{server.port}"
    try:
        assert_refused(capsys, ["suite", suite, "--out", finished, "--scheduler", address], address)
    finally:
        if server is not None:
            server.close()
    assert folder_state(finished) == before


def test_the_old_rows_stay_until_the_new_run_has_its_first_row(capsys, suite, finished, monkeypatch):
    before = folder_state(finished)
    use_stand_ins(monkeypatch, executor=LosingExecutor)  # every worker lost: not one new row
    code, out, err, _ = run(capsys, ["suite", suite, "--out", finished, "--no-progress"])
    assert code == 1 and "all 4 runs were lost" in err and len(err.strip().splitlines()) == 1 and out == ""
    after = folder_state(finished)
    assert len([name for name in before if name.startswith(f"{MEDIA}/") and name.endswith("plan.png")]) == 2
    assert after == {**before, LOCK: after[LOCK]}  # rows, timings, media, report: all as they were


def test_a_folder_that_fails_under_the_suite_is_one_line(capsys, suite, finished, monkeypatch):
    import errno

    def full(self, row, timing):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(finished / RESULTS))

    monkeypatch.setattr("drakegrasp.suites.folder.RowWriter.write", full)
    before = folder_state(finished)
    line = assert_refused(capsys, ["suite", suite, "--out", finished, "--no-progress"], os.strerror(errno.ENOSPC))
    assert RESULTS in line
    assert folder_state(finished) == {**before, LOCK: folder_state(finished)[LOCK]}


def test_a_fresh_run_replaces_the_rows_once_it_has_one(capsys, suite, finished):
    first = rows_of(finished)
    suite.write_text(SUITE.replace("seed: 5", "seed: 6"))  # the same suite, edited: its own folder
    code, out, err, _ = run(capsys, ["suite", suite, "--out", finished, "--no-progress"])
    assert code == 0 and err == ""
    second = rows_of(finished)
    assert len(second) == 4 and {r["id"] for r in second} == {r["id"] for r in first}
    assert [r["seed"] for r in second] != [r["seed"] for r in first]
    report = json.loads((finished / "report.json").read_text())
    assert report["seed"] == 6 and report["counts"]["runs"] == 4


# --- folders that hold what the suite did not write ----------------------------------------------


def test_another_suites_folder_is_refused_unless_overwrite(capsys, suite, finished, tmp_path):
    other = tmp_path / "other.yaml"
    other.write_text(SUITE.replace("name: small", "name: other"))
    before = folder_state(finished)
    for extra in ([], ["--resume"], ["--only", "000-0000"]):
        assert_refused(capsys, ["suite", other, "--out", finished, *extra], "this suite did not write")
    assert folder_state(finished) == before
    code, _, err, _ = run(capsys, ["suite", other, "--out", finished, "--overwrite", "--no-progress"])
    assert code == 0 and err == ""
    report = json.loads((finished / "report.json").read_text())
    assert report["name"] == "other" and json.loads((finished / MANIFEST).read_text())["suite"]["name"] == "other"


def test_files_of_the_outputs_names_that_no_suite_wrote_are_the_users(capsys, suite, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.html").write_text("my own page")
    (out / "notes.txt").write_text("keep me")
    before = folder_state(out)
    line = assert_refused(capsys, ["suite", suite, "--out", out], "report.html")
    assert "--overwrite" in line and folder_state(out) == before
    assert run(capsys, ["suite", suite, "--out", out, "--overwrite", "--no-progress"])[0] == 0
    assert (out / "notes.txt").read_text() == "keep me" and "my own page" not in (out / "report.html").read_text()


@pytest.mark.parametrize("name", ["results.jsonl", "report.json", "report.html", "timings.jsonl"])
def test_a_suite_file_that_the_suite_would_write_is_refused_even_with_overwrite(capsys, suite, tmp_path, name):
    out = tmp_path / "own"
    out.mkdir()
    path = out / name
    path.write_text(SUITE)
    for extra in ([], ["--overwrite"]):
        assert_refused(capsys, ["suite", path, "--out", out, *extra], name)
    assert path.read_text() == SUITE and sorted(os.listdir(out)) == [name]


def test_only_what_the_suite_made_is_ever_removed(capsys, suite, finished, tmp_path):
    mine = finished / MEDIA / "mine"
    mine.mkdir()
    (mine / "media.json").write_text("{}")  # the user's folder, with a file of the media's name
    (mine / "photo.jpg").write_bytes(b"jpeg")
    worst = sorted(p.name for p in (finished / MEDIA).iterdir() if p.name != "mine")
    (finished / MEDIA / worst[0] / "notes.txt").write_text("the user's, in a media folder")
    suite.write_text(SUITE.replace("media: 2", "media: 0"))  # no media any more: the suite's go
    assert run(capsys, ["suite", suite, "--out", finished, "--no-progress"])[0] == 0
    assert sorted(p.name for p in (finished / MEDIA).iterdir()) == [worst[0], "mine"]
    assert os.listdir(finished / MEDIA / worst[0]) == ["notes.txt"]
    assert sorted(os.listdir(mine)) == ["media.json", "photo.jpg"]


@pytest.mark.parametrize("name", [MEDIA, RESULTS, TIMINGS, "report.json", MANIFEST, LOCK])
def test_an_output_that_is_a_link_is_refused_and_its_target_untouched(capsys, suite, finished, tmp_path, name):
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "a.txt").write_text("precious")
    target = victim if name == MEDIA else victim / "a.txt"
    if os.path.isdir(finished / name):
        os.rename(finished / name, tmp_path / "media-was")
    elif os.path.lexists(finished / name):
        os.unlink(finished / name)
    os.symlink(target, finished / name)
    before, outside = folder_state(finished), folder_state(victim)
    for extra in ([], ["--resume"], ["--overwrite"]):
        assert_refused(capsys, ["suite", suite, "--out", finished, *extra], "symbolic link")
    assert folder_state(finished) == before and folder_state(victim) == outside


def test_a_second_suite_in_the_same_folder_is_refused_while_the_first_works(capsys, suite, finished):
    spec = load_suite(str(suite))
    holder = SuiteFolder(str(finished), identity(spec))
    holder.claim("resume", overwrite=False)  # as a suite at work holds it
    try:
        before = folder_state(finished)
        for extra in ([], ["--resume"], ["--overwrite"]):
            line = assert_refused(capsys, ["suite", suite, "--out", finished, *extra], "another suite")
            assert f"process {os.getpid()}" in line
        assert folder_state(finished) == before
    finally:
        holder.release()
    assert run(capsys, ["suite", suite, "--out", finished, "--resume", "--no-progress"])[0] == 0


@pytest.mark.parametrize("out, needle", [
    ("", "names no folder"),
    ("   ", "names no folder"),
    ("/proc", "cannot write"),
    ("/proc/drakegrasp/out", "cannot write"),
    ("FILE", "a file, not a folder"),
    ("FILE/sub", "a file, not a folder"),
])
def test_an_output_folder_that_cannot_be_is_refused(capsys, suite, tmp_path, out, needle):
    (tmp_path / "a-file").write_text("in the way")
    out = out.replace("FILE", str(tmp_path / "a-file"))
    before = folder_state(tmp_path)
    assert_refused(capsys, ["suite", suite, "--out", out], needle)
    assert folder_state(tmp_path) == before


# --- resume, --only ------------------------------------------------------------------------------


def test_resume_cuts_a_torn_line_and_counts_each_run_once(capsys, suite, finished):
    data = (finished / RESULTS).read_bytes()
    lines = data.splitlines(keepends=True)
    (finished / RESULTS).write_bytes(b"".join(lines[:2]) + lines[2][:40])  # the third row torn by a crash
    code, out, err, _ = run(capsys, ["suite", suite, "--out", finished, "--resume", "--no-progress"])
    assert code == 0 and "2 runs done, 2 already there" in out
    rows = rows_of(finished)  # every line a whole row: none was appended onto the fragment
    assert sorted(r["id"] for r in rows) == ["000-0000", "001-0000", "001-0001", "001-0002"]
    report = json.loads((finished / "report.json").read_text())
    assert report["counts"]["runs"] == 4
    (finished / RESULTS).write_bytes((finished / RESULTS).read_bytes() + lines[0] + lines[0])  # a row twice more
    code, out, err, _ = run(capsys, ["suite", suite, "--out", finished, "--resume", "--no-progress"])
    assert code == 0 and "0 runs done, 4 already there" in out
    assert len(rows_of(finished)) == 4 and json.loads((finished / "report.json").read_text())["counts"]["runs"] == 4


def test_resume_repeats_the_runs_whose_settings_changed(capsys, suite, finished):
    suite.write_text(SUITE.replace("- example: square-1", "- example: square-1\n    settings: {spacing: 1.1e-3}"))
    code, out, err, _ = run(capsys, ["suite", suite, "--out", finished, "--resume", "--no-progress"])
    assert code == 0 and "1 runs done, 3 already there" in out
    assert {r["id"]: r["settings"] for r in rows_of(finished)}["000-0000"] == {"spacing": 1.1e-3}


def test_only_repeats_a_run_that_has_its_row(capsys, suite, finished, monkeypatch):
    before = {r["id"]: r for r in rows_of(finished)}
    calls = []

    def counted(spec):
        calls.append(spec.id)
        return {**fake_row(spec), "plan": {"best": None, "message": "repeated"}, "timings_s": {"run": 0.0}}

    use_stand_ins(monkeypatch, run=counted)
    code, out, err, _ = run(capsys, ["suite", suite, "--out", finished, "--only", "001-0001", "--no-progress"])
    assert code == 0 and calls == ["001-0001"]
    after = {r["id"]: r for r in rows_of(finished)}
    assert len(after) == 4 and after["001-0001"]["plan"]["message"] == "repeated"
    assert all(after[k] == before[k] for k in before if k != "001-0001")


# --- bounded work, values ------------------------------------------------------------------------


@pytest.mark.parametrize("text, needle", [
    ("cases: [{part: part1, poses: 1000000000}]", "poses 1000000000"),
    ("cases: [{shapes: {generator: random-notched, count: 1000000000}}]", "count 1000000000"),
    (f"cases: [{{example: disc}}, {{shapes: {{generator: random-notched, count: {MAX_RUNS}}}}}]", "room for 99999"),
    ("defaults: {spacing: 1.0e-6}\ncases: [{example: square-2}]", "spacing 1e-06"),
    ("defaults: {spacing: 1.0e-7}\ncases: [{example: square-2}]", "edge points"),
    ("defaults: {spacing: 2.0e-5}\ncases: [{part: part2}]", "2e-05"),
    ("defaults: {spacing: 1.0e-6}\ncases: [{shapes: {generator: random-notched, count: 2}}]", "largest shapes"),
    ("cases: [{part: part1, camera_noise: {blur_sigma: 1.0e+300}}]", "blur_sigma"),
    ("seed: " + "7" * 5000 + "\ncases: [{example: disc}]", "5000 digits"),
    ("seed: " + "7" * 4000 + "\ncases: [{example: disc}]", "4001 digits"),
    ("seed: 9223372036854775808\ncases: [{example: disc}]", "9223372036854775808"),
    ("cases: [{example: disc, settings: {fingers: 1000000000000}}]", "fingers"),
    ("cases: [{example: disc}]\ncases: [{example: disc}]", "'cases' is given twice"),
    ("a: &a [1,1,1,1,1,1,1,1,1,1]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\nc: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\n"
     "d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\ne: [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\ncases: []", "aliases"),
    ("[" * 3000 + "]" * 3000, "nests"),
])
def test_work_and_values_are_bounded_before_anything_runs(capsys, tmp_path, monkeypatch, text, needle):
    use_stand_ins(monkeypatch)
    path = tmp_path / "s.yaml"
    path.write_text(text)
    assert_refused(capsys, ["suite", path, "--out", tmp_path / "out"], needle)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv, needle", [
    (["--workers", "10000"], "at most 64"),
    (["--workers", "0"], "--workers"),
    (["--workers", "9" * 5000], "5000 characters"),
    (["--resume", "--overwrite"], "not allowed with"),
    (["--only", "999-9999"], "'999-9999'"),
    (["--data-root", "/nowhere/at/all"], "--data-root"),
])
def test_bad_flags_are_one_line(capsys, suite, tmp_path, argv, needle):
    assert_refused(capsys, ["suite", suite, "--out", tmp_path / "out", *argv], needle)
    assert not (tmp_path / "out").exists()


# --- inputs --------------------------------------------------------------------------------------


def test_inputs_resolve_in_the_suite_folder_and_stay_in_it_unless_a_data_root_is_named(capsys, tmp_path,
                                                                                      monkeypatch):
    from drakegrasp.catalog import get_example
    from drakegrasp.geometry.outline_files import write_svg

    use_stand_ins(monkeypatch)
    data, suites = tmp_path / "data", tmp_path / "suites"
    data.mkdir()
    suites.mkdir()
    write_svg(get_example("square-1").shape, data / "square.svg")
    os.symlink(data / "square.svg", suites / "link.svg")
    os.mkfifo(suites / "pipe.svg")
    cases = {"outside": "../data/square.svg", "absolute": str(data / "square.svg"), "link": "link.svg",
             "system": "/etc/hostname"}
    for what, target in cases.items():
        (suites / f"{what}.yaml").write_text(f"cases: [{{outline: {target!r}}}]")
        assert_refused(capsys, ["suite", suites / f"{what}.yaml", "--out", tmp_path / "out"], "lies outside")
    (suites / "pipe.yaml").write_text("cases: [{outline: pipe.svg}]")
    assert_refused(capsys, ["suite", suites / "pipe.yaml", "--out", tmp_path / "out"], "not a regular file")
    (suites / "missing.yaml").write_text("cases: [{image: missing.png, pixel_size: 1.0e-4}]")
    assert_refused(capsys, ["suite", suites / "missing.yaml", "--out", tmp_path / "out"], "missing.png")
    assert not (tmp_path / "out").exists()
    for what in ("outside", "absolute", "link"):  # under the data root the user names: read
        code, out, err, _ = run(capsys, ["suite", suites / f"{what}.yaml", "--out", tmp_path / what, "--data-root",
                                         tmp_path, "--no-progress"])
        assert code == 0 and err == "", (what, err)


# --- the pool's workers --------------------------------------------------------------------------


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process table in /proc (Linux)")
def test_the_pools_workers_and_its_resource_tracker_end_when_the_main_process_is_killed(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(SUITE)
    support = Path(__file__).resolve().parents[1] / "suite_support.py"
    main_process = subprocess.Popen([sys.executable, str(support), "slow", "suite", str(suite), "--out",
                                     str(tmp_path / "out"), "--workers", "2", "--no-progress"],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        children = _pool_started(main_process.pid)
    finally:
        main_process.send_signal(signal.SIGKILL)
        main_process.wait()
    deadline = time.monotonic() + WORKER_END_SECONDS
    while time.monotonic() < deadline and any(_alive(pid) for pid in children):
        time.sleep(0.2)
    alive = [pid for pid in children if _alive(pid)]
    for pid in alive:  # the test's own leftovers, ended before failing
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"outlived the main process: {alive}"
    assert not (tmp_path / "out" / RESULTS).exists()


def _pool_started(pid: int) -> list[int]:
    """The children of ``pid`` once its pool has started (two workers and the resource tracker,
    within a minute)."""
    children = []
    deadline = time.monotonic() + 60
    while len(children) < 3 and time.monotonic() < deadline:
        time.sleep(0.2)
        children = _children(pid)
    assert len(children) >= 3, children
    return children


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process table in /proc (Linux)")
def test_an_interrupt_ends_the_workers_at_once_and_keeps_the_rows(capsys, suite, finished, tmp_path):
    before = folder_state(finished)
    support = Path(__file__).resolve().parents[1] / "suite_support.py"
    # a terminal's Ctrl-C: the command starts with SIGINT's default disposition even where this
    # test runs in the background of a shell without job control (which starts it ignored)
    main_process = subprocess.Popen([sys.executable, str(support), "slow", "suite", str(suite), "--out",
                                     str(finished), "--workers", "2", "--no-progress"], start_new_session=True,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        children = _pool_started(main_process.pid)
        time.sleep(1.0)  # the workers have taken their runs
        t = time.monotonic()
        os.killpg(main_process.pid, signal.SIGINT)  # Ctrl-C: the whole process group
        out, err = main_process.communicate(timeout=WORKER_END_SECONDS)
        seconds = time.monotonic() - t
    finally:
        if main_process.poll() is None:
            os.killpg(main_process.pid, signal.SIGKILL)
            main_process.communicate()  # reaps it and closes its pipes (no file left for a later test)
    deadline = time.monotonic() + WORKER_END_SECONDS
    while time.monotonic() < deadline and any(_alive(pid) for pid in children):
        time.sleep(0.2)
    alive = [pid for pid in children if _alive(pid)]
    for pid in alive:
        os.kill(pid, signal.SIGKILL)
    assert not alive, f"outlived the interrupt: {alive}"
    lines = err.strip().splitlines()
    assert main_process.returncode == 130 and len(lines) == 1 and "interrupted" in lines[0], (out, err)
    assert seconds < WORKER_END_SECONDS
    assert folder_state(finished) == {**before, LOCK: folder_state(finished).get(LOCK)}  # no new row came


class HalfLosingExecutor(LosingExecutor):
    """Every other task's worker is lost; the others run in this process."""

    def __init__(self):
        super().__init__()
        self.tasks = 0

    def submit(self, fn, arg):
        self.tasks += 1
        return super().submit(fn, arg) if self.tasks % 2 else InlineExecutor.submit(self, fn, arg)


def test_run_suite_from_python_raises_when_runs_are_lost_and_keeps_what_came_back(suite, finished, monkeypatch,
                                                                                  tmp_path):
    import drakegrasp
    from drakegrasp.errors import RunsLostError
    from suite_support import fake_capture, fake_run

    monkeypatch.setattr("drakegrasp.sim.suite_run.run_one", fake_run)
    monkeypatch.setattr("drakegrasp.sim.suite_run.capture_media", fake_capture)
    before = folder_state(finished)
    use_stand_ins(monkeypatch, executor=LosingExecutor)
    with pytest.raises(RunsLostError, match="4 runs were lost with their workers") as every:
        drakegrasp.run_suite(suite, finished)
    assert every.value.lost == 4 and every.value.report is None
    after = folder_state(finished)
    assert after == {**before, LOCK: after[LOCK]}

    use_stand_ins(monkeypatch, executor=HalfLosingExecutor)
    out = tmp_path / "half"
    with pytest.raises(RunsLostError, match="2 runs were lost.*resume=True") as half:
        drakegrasp.run_suite(suite, out)
    assert half.value.lost == 2 and half.value.report["counts"]["runs"] == 2
    assert json.loads((out / "report.json").read_text())["counts"] == half.value.report["counts"]
    assert len(rows_of(out)) == 2
    use_stand_ins(monkeypatch)  # every worker comes back: the resumed suite has all its rows
    assert drakegrasp.run_suite(suite, out, resume=True)["counts"]["runs"] == 4
