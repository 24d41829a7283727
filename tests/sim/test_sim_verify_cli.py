"""``drakegrasp verify``: both verdicts in JSON, hand-made contacts, sampling, one-line errors."""

from __future__ import annotations

import json

import pytest

from drakegrasp.cli import main

pytestmark = pytest.mark.sim


def run(argv: list[str]) -> int:
    return main(["verify"] + argv)


def test_verify_json_has_both_verdicts_and_timings(capsys):
    assert run(["--example", "square-1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["part"] == "square-1" and out["frame"] == "P" and out["check"] == "planar"
    (v,) = out["verdicts"]
    assert v["label"] == "best" and v["agrees"] is True
    assert v["planner"]["verdict"] == "immobilizing" and v["planner"]["type"] == "outside-in"
    sim = v["simulation"]
    assert sim["verdict"] == "immobilized" and len(sim["disturbances"]) == 10
    for key in ("settle", "residual_displacement", "stiffness", "fingers_kept_contact", "scales"):
        assert key in sim
    assert {d["name"] for d in sim["disturbances"]} >= {"force 0 deg", "force 315 deg", "torque +", "torque -"}
    assert len(v["grasp"]["contacts"]) == 3 and len(v["grasp"]["normals"]) == 3
    assert out["body"]["source"] == "catalog model" and out["body"]["density"] == 2700.0
    assert set(out["timings_s"]) >= {"edge_model", "planning", "build", "checks", "total"}
    assert len(out["timings_s"]["checks"]) == 1


def test_verify_contacts_and_sample(capsys):
    assert run(["--example", "square-plain", "--contacts", "0.005", "0", "0.015", "0", "0.010", "0.020", "--json"]) == 0
    (v,) = json.loads(capsys.readouterr().out)["verdicts"]
    assert v["planner"]["verdict"] == "not a candidate" and v["simulation"]["verdict"] == "mobile"
    assert v["agrees"] is True
    # the sliding pair is held only by the fingertips' friction, and the result says so
    assert v["with_friction"]["verdict"] == "immobilized" and v["held_by"] == "friction"
    assert run(["--example", "triangle", "--sample", "1", "--seed", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    a = out["agreement"]
    assert a["n"] == len(out["verdicts"]) >= 2
    agreeing = sum(v["agrees"] for v in out["verdicts"])  # the rate is the verdicts' own, not a bound
    assert a["rate"] == pytest.approx(agreeing / a["n"])
    assert a["immobilizing_held"] + a["rejected_escaped"] == agreeing
    for key in ("immobilizing_held", "immobilizing_escaped", "rejected_held", "rejected_escaped",
                "stiffness_rank_correlation", "disagreements", "confusion_matrix"):
        assert key in a
    assert run(["--example", "square-1", "--rank", "2"]) == 0
    text = capsys.readouterr().out
    assert "rank 2: planner immobilizing; simulation immobilized" in text
    assert run(["--example", "square-plain", "--json"]) == 0  # no immobilizing grasp is a result
    out = json.loads(capsys.readouterr().out)
    assert out["verdicts"] == [] and "No immobilizing grasp" in out["plan"]["message"]


def test_a_grasp_the_first_solver_tries_cannot_simulate_gets_a_verdict_and_status_0(capsys):
    """part1's sliding grasp diverges with both contact models at the default step; the retry at
    a smaller step runs it, and it is mobile."""
    argv = ["--example", "part1", "--contacts", "0.04", "-0.09", "0.10", "-0.09", "0.07", "0.09", "--with-friction",
            "0", "--json"]
    assert run(argv) == 0
    out = json.loads(capsys.readouterr().out)
    (v,) = out["verdicts"]
    assert v["simulation"]["verdict"] == "mobile" and v["with_friction"] is None
    assert v["simulation"]["scales"]["time_step"] < 0.5 * out["check_params"]["time_step"] * \
        v["simulation"]["scales"]["time_unit"]


def test_plan_verify_returns_the_first_grasp_that_holds(capsys):
    assert main(["plan", "--example", "square-2", "--verify", "planar", "--verify-top", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    loop = out["verification"]
    assert loop["top"] == 2 and loop["chosen"]["verdict"] == "immobilized"
    assert [c["rank"] for c in loop["passed_over"]] == list(range(1, loop["chosen"]["rank"]))
    chosen = sorted(map(tuple, loop["chosen"]["grasp"]["contacts"]))
    if loop["chosen"]["rank"] == 1:  # the planner's optimum held
        assert chosen == sorted(tuple(f["contact"]) for f in out["best"]["fingers"])


@pytest.mark.parametrize("argv, needle", [
    (["--example", "square-1", "--rank", "0"], "'0'"),
    (["--example", "square-1", "--rank", "500"], "--rank 500"),
    (["--example", "square-plain", "--rank", "1"], "--rank 1"),
    (["--example", "square-1", "--contacts", "0", "0", "0.01"], "3 numbers"),
    (["--example", "square-1", "--contacts", "0", "0", "0.01", "0"], "4"),
    (["--example", "square-1", "--check", "full"], "--check full"),
    (["--scene", "part1", "--sample", "2"], "--sample"),
    (["--scene", "part1", "--check", "full", "--contacts", "0", "0", "0.01", "0", "0", "0.01"], "--contacts"),
    (["--scene", "part1", "--pixel-size", "1e-4"], "--pixel-size"),
    (["--scene", "nope", "--check", "full"], "'nope'"),
    (["--scene", "part1", "--check", "full", "--html", "run.txt"], "run.txt"),
    (["--scene", "part1", "--html", "run.html"], "--html goes with --check full"),
    (["--example", "square-1", "--pose", "0", "0", "0"], "--pose"),
    (["--scene", "part1", "--check", "full", "--density", "900"], "--density 900"),
    (["--example", "square-1", "--seed", "3"], "--seed 3"),
    (["--example", "nope"], "'nope'"),
    (["--example", "square-1", "--density", "-1"], "'-1'"),
    (["--example", "square-1", "--grasp", "best", "--rank", "2"], "--rank"),
    (["--example", "square-1", "--sample", "1000000000"], "'1000000000'"),
    (["--example", "square-1", "--density", "1e300"], "'1e300'"),
    (["--example", "square-1", "--with-friction", "5"], "--with-friction 5"),
    (["--example", "square-1", "--with-friction", "-0.1"], "--with-friction -0.1"),
    ([], "IMAGE"),
])
def test_bad_input_is_one_line_and_status_2(capsys, argv, needle):
    assert run(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_verify_from_python_is_verify_json_of_the_command_line(capsys):
    import drakegrasp

    assert run(["--example", "square-1", "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    api = drakegrasp.verify(example="square-1").to_dict()
    for d in (cli, api):
        d.pop("timings_s")
        for v in d["verdicts"]:
            for key in ("simulation", "with_friction"):
                for clock in ("wall_time_s", "cpu_time_s"):
                    v[key].pop(clock)
    assert api == cli
