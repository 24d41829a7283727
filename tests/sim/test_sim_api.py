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
