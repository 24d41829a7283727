"""The bench command runs the planners side by side and reports identical results, with the
planner's own counts (no timing asserted)."""

import json

from drakegrasp.catalog import get_example
from drakegrasp.cli import main
from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import edge_model_from_shape
from drakegrasp.planning import plan


def test_quick_bench_reports_every_case_identical(capsys, tmp_path):
    plot = tmp_path / "bench.png"
    code = main(["bench", "--quick", "--json", "--repeats", "1", "--plot", str(plot)])
    report = json.loads(capsys.readouterr().out)
    assert code == 0
    names = [c["name"] for c in report["cases"]]
    assert "square-1" in names and "bench-1m" not in names  # --quick leaves out the 35 s reference run
    for case in report["cases"]:
        assert case["identical"] is True
        ex = get_example(case["name"])
        plain = plan(edge_model_from_shape(ex.shape, ex.spacing),
                     PlannerParams(finger_radius=ex.finger_radius, path_displacement=ex.path_displacement,
                                   n_fingers=ex.n_fingers))
        assert (case["n_potential"], case["n_immobilizing"]) == (plain.n_potential, plain.n_immobilizing)
        assert case["fast_s"] > 0 and case["reference_s"] > 0 and case["ratio"] > 0
        assert case["fast_numpy_s"] > 0 and case["ratio_fast_numpy"] > 0
    assert isinstance(report["compiled_kernel"], bool)
    sweep = report["sweep"]
    assert [p["n_potential"] for p in sweep] == sorted(p["n_potential"] for p in sweep)
    assert all(p["identical"] for p in sweep)
    assert plot.read_bytes()[:4] == b"\x89PNG"
