"""The bad-input contract where Drake loads: scenario files, model files, show and plan --scene.

Every case: exit status 2, one line on stderr (at the file descriptor: Drake's
own log lines count) naming the bad value, nothing on stdout, no traceback,
within ``CASE_SECONDS``; no output file written or overwritten. Scenario texts
are also fuzzed (hypothesis): ``load_scenario`` returns a Scenario or raises one
``DrakeGraspError`` of one line, and the CLI refuses the bad ones in one line.
"""

from __future__ import annotations

import contextlib
import io
import os
import time
from pathlib import Path

import pytest
from hypothesis import given, strategies as st

from drakegrasp.cli import main

pytestmark = pytest.mark.sim

#: Longest a bad-input case may take (s): refused before rendering, or right after a failed build.
CASE_SECONDS = 10.0

BROKEN_SDF = '<?xml version="1.0"?>\n<sdf version="1.9"><model name="x"><link name="a">\n'
MESH_SDF = ('<?xml version="1.0"?>\n<sdf version="1.9"><model name="x"><link name="a"><collision name="c">'
            '<geometry><mesh><uri>file://{}</uri></mesh></geometry></collision></link></model></sdf>\n')


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim-contract")
    (d / "broken.sdf").write_text(BROKEN_SDF)
    (d / "garbage.obj").write_text("v 1 2\nf 1 2 3\nxx\n")
    (d / "mesh.sdf").write_text(MESH_SDF.format(d / "garbage.obj"))
    (d / "missing-mesh.sdf").write_text(MESH_SDF.format(d / "missing.obj"))
    (d / "binary.yaml").write_bytes(bytes(range(128, 256)))
    (d / "a-file").write_text("in the way")
    (d / "good.yaml").write_text("part: square-1\n")
    return d


def _model(d: Path, name: str) -> str:
    return f"directives:\n- add_model:\n    name: x\n    file: file://{d / name}\n"


#: (id, scenario text, needle): one bad value per scenario file.
SCENARIOS = [
    ("not YAML", "part: [", "not valid YAML"),
    ("tab indent", "\tpart: x", "not valid YAML"),
    ("python object", "!!python/object:os.system {}", "!!python/object"),
    ("python apply", "part: !!python/object/apply:os.system ['true']", "!!python/object/apply"),
    ("key twice", "part: part1\npart: part2", "'part'"),
    ("alias loop", "a: &a [*a]", "alias"),
    ("too many nodes", "a: &a [1,2,3,4,5,6,7,8,9,10]\nb: &b [" + ",".join(["*a"] * 10) + "]\nc: &c ["
     + ",".join(["*b"] * 10) + "]\nd: &d [" + ",".join(["*c"] * 10) + "]\ne: [" + ",".join(["*d"] * 12) + "]",
     "YAML nodes"),
    ("root a list", "[1, 2]", "dict"),
    ("unknown field", "no_such_field: 1", "no_such_field"),
    ("part a number", "part: 3", "part"),
    ("part unknown", "part: nope", "'nope'"),
    ("pose a number", "pose: 3", "pose"),
    ("pose text", "pose: {x: a}", "pose"),
    ("pose nan", "pose: {x: .nan}", "pose.x"),
    ("pose off the table", "pose: {x: 5}", "pose.x"),
    ("pose 1e300", "pose: {y: 1e300}", "pose.y"),
    ("yaw 1e300", "pose: {yaw: 1e300}", "pose.yaw"),
    ("seed text", "seed: a", "seed"),
    ("seed huge", "seed: 99999999999999999999999", "seed"),
    ("seed negative", "seed: -1", "seed"),
    ("fingertip list", "fingertip: [a]", "fingertip"),
    ("fingertip unknown", "fingertip: knurled", "fingertip"),
    ("directives a number", "directives: 3", "directives"),
    ("camera height text", "camera_height: a", "camera_height"),
    ("camera height inf", "camera_height: .inf", "camera_height"),
    ("camera height 1e300", "camera_height: 1e300", "camera_height"),
    ("camera height 1e-300", "camera_height: 1e-300", "camera_height"),
    ("camera xy text", "camera_xy: a", "camera_xy"),
    ("camera xy nan", "camera_xy: [.nan, 0]", "camera_xy[0]"),
    ("camera xy off the table", "camera_xy: [0, 1e300]", "camera_xy[1]"),
    ("supersampling float", "supersampling: 2.5", "supersampling"),
    ("supersampling 0", "supersampling: 0", "supersampling"),
    ("plant config a number", "plant_config: 3", "plant_config"),
    ("time step nan", "plant_config: {time_step: .nan}", "time_step"),
    ("time step 1e300", "plant_config: {time_step: 1e300}", "time_step"),
    ("time step 1e-300", "plant_config: {time_step: 1e-300}", "time_step"),
    ("penetration nan", "plant_config: {penetration_allowance: .nan}", "penetration_allowance"),
    ("contact model", "plant_config: {contact_model: nope}", "contact_model"),
    ("camera a number", "palm_camera: 3", "palm_camera"),
    ("camera width text", "palm_camera: {width: a}", "palm_camera"),
    ("camera width beyond the limit", "palm_camera: {width: 100000}", "palm_camera.width"),
    ("camera height beyond the limit", "supersampling: 8\npalm_camera: {width: 640, height: 2000}",
     "palm_camera.height"),
    ("camera width 1e20", "palm_camera: {width: 100000000000000000000}", "palm_camera"),
    ("camera fps nan", "palm_camera: {fps: .nan}", "fps"),
    ("camera far 1e300", "palm_camera: {clipping_far: 1e300}", "clipping_far"),
    ("camera z_far inf", "palm_camera: {z_far: .inf}", "z_far"),
    ("camera focal nan", "palm_camera: {focal: !FocalLength {x: .nan}}", "focal.x"),
    ("camera fov 1e-300", "palm_camera: {focal: !FovDegrees {y: 1e-300}}", "field of view"),
    ("camera centre 1e300", "palm_camera: {center_x: 1e300}", "center_x"),
    ("camera offset nan", "palm_camera: {X_PB: {translation: [.nan, 0, 0]}}", "X_PB"),
    ("camera renderer", "palm_camera: {renderer_class: nope}", "renderer_class"),
    ("camera without depth", "palm_camera: {depth: false}", "depth"),
    ("visualization period nan", "visualization: {publish_period: .nan}", "publish_period"),
    ("model file missing", "directives:\n- add_model:\n    name: x\n    file: package://drakegrasp/nope.sdf\n",
     "nope.sdf"),
    ("model file a plain path", "directives:\n- add_model:\n    name: x\n    file: /tmp/x.sdf\n", "/tmp/x.sdf"),
]


def run_fd(capfd, argv):
    t = time.perf_counter()
    code = main([str(a) for a in argv])
    out, err = capfd.readouterr()
    return code, out, err, time.perf_counter() - t


def assert_refused(capfd, argv, needle):
    code, out, err, seconds = run_fd(capfd, argv)
    lines = err.strip().splitlines()
    assert code == 2 and out == "", (argv, code, out, err)
    assert len(lines) == 1 and needle in lines[0], (argv, needle, err)
    assert "Traceback" not in err and seconds < CASE_SECONDS, (argv, seconds)
    return lines[0]


@pytest.mark.parametrize("case", [c[0] for c in SCENARIOS])
def test_a_bad_scenario_file_is_one_line(capfd, tmp_path, case):
    _, text, needle = next(c for c in SCENARIOS if c[0] == case)
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    plot = tmp_path / "plot.png"
    assert_refused(capfd, ["plan", "--scene", "square-1", "--scenario", path, "--plot", plot], needle)
    assert not plot.exists() and path.read_text() == text


#: (id, argv of a folder d, needle): model files, scenario files and outputs of the scene commands.
def _commands(d: Path):
    scene = ["--scene", "square-1"]
    return [
        ("broken model file", ["plan", *scene, "--scenario", d / "broken-model.yaml"], "broken.sdf"),
        ("broken mesh file", ["plan", *scene, "--scenario", d / "broken-mesh.yaml"], "garbage.obj"),
        ("missing mesh file", ["plan", *scene, "--scenario", d / "missing-mesh.yaml"], "missing.obj"),
        ("missing scenario file", ["plan", *scene, "--scenario", d / "nowhere.yaml"], "nowhere.yaml"),
        ("scenario file a folder", ["plan", *scene, "--scenario", d], str(d)),
        ("scenario file binary", ["plan", *scene, "--scenario", d / "binary.yaml"], "binary.yaml"),
        ("unknown scenario name", ["plan", "--scenario-name", "nope"], "'nope'"),
        ("unknown scene", ["plan", "--scene", "nope"], "'nope'"),
        ("pose off the table", ["plan", *scene, "--pose", "1e300", "0", "0"], "pose.x"),
        ("save image onto the scenario", ["plan", *scene, "--scenario", d / "good.yaml", "--save-image",
                                          d / "good.yaml"], "--save-image"),
        ("show without a scene", ["show"], "--scene"),
        ("show html folder is a file", ["show", *scene, "--html", d / "a-file" / "s.html"], "a-file"),
        ("show html folder missing", ["show", *scene, "--html", d / "no" / "s.html"], "s.html"),
        ("show html onto the scenario", ["show", *scene, "--scenario", d / "good.yaml", "--html",
                                         d / "good.yaml"], "input file"),
        ("show html with a port", ["show", *scene, "--html", d / "s.html", "--port", "7001"], "--port"),
        ("show bad scenario", ["show", *scene, "--scenario", d / "broken-model.yaml", "--html", d / "s.html"],
         "broken.sdf"),
    ]


@pytest.mark.parametrize("case", [c[0] for c in _commands(Path("/nowhere"))])
def test_a_bad_scene_command_is_one_line(capfd, folder, case):
    (folder / "broken-model.yaml").write_text(_model(folder, "broken.sdf"))
    (folder / "broken-mesh.yaml").write_text(_model(folder, "mesh.sdf"))
    (folder / "missing-mesh.yaml").write_text(_model(folder, "missing-mesh.sdf"))
    _, argv, needle = next(c for c in _commands(folder) if c[0] == case)
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    assert_refused(capfd, argv, needle)
    assert {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()} == before


def test_the_matrices_hold_forty_cases_at_least():
    assert len(SCENARIOS) + len(_commands(Path("/nowhere"))) >= 40


def test_show_html_prints_its_result_line_only(capfd, tmp_path):
    html = tmp_path / "scene.html"
    code, out, err, _ = run_fd(capfd, ["show", "--scenario-name", "square-1-small-camera", "--html", html])
    assert code == 0 and err == "" and out == f"scene written to {html}\n"
    assert html.read_text().lstrip().lower().startswith("<!doctype html") or "<html" in html.read_text()[:500]


def test_a_full_disk_is_one_line_after_the_work(capfd):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    line = assert_refused(capfd, ["show", "--scenario-name", "square-1-small-camera", "--html", "/dev/full"],
                          "/dev/full")
    assert os.strerror(28) in line  # ENOSPC


# --- scenario texts at random ----------------------------------------------------------------

FIELDS = ("part", "pose", "seed", "fingertip", "directives", "camera_height", "camera_xy", "supersampling",
          "plant_config", "palm_camera", "visualization", "junk")
SUBFIELDS = ("x", "y", "yaw", "time_step", "width", "height", "fps", "clipping_near", "clipping_far", "z_near",
             "z_far", "center_x", "focal", "rgb", "depth", "contact_model", "publish_period", "penetration_allowance")
SCALARS = ("0", "-1", "1", "1.5", "1e300", "-1e300", "1e-300", ".nan", ".inf", "-.inf", "null", "true", "a", "''",
           "part1", "square-1", "grooved", "99999999999999999999", "[]", "{}", "[1, 2]", "[.nan, 0]",
           "!!python/object:os.system {}", "!FovDegrees {y: 1e-300}", "!FocalLength {x: 1e300}", "&a [*a]")


@st.composite
def scenario_texts(draw):
    if draw(st.integers(0, 4)) == 0:  # any text at all
        return draw(st.text(alphabet=st.sampled_from(list("ab:{}[],-!&*|>'\"\n\t #%@.01")), max_size=40))
    lines = []
    for key in draw(st.lists(st.sampled_from(FIELDS), min_size=1, max_size=3)):
        if draw(st.booleans()):
            inner = ", ".join(f"{k}: {draw(st.sampled_from(SCALARS))}"
                              for k in draw(st.lists(st.sampled_from(SUBFIELDS), max_size=3, unique=True)))
            lines.append(f"{key}: {{{inner}}}")
        else:
            lines.append(f"{key}: {draw(st.sampled_from(SCALARS))}")
    return "\n".join(lines)


@given(text=scenario_texts())
def test_any_scenario_text_loads_or_is_one_error(text):
    from drakegrasp.cell.scenario import Scenario
    from drakegrasp.cell.scenario_loading import load_scenario
    from drakegrasp.errors import DrakeGraspError

    try:
        scenario = load_scenario(data=text)
    except DrakeGraspError as error:
        assert "\n" not in str(error).strip(), (text, str(error))
        refused = True
    except BaseException as error:  # noqa: BLE001 - anything else breaks the contract
        pytest.fail(f"load_scenario({text!r}) raised {type(error).__name__}: {error}")
    else:
        assert isinstance(scenario, Scenario)
        refused = False
    if refused:  # the command line says the same in one line, before rendering anything
        import tempfile

        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "s.yaml"
            path.write_text(text)
            out, err = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = main(["plan", "--scene", "square-1", "--scenario", str(path)])
            assert code == 2 and out.getvalue() == "" and len(err.getvalue().strip().splitlines()) == 1, \
                (text, err.getvalue())
