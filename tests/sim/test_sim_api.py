"""A suite run from Python through the name drakegrasp exports, as the command runs it."""

import json

import pytest

import drakegrasp

pytestmark = pytest.mark.sim


def test_run_suite_from_python_writes_the_folder_the_command_writes(tmp_path):
    suite = tmp_path / "two.yaml"
    suite.write_text("name: two\nseed: 3\nverification: planar\nmedia: 0\n"
                     "cases:\n  - example: square-2\n  - example: triangle\n")
    report = drakegrasp.run_suite(suite, tmp_path / "out", workers=1, media=False)
    rows = [json.loads(line) for line in (tmp_path / "out" / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 2 and report["counts"]["held"] + report["counts"]["escaped"] == 2
    assert json.loads((tmp_path / "out" / "report.json").read_text())["counts"] == report["counts"]
    held = sum(r["simulation"]["verdict"] == "immobilized" for r in rows)
    assert report["counts"]["held"] == held


def test_execute_refuses_a_bad_verify_top_before_it_builds_the_cell(monkeypatch):
    import drakegrasp
    from drakegrasp.errors import InvalidParameterError

    def no_cell(*args, **kwargs):
        raise AssertionError("the cell was built for a refused verify_top")

    monkeypatch.setattr("drakegrasp.sim.execute.execute", no_cell)
    for top in (0, 51, True, 2.0):
        with pytest.raises(InvalidParameterError, match="--verify-top must be a whole number from 1 to 50"):
            drakegrasp.execute("part1", verify_top=top)
    with pytest.raises(InvalidParameterError, match="without rank"):
        drakegrasp.execute("part1", rank=2, verify_top=3)
