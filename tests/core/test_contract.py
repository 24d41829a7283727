"""The bad-input contract of the core commands, case by case.

Bad input: exit status 2, one line on stderr naming the bad value, nothing on
stdout, no traceback, nothing written or overwritten, in well under
``CASE_SECONDS``; "no grasp exists" is a result (status 0). Also here: the
work bounds count as the planner counts, and with ``sampling="centred"`` a
shape's plan does not depend on its loops' direction or start.
(Cases that load Drake are in tests/sim/test_sim_contract.py.)
"""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import struct
import time
import zlib
from pathlib import Path

import cv2
import ezdxf
import numpy as np
import pytest

from drakegrasp.catalog import get_example
from drakegrasp.cli import main
from drakegrasp.config import MAX_CANDIDATES, MAX_EDGE_POINTS, PlannerParams
from drakegrasp.geometry.edges import edge_model_from_shape, shape_point_counts
from drakegrasp.geometry.outline_files import write_dxf, write_svg
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop, polygon_loop
from drakegrasp.inputs import potential_grasp_bound
from drakegrasp.planning import plan
from drakegrasp.vision.render import render_shape

MM = 1e-3
#: Longest a bad-input case may take (s): it must be refused before any heavy work.
CASE_SECONDS = 10.0
#: Agreement (relative) of the best grasp's metrics between mirrored or re-started shapes.
METRIC_TOLERANCE = 1e-9


def run(capsys, argv):
    t = time.perf_counter()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err, time.perf_counter() - t


def assert_refused(capsys, argv, needle):
    code, out, err, seconds = run(capsys, argv)
    lines = err.strip().splitlines()
    assert code == 2, (argv, code, out, err)
    assert out == "", (argv, out)
    assert len(lines) == 1 and err.endswith("\n"), (argv, err)
    assert needle in lines[0], (argv, needle, lines[0])
    assert "Traceback" not in err
    assert seconds < CASE_SECONDS, (argv, seconds)
    return lines[0]


def png_declaring(width: int, height: int) -> bytes:
    """A PNG file of a few bytes whose header declares a ``width`` x ``height`` grey image."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"\0" * 1000)) + \
        chunk(b"IEND", b"")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Inputs good and bad, written once: images, depth arrays, outline drawings."""
    d = tmp_path_factory.mktemp("contract")
    ex = get_example("square-2")
    cv2.imwrite(str(d / "part.png"), render_shape(ex.shape, ex.render_pixel_size).image)
    cv2.imwrite(str(d / "dark.png"), np.zeros((40, 40), np.uint8))
    (d / "notes.png").write_text("not an image")
    (d / "bomb.png").write_bytes(png_declaring(60_000, 60_000))
    (d / "large.png").write_bytes(png_declaring(12_000, 9_000))
    np.lib.format.open_memmap(d / "d_large.npy", mode="w+", dtype=np.float32, shape=(12_000, 9_000))._mmap.close()  # sparse
    depth = np.full((60, 60), 0.30)
    depth[20:40, 20:40] = 0.29
    np.save(d / "depth.npy", depth)
    np.save(d / "d_str.npy", np.full((60, 60), "0.3"))
    np.save(d / "d_struct.npy", np.zeros((60, 60), dtype=[("z", float), ("k", int)]))
    np.save(d / "d_complex.npy", depth.astype(complex))
    np.save(d / "d_object.npy", np.array([[0.3, None]], dtype=object), allow_pickle=True)
    np.save(d / "d_bool.npy", depth > 0.295)
    np.save(d / "d_3d.npy", np.stack([depth, depth], axis=2))
    np.savez(d / "d_zip.npz", depth=depth)
    shutil.move(d / "d_zip.npz", d / "d_zip.npy")
    (d / "d_short.npy").write_bytes((d / "depth.npy").read_bytes()[:200])
    square = get_example("square-1").shape
    write_dxf(square, d / "square.dxf")
    write_svg(square, d / "square.svg")
    doc = ezdxf.new()
    doc.modelspace().add_lwpolyline([(0, 0), (10, 10), (10, 0), (0, 10)], close=True)
    doc.saveas(d / "bowtie.dxf")
    doc = ezdxf.new()
    doc.modelspace().add_lwpolyline([(0, 0), (1e300, 0), (1e300, 1e300), (0, 1e300)], close=True)
    doc.saveas(d / "huge.dxf")
    doc = ezdxf.new()
    doc.modelspace().add_line((0, 0), (10, 0))
    doc.saveas(d / "open.dxf")
    (d / "garbage.dxf").write_text("not a drawing\n")
    svg = '<svg xmlns="http://www.w3.org/2000/svg">{}</svg>'
    (d / "inf.svg").write_text(svg.format('<polygon points="0,0 1e999,0 10,10"/>'))
    (d / "deep.svg").write_text(svg.format("<g>" * 3000 + '<rect width="10" height="10"/>' + "</g>" * 3000))
    (d / "ellipse.svg").write_text(svg.format('<ellipse cx="5" cy="5" rx="4" ry="2"/>'))
    (d / "rotate.svg").write_text(svg.format('<rect width="10" height="10" transform="rotate(1e400)"/>'))
    (d / "skew.svg").write_text(svg.format('<rect width="10" height="10" transform="skewY(1e999)"/>'))
    (d / "speck.svg").write_text(svg.format('<circle cx="5" cy="5" r="1e-320"/>'))
    (d / "huge-bezier.svg").write_text(svg.format('<path d="M 0 0 C 1e300 1e300 -1e300 1e300 10 0 Z"/>'))
    (d / "mirrored.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="-40mm" height="-40mm" '
                                    'viewBox="0 0 40 40"><rect width="10" height="10"/></svg>')
    doc = ezdxf.new()
    doc.modelspace().add_circle((0, 0), 1e-320)
    doc.saveas(d / "speck.dxf")
    doc = ezdxf.new()  # ten levels of ten INSERTs each: 1e10 lines in a few kilobytes
    block = None
    for level in range(10):
        layout = doc.blocks.new(f"B{level}")
        for i in range(10):
            if block is None:
                layout.add_line((0, 0), (1, i + 1))
            else:
                layout.add_blockref(block, (i, 0))
        block = f"B{level}"
    doc.modelspace().add_blockref(block, (0, 0))
    doc.saveas(d / "fan-out.dxf")
    doc = ezdxf.new()  # one MINSERT of 1e5 x 1e5 copies of a line
    doc.blocks.new("L").add_line((0, 0), (1, 1))
    grid = doc.modelspace().add_blockref("L", (0, 0))
    grid.dxf.column_count = grid.dxf.row_count = 100_000
    grid.dxf.column_spacing = grid.dxf.row_spacing = 2.0
    doc.saveas(d / "minsert.dxf")
    os.mkfifo(d / "pipe.dxf")
    os.mkfifo(d / "pipe.svg")
    (d / "a-file").write_text("in the way")
    return d


def _cases(d):
    """(id, argv, needle): bad input of plan (images, depth arrays, outlines, examples) and bench."""
    img, ex = d / "part.png", ["--example", "square-1"]
    pix = ["--pixel-size", "1e-4"]
    cases = [
        # images and their scale
        ("missing image", ["plan", d / "missing.png", *pix], "missing.png"),
        ("not an image", ["plan", d / "notes.png", *pix], "notes.png"),
        ("one grey level", ["plan", d / "dark.png", *pix], "single grey level"),
        ("no scale", ["plan", img], "--pixel-size"),
        ("pixel size in mm", ["plan", img, "--pixel-size", "0.25"], "--max-edge-points"),
        ("pixel size 1e300", ["plan", img, "--pixel-size", "1e300"], "--pixel-size"),
        ("pixel size 1e-300", ["plan", img, "--pixel-size", "1e-300"], "--pixel-size"),
        ("pixel size nan", ["plan", img, "--pixel-size", "nan"], "--pixel-size"),
        ("tiny spacing on an image", ["plan", img, *pix, "--spacing", "1e-8"], "--max-edge-points"),
        ("camera height alone", ["plan", img, "--camera-height", "1.3"], "--camera-height"),
        ("camera height with pixel size", ["plan", img, *pix, "--camera-height", "1.3"], "--camera-height"),
        ("camera height 1e300", ["plan", img, "--intrinsics", "1100", "1100", "0", "0", "--camera-height", "1e300"],
         "--camera-height"),
        ("camera height 1e-300", ["plan", img, "--intrinsics", "1100", "1100", "0", "0", "--camera-height",
                                  "1e-300"], "--camera-height"),
        ("intrinsics without height", ["plan", img, "--intrinsics", "1100", "1100", "0", "0"], "--camera-height"),
        ("focal length 0", ["plan", img, "--intrinsics", "0", "1100", "0", "0", "--camera-height", "0.1"], "FX"),
        ("focal length 1e-300", ["plan", img, "--intrinsics", "1100", "1e-300", "0", "0", "--camera-height",
                                 "0.1"], "FY"),
        ("focal length 1e300", ["plan", img, "--intrinsics", "1e300", "1100", "0", "0", "--camera-height", "0.1"],
         "--intrinsics"),
        ("principal point 1e300", ["plan", img, "--intrinsics", "1100", "1100", "1e300", "0", "--camera-height",
                                   "0.1"], "--intrinsics"),
        ("threshold 1e300", ["plan", img, *pix, "--threshold", "1e300"], "--threshold"),
        ("plot onto the input", ["plan", img, *pix, "--plot", img], "input"),
        # depth arrays
        ("depth of strings", ["plan", d / "d_str.npy", "--depth-image", *pix], "<U3"),
        ("depth structured", ["plan", d / "d_struct.npy", "--depth-image", *pix], "d_struct.npy"),
        ("depth complex", ["plan", d / "d_complex.npy", "--depth-image", *pix], "complex128"),
        ("depth objects", ["plan", d / "d_object.npy", "--depth-image", *pix], "d_object.npy"),
        ("depth booleans", ["plan", d / "d_bool.npy", "--depth-image", *pix], "bool"),
        ("depth 3D", ["plan", d / "d_3d.npy", "--depth-image", *pix], "(60, 60, 2)"),
        ("depth archive", ["plan", d / "d_zip.npy", "--depth-image", *pix], ".npz"),
        ("depth of 1e8 pixels", ["plan", d / "d_large.npy", "--depth-image", *pix], "9000 x 12000 pixels"),
        ("image declaring 3.6e9 pixels", ["plan", d / "bomb.png", *pix], "3600000000 pixels"),
        ("image declaring 1e8 pixels", ["plan", d / "large.png", *pix], "12000 x 9000 pixels"),
        ("depth truncated", ["plan", d / "d_short.npy", "--depth-image", *pix], "d_short.npy"),
        # outline drawings
        ("outline bow tie", ["plan", d / "bowtie.dxf"], "intersects itself"),
        ("outline coordinates 1e300", ["plan", d / "huge.dxf"], "1e+300"),
        ("outline not closed", ["plan", d / "open.dxf"], "not closed"),
        ("outline garbage", ["plan", d / "garbage.dxf"], "garbage.dxf"),
        ("outline infinite number", ["plan", d / "inf.svg"], "not a finite number"),
        ("outline nested too deep", ["plan", d / "deep.svg"], "deep"),
        ("outline ellipse", ["plan", d / "ellipse.svg"], "not that of a circle"),
        ("outline rotate 1e400", ["plan", d / "rotate.svg"], "'1e400'"),
        ("outline skewY 1e999", ["plan", d / "skew.svg"], "'1e999'"),
        ("outline radius 1e-320", ["plan", d / "speck.svg"], "radius 9.99989e-321"),
        ("outline DXF radius 1e-320", ["plan", d / "speck.dxf"], "radius 9.99989e-321"),
        ("outline Bezier of huge control points", ["plan", d / "huge-bezier.svg"], "1e+300"),
        ("outline negative width", ["plan", d / "mirrored.svg"], "width='-40mm'"),
        ("outline DXF INSERT fan-out", ["plan", d / "fan-out.dxf"], "expands to more than"),
        ("outline DXF MINSERT fan-out", ["plan", d / "minsert.dxf"], "expands to more than"),
        ("outline a pipe (DXF)", ["plan", d / "pipe.dxf"], "not a regular file"),
        ("outline a pipe (SVG)", ["plan", d / "pipe.svg"], "not a regular file"),
        ("outline missing", ["plan", d / "missing.svg"], "missing.svg"),
        ("outline in feet", ["plan", d / "square.dxf", "--units", "ft"], "'ft'"),
        ("outline in metres: too large", ["plan", d / "square.dxf", "--units", "m"], "--max-edge-points"),
        ("outline in inches: too many", ["plan", d / "square.dxf", "--units", "in"], "--max-candidates"),
        ("outline with pixel size", ["plan", d / "square.svg", *pix], "--pixel-size"),
        ("outline with scale", ["plan", d / "square.svg", "--scale", "2"], "--scale"),
        ("units for an example", ["plan", *ex, "--units", "mm"], "--units"),
        # examples and the planner's flags
        ("unknown example", ["plan", "--example", "nope"], "'nope'"),
        ("no input", ["plan"], "IMAGE"),
        ("two inputs", ["plan", img, *ex], "exactly one"),
        ("finger radius 0", ["plan", *ex, "--finger-radius", "0"], "'0'"),
        ("finger radius 1e300", ["plan", *ex, "--finger-radius", "1e300"], "--finger-radius"),
        ("finger radius 1e-300", ["plan", *ex, "--finger-radius", "1e-300"], "--finger-radius"),
        ("spacing negative", ["plan", *ex, "--spacing=-1e-3"], "'-1e-3'"),
        ("spacing negative, as a value", ["plan", *ex, "--spacing", "-1e-3"], "'-1e-3'"),
        ("spacing -inf, as a value", ["plan", *ex, "--spacing", "-inf"], "'-inf'"),
        ("finger radius of 5000 digits", ["plan", *ex, "--finger-radius", "9" * 5000], "5000 characters"),
        ("candidates of 5000 digits", ["plan", *ex, "--max-candidates", "9" * 5000], "5000 characters"),
        ("spacing 1e300", ["plan", *ex, "--spacing", "1e300"], "--spacing"),
        ("spacing 1e-300", ["plan", *ex, "--spacing", "1e-300"], "--spacing"),
        ("tiny spacing", ["plan", *ex, "--spacing", "1e-5"], "--max-candidates"),
        ("tinier spacing", ["plan", *ex, "--spacing", "1e-8"], "--max-edge-points"),
        ("low candidate limit", ["plan", *ex, "--max-candidates", "1000"], "limit of 1000"),
        ("candidate limit 0", ["plan", *ex, "--max-candidates", "0"], "--max-candidates"),
        ("delta-g text", ["plan", *ex, "--delta-g", "abc"], "'abc'"),
        ("delta-g 1e300", ["plan", *ex, "--delta-g", "1e300"], "--delta-g"),
        ("delta-g 1e-300", ["plan", *ex, "--delta-g", "1e-300"], "--delta-g"),
        ("scale 1e300", ["plan", *ex, "--scale", "1e300"], "--scale"),
        ("scale 1e-300", ["plan", *ex, "--scale", "1e-300"], "--scale"),
        ("two fingers", ["plan", *ex, "--fingers", "2"], "got 2"),
        ("a trillion fingers", ["plan", *ex, "--fingers", "1000000000000"], "--fingers"),
        ("weights negative", ["plan", *ex, "--weights", "-0.5", "1.5"], "-0.5"),
        ("weights 1e300", ["plan", *ex, "--weights", "1e300", "1e300"], "1e+300"),
        ("mu without friction", ["plan", *ex, "--mu", "0.4"], "--mu 0.4"),
        ("mu 1e300", ["plan", *ex, "--equilibrium", "friction", "--mu", "1e300"], "--mu"),
        ("unknown equilibrium", ["plan", *ex, "--equilibrium", "magic"], "magic"),
        ("ceva margin", ["plan", *ex, "--ceva-margin", "0.5"], "got 0.5"),
        ("ceva tangent error 1e300", ["plan", *ex, "--ceva-tangent-error", "1e300"], "1e+300"),
        ("unknown sampling", ["plan", *ex, "--sampling", "random"], "random"),
        ("centred sampling on an image", ["plan", img, *pix, "--sampling", "centred"], "--sampling"),
        ("scene flag without a scene", ["plan", *ex, "--seed", "3"], "--scene"),
        ("pose nan", ["plan", "--scene", "square-1", "--pose", "nan", "0", "0"], "'nan'"),
        ("pose inf", ["plan", "--scene", "square-1", "--pose", "0", "inf", "0"], "'inf'"),
        ("seed -1", ["plan", "--scene", "square-1", "--seed", "-1"], "'-1'"),
        ("image flag for a scene", ["plan", "--scene", "square-1", *pix], "--pixel-size"),
        # output files
        ("plot not png", ["plan", *ex, "--plot", d / "plot.jpg"], "plot.jpg"),
        ("plot folder missing", ["plan", *ex, "--plot", d / "no" / "dir.png"], "dir.png"),
        ("plot folder is a file", ["plan", *ex, "--plot", d / "a-file" / "p.png"], "a-file"),
        ("plot is a folder", ["plan", *ex, "--plot", d / "sub.png"], "folder"),
        ("two outputs, one file", ["plan", *ex, "--plot", d / "same.png", "--save-image", d / "same.png"],
         "same file"),
        # bench and the command line itself
        ("bench repeats 0", ["bench", "--repeats", "0"], "--repeats"),
        ("bench repeats huge", ["bench", "--repeats", "100000000"], "--repeats"),
        ("bench repeats text", ["bench", "--repeats", "x"], "'x'"),
        ("bench plot not png", ["bench", "--plot", d / "b.jpg"], "b.jpg"),
        ("bench plot folder missing", ["bench", "--plot", d / "no" / "b.png"], "b.png"),
        ("show port 0", ["show", "--scene", "square-1", "--port", "0"], "--port"),
        ("show port text", ["show", "--scene", "square-1", "--port", "http"], "'http'"),
        ("unknown command", ["frobnicate"], "frobnicate"),
    ]
    return cases


CASE_IDS = [c[0] for c in _cases(Path("/nowhere"))]


@pytest.mark.parametrize("case", CASE_IDS)
def test_bad_input_is_one_line_and_exit_2(capsys, files, monkeypatch, case):
    (files / "sub.png").mkdir(exist_ok=True)
    _, argv, needle = next(c for c in _cases(files) if c[0] == case)
    before = {p.name: p.read_bytes() for p in files.iterdir() if p.is_file()}

    def no_planning(*args, **kwargs):
        raise AssertionError("planning ran on bad input")

    monkeypatch.setattr("drakegrasp.planning.plan", no_planning)
    assert_refused(capsys, argv, needle)
    after = {p.name: p.read_bytes() for p in files.iterdir() if p.is_file()}
    assert after == before  # nothing written, nothing overwritten, no temporary file left


def test_negative_numbers_in_any_form_are_values():
    from drakegrasp.cli import build_parser

    parser = build_parser()
    for text, value in (("-5e-3", -5e-3), ("-5E-3", -5e-3), ("-.5", -0.5), ("-5.", -5.0), ("-5e+2", -500.0)):
        args = parser.parse_args(["execute", "--scene", "part1", "--pose", "0.01", text, "0.4"])
        assert args.pose == [0.01, value, 0.4], text
    args = parser.parse_args(["plan", "--example", "square-1", "--weights", "-0.5", "1.5"])
    assert args.weights == [-0.5, 1.5]  # read as numbers, refused later by their own check


def test_the_matrix_has_forty_cases_at_least():
    assert len(CASE_IDS) >= 40 and len(set(CASE_IDS)) == len(CASE_IDS)


# --- results that are not errors ---------------------------------------------------------------


def test_principal_point_zero_is_accepted(capsys, files):
    code, out, err, _ = run(capsys, ["plan", files / "part.png", "--intrinsics", "1100", "1100", "0", "0",
                                     "--camera-height", "0.11", "--json"])
    assert code == 0 and err == "" and json.loads(out)["frame"] == "C"


def test_depth_of_integers_and_floats_is_read(capsys, files, tmp_path):
    for dtype in (np.float32, np.uint16, np.int64):
        path = tmp_path / f"depth-{np.dtype(dtype).name}.npy"
        depth = np.full((60, 60), 3000)
        depth[20:40, 20:40] = 2900
        np.save(path, depth.astype(dtype))
        code, out, err, _ = run(capsys, ["plan", path, "--depth-image", "--pixel-size", "1e-3", "--json"])
        assert code == 0 and err == "", (dtype, err)
        assert json.loads(out)["n_potential"] > 0


def test_no_grasp_is_a_result_even_at_the_edges_of_the_ranges(capsys):
    for flags in (["--spacing", "1000"], ["--finger-radius", "1000"], ["--delta-g", "1e-9"]):
        code, out, err, _ = run(capsys, ["plan", "--example", "square-1", "--json", *flags])
        assert code == 0 and err == "", (flags, err)
        assert "n_immobilizing" in json.loads(out)


# --- output files ------------------------------------------------------------------------------


def test_a_failed_write_leaves_the_old_file_and_no_temporary(capsys, tmp_path, monkeypatch):
    import matplotlib.figure

    plot = tmp_path / "plot.png"
    plot.write_bytes(b"the old plot")

    def disk_full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", disk_full)
    line = assert_refused(capsys, ["plan", "--example", "square-1", "--plot", plot], "plot.png")
    assert os.strerror(errno.ENOSPC) in line
    assert plot.read_bytes() == b"the old plot"
    assert [p.name for p in tmp_path.iterdir()] == ["plot.png"]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes")
def test_a_plot_into_a_pipe_is_written_to_its_reader_and_refused_without_one(capsys, tmp_path):
    import threading

    pipe = tmp_path / "plot.png"
    os.mkfifo(pipe)
    assert_refused(capsys, ["plan", "--example", "square-1", "--plot", pipe], "a pipe that no program reads")
    got = []
    reader = threading.Thread(target=lambda: got.append(pipe.read_bytes()), daemon=True)
    reader.start()
    time.sleep(0.5)  # the reader waits in open()
    code, _, err, _ = run(capsys, ["plan", "--example", "square-1", "--plot", pipe])
    reader.join(CASE_SECONDS)
    assert code == 0 and err == "" and got and got[0].startswith(b"\x89PNG")


def test_an_unwritable_folder_is_refused_before_the_work(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr("drakegrasp.planning.plan", lambda *a, **k: pytest.fail("planned before refusing"))
    if os.geteuid() == 0:  # root writes into read-only folders: /proc takes no new file
        target = "/proc/drakegrasp-plot.png"
    else:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        target = str(locked / "plot.png")
    assert_refused(capsys, ["plan", "--example", "square-1", "--plot", target], "drakegrasp-plot.png"
                   if target.startswith("/proc") else "plot.png")


def test_the_input_image_is_never_overwritten(capsys, files, tmp_path):
    image = tmp_path / "part.png"
    shutil.copy(files / "part.png", image)
    original = image.read_bytes()
    link = tmp_path / "link.png"
    link.symlink_to(image)
    for target in (image, link, f"{tmp_path}/./part.png"):
        assert_refused(capsys, ["plan", image, "--pixel-size", "1e-4", "--plot", target], "input")
    assert image.read_bytes() == original


# --- the work bounds count as the planner does ------------------------------------------------------


@pytest.mark.parametrize("name, mode", [("square-1", "concave-first"), ("plate-holes", "concave-first"),
                                        ("triangle", "all"), ("square-3", "all")])
def test_the_bound_is_the_planners_count_before_feasibility(name, mode):
    ex = get_example(name)
    params = PlannerParams(finger_radius=ex.finger_radius, path_displacement=ex.path_displacement,
                           segment_mode=mode)
    result = plan(edge_model_from_shape(ex.shape, ex.spacing), params)
    bound, combos = potential_grasp_bound(shape_point_counts(ex.shape, ex.spacing), 3, mode, 10 ** 12)
    assert bound >= result.n_potential and combos >= len(result.context.combinations)
    if result.n_infeasible_contacts == 0:
        assert bound == result.n_potential and combos == len(result.context.combinations)


def test_the_default_limits_let_every_built_in_example_plan(capsys):
    from drakegrasp.catalog import example_names

    for name in example_names():
        ex = get_example(name)
        counts = shape_point_counts(ex.shape, ex.spacing)
        assert sum(n for n, _ in counts) <= MAX_EDGE_POINTS
        assert potential_grasp_bound(counts, ex.n_fingers, "concave-first", 10 ** 12)[0] <= MAX_CANDIDATES


# --- loop direction and start do not matter with centred sampling --------------------------------


def _bay_rectangle():
    """A 40 x 25 mm rectangle with a half-circle bay of radius 6 mm in its bottom side."""
    w, h, r, c = 40 * MM, 25 * MM, 6 * MM, 17 * MM
    return (Line((0, 0), (c - r, 0)), Arc((c, 0), r, math.pi, -math.pi), Line((c + r, 0), (w, 0)),
            Line((w, 0), (w, h)), Line((w, h), (0, h)), Line((0, h), (0, 0)))


def _mirrored(shape: Shape) -> Shape:
    """The shape mirrored left-right (x -> -x): every loop comes out the other way round."""
    def m(p):
        if isinstance(p, Line):
            return Line((-p.start[0], p.start[1]), (-p.end[0], p.end[1]))
        return Arc((-p.center[0], p.center[1]), p.radius, math.pi - p.start_angle, -p.sweep)

    return Shape(shape.name, tuple(m(p) for p in shape.outside), tuple(tuple(m(p) for p in h) for h in shape.holes))


SQUARE_HOLE = [(26 * MM, 12 * MM), (33 * MM, 12 * MM), (33 * MM, 19 * MM), (26 * MM, 19 * MM)]
#: (name, shape, the same part described otherwise): mirrored, or with a hole that starts elsewhere.
VARIANTS = {
    "bay mirrored": (Shape("bay", _bay_rectangle()), _mirrored(Shape("bay", _bay_rectangle()))),
    "round hole re-started": (Shape("h", _bay_rectangle(), (circle_loop((30 * MM, 15 * MM), 4 * MM),)),
                              Shape("h", _bay_rectangle(), ((Arc((30 * MM, 15 * MM), 4 * MM, 0.37, 2 * math.pi),),))),
    "round hole mirrored": (Shape("h", _bay_rectangle(), (circle_loop((30 * MM, 15 * MM), 4 * MM),)),
                            _mirrored(Shape("h", _bay_rectangle(), (circle_loop((30 * MM, 15 * MM), 4 * MM),)))),
    "square hole re-started": (Shape("s", _bay_rectangle(), (polygon_loop(SQUARE_HOLE),)),
                               Shape("s", _bay_rectangle(), (polygon_loop(SQUARE_HOLE[2:] + SQUARE_HOLE[:2]),))),
}
#: The robust choice is off here: its figure is a seeded Monte Carlo estimate whose draws follow
#: the points' order, so a mirrored or re-started drawing may pick another grasp of the same
#: immobilizing set (the set, its counts and every step's verdict are what must not change).
PARAMS = PlannerParams(finger_radius=1.5 * MM, path_displacement=1 * MM, robust_samples=0)


def _plans(variant, sampling):
    a, b = VARIANTS[variant]
    return [plan(edge_model_from_shape(s, 1 * MM, sampling=sampling), PARAMS) for s in (a, b)]


@pytest.mark.parametrize("variant", VARIANTS)
def test_centred_points_make_direction_and_start_irrelevant(variant):
    a, b = _plans(variant, "centred")
    assert a.n_potential == b.n_potential and a.n_immobilizing == b.n_immobilizing
    assert a.rejected == b.rejected
    for key in ("quality", "lambda_mean", "area"):
        assert getattr(b.best, key) == pytest.approx(getattr(a.best, key), rel=METRIC_TOLERANCE), key


def test_the_papers_rule_does_depend_on_them_and_stays_the_default():
    counts = {v: tuple(r.n_immobilizing for r in _plans(v, "paper")) for v in VARIANTS}
    assert counts["bay mirrored"][0] != counts["bay mirrored"][1]
    assert counts["round hole re-started"][0] != counts["round hole re-started"][1]
    shape = VARIANTS["bay mirrored"][0]
    default = edge_model_from_shape(shape, 1 * MM)
    paper = edge_model_from_shape(shape, 1 * MM, sampling="paper")
    assert all(np.array_equal(a.contacts, b.contacts) for a, b in zip(default.segments, paper.segments))
    assert PlannerParams().sampling == "paper"


def test_centred_points_are_symmetric_about_each_sides_middle_and_a_circles_lowest_point():
    ex = get_example("plate-holes")
    paper = edge_model_from_shape(ex.shape, ex.spacing)
    centred = edge_model_from_shape(ex.shape, ex.spacing, sampling="centred")
    assert [s.n_points for s in paper.segments] == [s.n_points for s in centred.segments]
    for seg in centred.segments:
        prim = seg.primitive
        points, tangents = prim.point_at(seg.arc_lengths)
        assert np.abs(points - seg.contacts).max() < 1e-12 and np.abs(tangents - seg.tangents).max() < 1e-12
        if isinstance(prim, Line):
            mid = 0.5 * (np.asarray(prim.start) + np.asarray(prim.end))
            assert np.abs((seg.contacts + seg.contacts[::-1]) / 2 - mid).max() < 1e-15
        elif abs(abs(prim.sweep) - 2 * math.pi) < 1e-12:  # symmetric about the lowest point's vertical
            rel = seg.contacts - np.asarray(prim.center)
            mirrored = np.sort(np.stack([-rel[:, 0], rel[:, 1]], axis=1), axis=0)
            assert np.abs(np.sort(rel, axis=0) - mirrored).max() < 1e-12


def test_sampling_centred_from_the_command_line(capsys, tmp_path):
    shape = VARIANTS["bay mirrored"][0]
    write_dxf(shape, tmp_path / "bay.dxf")
    write_dxf(_mirrored(shape), tmp_path / "bay-mirrored.dxf")
    flags = ["--spacing", "1e-3", "--delta-g", "1e-3", "--finger-radius", "1.5e-3", "--json"]
    got = {}
    for sampling in ("paper", "centred"):
        for name in ("bay", "bay-mirrored"):
            code, out, err, _ = run(capsys, ["plan", tmp_path / f"{name}.dxf", "--sampling", sampling, *flags])
            assert code == 0 and err == ""
            got[sampling, name] = json.loads(out)
    assert got["centred", "bay"]["params"]["sampling"] == "centred"
    assert got["centred", "bay"]["n_immobilizing"] == got["centred", "bay-mirrored"]["n_immobilizing"]
    assert got["paper", "bay"]["n_immobilizing"] != got["paper", "bay-mirrored"]["n_immobilizing"]


def test_bad_scene_flags_are_refused_before_drake_loads():
    import subprocess
    import sys

    code = ("import sys, contextlib, io; from drakegrasp.cli import main\n"
            "cases = [['plan', '--scene', 'square-1', '--pose', 'nan', '0', '0'],\n"
            "         ['plan', '--scene', 'square-1', '--pose', '0', '0', 'inf'],\n"
            "         ['plan', '--scene', 'square-1', '--seed', '-1'],\n"
            "         ['show', '--scene', 'square-1', '--port', '0']]\n"
            "for argv in cases:\n"
            "    err = io.StringIO()\n"
            "    with contextlib.redirect_stderr(err):\n"
            "        assert main(argv) == 2, argv\n"
            "    assert len(err.getvalue().strip().splitlines()) == 1, err.getvalue()\n"
            "assert 'pydrake' not in sys.modules, 'pydrake was imported'\n"
            "for argv in (['plan', '--scene', 'square-1', '--scenario', '/'],\n"  # not a regular file
            "             ['execute', '--scene', 'square-1', '--scenario', '/dev/zero']):\n"
            "    err = io.StringIO()\n"
            "    with contextlib.redirect_stderr(err):\n"
            "        assert main(argv) == 2, argv\n"
            "    assert 'not a regular file' in err.getvalue() and len(err.getvalue().strip().splitlines()) == 1\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
