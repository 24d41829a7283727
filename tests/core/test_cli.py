"""The command line: JSON schema, summary, plot, exit status 2 with one line for bad input."""

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from drakegrasp.cli import main
from drakegrasp.catalog import get_example
from drakegrasp.vision.render import render_shape


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_plan_example_json_has_the_documented_fields(capsys):
    code, out, err = run(capsys, "plan", "--example", "square-1", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)  # exactly one JSON object
    for key in ("n_potential", "n_immobilizing", "rejected", "params", "timings_s", "frame", "best", "robust_choice"):
        assert key in d
    assert set(d["rejected"]) == {"step1", "step2", "step3", "step4", "stiffness", "finger_gap", "segment_end"}
    assert 0.9 <= d["best"]["robustness"] <= 1 and d["robust_choice"]["threshold"] == 0.9
    assert d["frame"] == "P" and d["n_potential"] == 20215
    best = d["best"]
    assert best["type"] in ("outside-in", "inside-out") and len(best["fingers"]) == 3
    for key in ("lambda_mean", "area", "quality"):
        assert isinstance(best[key], float)
    f = best["fingers"][0]
    assert len(f["contact"]) == 2 and len(f["grasp_point"]) == 2
    assert f["segment"]["kind"] in ("concave", "non-concave") and f["segment"]["edge"] in ("outside", "hole")
    assert d["params"]["finger_radius"] == pytest.approx(1.5e-3)


def test_plan_summary_and_plot(capsys, tmp_path):
    plot = tmp_path / "p.png"
    code, out, _ = run(capsys, "plan", "--example", "plate-holes", "--plot", str(plot))
    assert code == 0 and "best:" in out and "finger 3" in out
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cv2.imread(str(plot)).shape[1] > 800
    assert [p.name for p in tmp_path.iterdir()] == ["p.png"]  # no temporary file left


def test_no_immobilizing_grasp_is_a_result(capsys):
    code, out, err = run(capsys, "plan", "--example", "square-plain", "--json")
    d = json.loads(out)
    assert code == 0 and d["best"] is None and d["n_immobilizing"] == 0
    assert "step 1" in d["message"]
    code, out, _ = run(capsys, "plan", "--example", "disc")
    assert code == 0 and "No immobilizing grasp" in out


def test_plan_an_image_file_in_camera_frame(capsys, tmp_path):
    ex = get_example("square-2")
    img = render_shape(ex.shape, ex.render_pixel_size)
    path = tmp_path / "part.png"
    cv2.imwrite(str(path), img.image)
    code, out, _ = run(capsys, "plan", str(path), "--pixel-size", str(ex.render_pixel_size), "--json")
    d = json.loads(out)
    assert code == 0 and d["frame"] == "C" and d["best"] is not None and "vision" in d["timings_s"]


def test_scale_and_flags_reach_the_planner(capsys):
    _, out, _ = run(capsys, "plan", "--example", "square-1", "--scale", "2", "--json")
    scaled = json.loads(out)
    _, out, _ = run(capsys, "plan", "--example", "square-1", "--json")
    base = json.loads(out)
    assert scaled["n_potential"] == base["n_potential"]
    assert scaled["best"]["area"] == pytest.approx(4 * base["best"]["area"])
    _, out, _ = run(capsys, "plan", "--example", "square-1", "--weights", "1", "0", "--fingers", "3",
                    "--finger-radius", "0.001", "--json")
    d = json.loads(out)
    assert d["params"]["weights"] == [1.0, 0.0] and d["params"]["finger_radius"] == 0.001


def _bad_inputs(tmp_path):
    text = tmp_path / "notes.png"
    text.write_text("not an image")
    dark = tmp_path / "dark.png"
    cv2.imwrite(str(dark), np.zeros((40, 40), np.uint8))
    tiny = tmp_path / "tiny.png"
    cv2.imwrite(str(tiny), np.full((1, 1), 255, np.uint8))
    img = str(dark)
    return [
        (["plan", str(tmp_path / "missing.png"), "--pixel-size", "1e-3"], "missing.png"),
        (["plan", str(text), "--pixel-size", "1e-3"], "notes.png"),
        (["plan", str(dark), "--pixel-size", "1e-3"], "single grey level"),
        (["plan", str(tiny), "--pixel-size", "1e-3"], "1x1"),
        (["plan", img], "--pixel-size"),
        (["plan", "--example", "square-1", "--finger-radius", "0"], "'0'"),
        (["plan", "--example", "square-1", "--spacing=-1e-3"], "'-1e-3'"),
        (["plan", "--example", "square-1", "--delta-g", "abc"], "'abc'"),
        (["plan", "--example", "square-1", "--fingers", "2"], "got 2"),
        (["plan", "--example", "square-1", "--weights", "-0.5", "1.5"], "-0.5"),
        (["plan", "--example", "square-1", "--weights", "0.5", "0.6"], "0.6"),
        (["plan", "--example", "nope"], "'nope'"),
        (["plan", "--example", "square-1", "--plot", str(tmp_path / "plot.jpg")], "plot.jpg"),
        (["plan", "--example", "square-1", "--plot", str(tmp_path / "no" / "dir.png")], "dir.png"),
        (["plan"], "IMAGE"),
        (["plan", "--example", "square-1", "--mu", "0.4"], "--mu 0.4"),
        (["plan", "--example", "square-1", "--equilibrium", "magic"], "magic"),
        (["plan", "--example", "square-1", "--ceva-margin", "0.5"], "got 0.5"),
        (["plan", "--example", "square-1", "--ceva-tangent-error", "-0.1"], "got -0.1"),
        (["plan", "--example", "square-1", "--edges-at-depth"], "--edges-at-depth"),
        (["frobnicate"], "frobnicate"),
    ]


def test_bad_input_exits_2_with_one_line_naming_the_value(capsys, tmp_path):
    for argv, needle in _bad_inputs(tmp_path):
        code, out, err = run(capsys, *argv)
        assert code == 2, argv
        assert out == "", argv
        lines = err.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], (argv, err)
    assert not (tmp_path / "plot.jpg").exists()


def test_console_script_runs_without_pydrake_and_returns_2():
    code = ("import sys; from drakegrasp.cli import main; rc = main(['plan', '--example', 'bench-1m', '--json']);"
            "assert 'pydrake' not in sys.modules, 'plan imported pydrake'; sys.exit(rc)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["n_potential"] == 1424646
    bad = subprocess.run([sys.executable, "-m", "drakegrasp.cli", "plan", "--example", "x"], capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


# --- outline drawings ------------------------------------------------------------------------


def test_an_outline_file_plans_like_its_example_with_the_real_parts_settings(capsys, tmp_path):
    from drakegrasp.geometry.outline_files import write_dxf, write_svg

    ex = get_example("part2")
    write_dxf(ex.shape, tmp_path / "part2.dxf")
    write_svg(ex.shape, tmp_path / "part2.svg", units="in")
    # a drawing does not say that it is a sheet: it is planned at the grooved tip's own radius,
    # the example (a sheet in the groove) at the groove's contact radius
    assert ex.finger_radius == pytest.approx(3.05e-3)
    _, out, _ = run(capsys, "plan", "--example", "part2", "--finger-radius", "3.3e-3", "--json")
    reference = json.loads(out)
    for name in ("part2.dxf", "part2.svg"):
        code, out, err = run(capsys, "plan", str(tmp_path / name), "--json")
        got = json.loads(out)
        assert code == 0 and err == "" and got["frame"] == "P"
        assert got["params"]["spacing"] == pytest.approx(0.8e-3)
        assert got["params"]["path_displacement"] == pytest.approx(1.6e-3)
        assert got["params"]["finger_radius"] == pytest.approx(3.3e-3)
        assert got["n_potential"] == reference["n_potential"]
        assert got["best"]["area"] == pytest.approx(reference["best"]["area"], rel=1e-9)
    code, out, _ = run(capsys, "plan", str(tmp_path / "part2.dxf"), "--spacing", "2e-3", "--finger-radius",
                       "2e-3", "--delta-g", "1e-3", "--json")
    got = json.loads(out)
    assert code == 0 and got["params"]["spacing"] == 2e-3 and got["params"]["finger_radius"] == 2e-3
    assert got["params"]["path_displacement"] == 1e-3


def test_units_override_the_drawings_own(capsys, tmp_path):
    from drakegrasp.geometry.outline_files import write_dxf

    ex = get_example("square-1")
    write_dxf(ex.shape.scaled(1 / 25.4), tmp_path / "small.dxf")  # mm drawing of a part 25.4 times smaller
    flags = ["--spacing", "1e-3", "--delta-g", "1e-3", "--finger-radius", "1.5e-3", "--json"]
    _, out, _ = run(capsys, "plan", "--example", "square-1", "--json")
    reference = json.loads(out)
    code, out, err = run(capsys, "plan", str(tmp_path / "small.dxf"), "--units", "in", *flags)
    got = json.loads(out)
    assert code == 0 and err == "" and got["n_potential"] == reference["n_potential"]
    assert got["best"]["area"] == pytest.approx(reference["best"]["area"], rel=1e-9)


def test_help_says_the_outline_defaults_and_the_limits(capsys):
    from drakegrasp.config import MAX_CANDIDATES

    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for needle in ("0.8 mm", "1.6 mm", "3.3 mm", "--units", "--max-candidates", str(MAX_CANDIDATES), "centred"):
        assert needle in text, needle


@pytest.mark.parametrize("argv, needle", [
    (["plan", "--example", "square-1", "--verify-top", "3"], "--verify-top 3 goes with --verify"),
    (["plan", "--example", "square-1", "--verify", "planar", "--verify-top", "0"], "--verify-top: must be a whole number >= 1, got '0'"),
    (["plan", "--example", "square-1", "--verify", "planar", "--verify-top", "51"], "--verify-top: must be at most 50"),
    (["plan", "--scene", "part1", "--verify", "planar"], "verify --scene"),
])
def test_verification_in_the_loop_flags_are_checked_before_any_work(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err, err


def test_the_sample_and_density_flag_types_bound_their_values():
    from drakegrasp.cli.common import MAX_DENSITY, MAX_SAMPLE, MIN_DENSITY, Parser, UsageError, density, sample_size

    parser = Parser(prog="verify")
    parser.add_argument("--sample", type=sample_size)
    parser.add_argument("--density", type=density)
    assert parser.parse_args(["--sample", str(MAX_SAMPLE), "--density", "2.7e3"]) == \
        type(parser.parse_args([]))(sample=MAX_SAMPLE, density=2700.0)
    assert parser.parse_args(["--density", str(MIN_DENSITY)]).density == MIN_DENSITY
    for argv, needle in ((["--sample", "1000000000"], "1000000000"), (["--sample", "0"], "'0'"),
                         (["--sample", "-4"], "'-4'"), (["--sample", "9" * 5000], "at most 30 digits"),
                         (["--density", "1e300"], "1e300"), (["--density", "-2.7e3"], "-2.7e3"),
                         (["--density", str(MAX_DENSITY * 1.01)], "kg/m^3"), (["--density", "nan"], "nan")):
        with pytest.raises(UsageError) as caught:
            parser.parse_args(argv)
        assert needle in str(caught.value) and "\n" not in str(caught.value), (argv, caught.value)
