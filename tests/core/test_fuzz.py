"""The bad-input contract under random input (hypothesis).

Random images (small uint8 and uint16 arrays written as PNG, depth arrays of any
dtype), random outline drawings (polygons that may cross themselves, a round
hole that may lie anywhere, as DXF or SVG) and random flag values are given to
``drakegrasp.cli.main`` in-process. Whatever they are, ``main`` returns 0 (a
result) or 2 with exactly one line on stderr and nothing on stdout; it never
raises (warnings are errors in the suite) and never returns anything else.

The suite runs the fixed "default" profile of tests/conftest.py (a few
seconds); ``HYPOTHESIS_PROFILE=thorough`` draws many fresh examples. Random
flags never raise ``--max-candidates`` above ``FUZZ_MAX_CANDIDATES``, so that
every run is bounded to a fraction of a second.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import event, given, strategies as st

from drakegrasp.cli import main

#: Potential grasps a fuzzed run may plan (keeps each run well under a second).
FUZZ_MAX_CANDIDATES = 30_000
#: Exit statuses of the contract: a result, or bad input.
EXIT_RESULT, EXIT_BAD_INPUT = 0, 2


def check_contract(argv: list[str]) -> int:
    """Run ``main(argv)``; assert the contract; return the exit status."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except BaseException as error:  # noqa: BLE001 - anything raised breaks the contract
            pytest.fail(f"main({argv!r}) raised {type(error).__name__}: {error}")
    lines = err.getvalue().strip().splitlines()
    assert code in (EXIT_RESULT, EXIT_BAD_INPUT), (argv, code)
    event(f"exit {code}")  # pytest --hypothesis-show-statistics: how often each outcome was drawn
    if code == EXIT_BAD_INPUT:
        assert len(lines) == 1 and out.getvalue() == "", (argv, err.getvalue(), out.getvalue())
        assert "Traceback" not in lines[0]
    else:
        assert lines == [] and out.getvalue(), (argv, err.getvalue())
    return code


#: Number texts that probe the edges of every range, beside random floats.
EDGE_NUMBERS = ("0", "-0", "1e-300", "1e300", "-1e300", "nan", "inf", "-inf", "1e-9", "1000", "5e-324",
                "1.7976931348623157e308", "abc", "", "0x10", "1_000", " 3")


def number_texts():
    return st.one_of(st.sampled_from(EDGE_NUMBERS),
                     st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.floats(1e-5, 1e-2).map(repr),
                     st.integers(-10, 10 ** 12).map(str))


# --- images ----------------------------------------------------------------------------------


@st.composite
def images(draw):
    """A small grey image, uint8 or uint16: noise, or a random polygon (often a simple one, inside
    the image) of one grey level on a table of another."""
    h, w = draw(st.integers(1, 64)), draw(st.integers(1, 64))
    dtype = draw(st.sampled_from([np.uint8, np.uint16]))
    top = int(np.iinfo(dtype).max)
    if draw(st.integers(0, 3)) == 0:
        seed = draw(st.integers(0, 2 ** 32 - 1))
        return np.random.default_rng(seed).integers(0, top, (h, w), endpoint=True).astype(dtype)
    table, part = draw(st.one_of(st.sampled_from([(0, top), (top // 10, top - top // 5)]),
                                 st.tuples(st.integers(0, top), st.integers(0, top))))
    image = np.full((h, w), table, dtype)
    corners = draw(st.lists(st.tuples(st.floats(-0.1, 1.1), st.floats(-0.1, 1.1)), min_size=3, max_size=8))
    if draw(st.booleans()):  # a simple polygon: corners in order round the middle, inside the image
        corners = sorted(((0.15 + 0.7 * x, 0.15 + 0.7 * y) for x, y in corners),
                         key=lambda p: math.atan2(p[1] - 0.5, p[0] - 0.5))
    pts = np.array([(x * (w - 1), y * (h - 1)) for x, y in corners]).round().astype(np.int32)
    cv2.fillPoly(image, [pts.reshape(-1, 1, 2)], int(part))
    return image


@given(image=images(), pixel=st.one_of(st.floats(2e-4, 2e-3).map(repr), st.floats(1e-6, 1e-2).map(repr),
                                       number_texts()),
       extra=st.lists(st.sampled_from([["--threshold", "128"], ["--spacing", "0.5e-3"], ["--json"],
                                       ["--intrinsics", "900", "900", "0", "20", "--camera-height", "0.2"],
                                       ["--fingers", "4"], ["--mode", "all"]]), max_size=3))
def test_any_image_gives_a_result_or_one_line(image, pixel, extra):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "image.png"
        assert cv2.imwrite(str(path), image)
        flags = [x for group in extra for x in group]
        check_contract(["plan", str(path), "--pixel-size", pixel, "--max-candidates",
                        str(FUZZ_MAX_CANDIDATES), *flags])


DEPTH_DTYPES = ("float64", "float32", "float16", "int16", "uint16", "int64", "complex128", "bool", "U4",
                "S4", "datetime64[s]", "object", "f8,i4")


@given(dtype=st.sampled_from(DEPTH_DTYPES), h=st.integers(0, 40), w=st.integers(1, 40),
       seed=st.integers(0, 2 ** 32 - 1), rank=st.sampled_from([2, 2, 2, 1, 3]))
def test_any_depth_array_gives_a_result_or_one_line(dtype, h, w, seed, rank):
    rng = np.random.default_rng(seed)
    depth = np.full((h, w), 0.3)
    if h > 10 and w > 10:
        depth[h // 4: 3 * h // 4, w // 4: 3 * w // 4] = 0.29
    depth = depth + rng.normal(0, 1e-4, depth.shape) * rng.integers(0, 2)
    shape = {1: (h * w,), 2: (h, w), 3: (h, w, 2)}[rank]
    values = np.resize(depth, shape)
    try:
        array = values.astype(dtype)
    except (TypeError, ValueError):
        array = np.zeros(shape, dtype=dtype)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "depth.npy"
        np.save(path, array, allow_pickle=True)
        check_contract(["plan", str(path), "--depth-image", "--pixel-size", "1e-3", "--max-candidates",
                        str(FUZZ_MAX_CANDIDATES)])


# --- outline drawings --------------------------------------------------------------------------


@st.composite
def drawings(draw):
    """(suffix, vertices, hole) in millimetres: a random polygon (often a simple one; else it may
    cross itself) and maybe a round hole (x, y, radius) anywhere."""
    coordinate = st.floats(0.0, 60.0, allow_nan=False)
    vertices = draw(st.lists(st.tuples(coordinate, coordinate), min_size=2, max_size=8))
    if draw(st.booleans()):
        vertices = sorted(vertices, key=lambda p: math.atan2(p[1] - 30.0, p[0] - 30.0))
    hole = draw(st.one_of(st.none(), st.tuples(coordinate, coordinate, st.floats(0.1, 20.0))))
    return draw(st.sampled_from([".dxf", ".svg"])), vertices, hole


def _write(path: Path, suffix: str, vertices, hole) -> None:
    if suffix == ".dxf":
        import ezdxf

        doc = ezdxf.new(units=4)  # millimetres
        doc.modelspace().add_lwpolyline(vertices, close=True)
        if hole is not None:
            doc.modelspace().add_circle(hole[:2], hole[2])
        doc.saveas(path)
        return
    points = " ".join(f"{x!r},{y!r}" for x, y in vertices)
    circle = "" if hole is None else f'<circle cx="{hole[0]!r}" cy="{hole[1]!r}" r="{hole[2]!r}"/>'
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'
                    f'<polygon points="{points}"/>{circle}</svg>')


@given(drawing=drawings(), units=st.sampled_from([None, None, None, "mm", "cm", "in", "m"]),
       spacing=st.one_of(st.floats(0.5e-3, 3e-3).map(repr), st.floats(0.5e-3, 3e-3).map(repr),
                         st.sampled_from(EDGE_NUMBERS)),
       sampling=st.sampled_from(["paper", "centred"]))
def test_any_drawing_gives_a_result_or_one_line(drawing, units, spacing, sampling):
    suffix, vertices, hole = drawing
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"part{suffix}"
        _write(path, suffix, vertices, hole)
        flags = ["--units", units] if units else []
        check_contract(["plan", str(path), "--spacing", spacing, "--sampling", sampling, "--max-candidates",
                        str(FUZZ_MAX_CANDIDATES), *flags])


# --- flag values -------------------------------------------------------------------------------

#: Flags of plan and the number of values each takes.
NUMBER_FLAGS = {"--finger-radius": 1, "--spacing": 1, "--delta-g": 1, "--fingers": 1, "--weights": 2,
                "--scale": 1, "--mu": 1, "--ceva-margin": 1, "--ceva-tangent-error": 1, "--max-edge-points": 1,
                "--pixel-size": 1, "--camera-height": 1, "--threshold": 1, "--intrinsics": 4, "--pose": 3,
                "--seed": 1}
CHOICE_FLAGS = {"--mode": ("concave-first", "all", "none"), "--sampling": ("paper", "centred", "x"),
                "--equilibrium": ("ceva", "friction", "none", "x"), "--units": ("mm", "in", "ft")}


@st.composite
def flag_lists(draw):
    argv = []
    for flag in draw(st.lists(st.sampled_from(sorted(NUMBER_FLAGS) + sorted(CHOICE_FLAGS)), max_size=4,
                              unique=True)):
        if flag in NUMBER_FLAGS:
            n = NUMBER_FLAGS[flag]
            argv += [flag, *draw(st.lists(number_texts(), min_size=n, max_size=n))]
        else:
            argv += [flag, draw(st.sampled_from(CHOICE_FLAGS[flag]))]
    return argv


@given(source=st.sampled_from([["--example", "square-1"], ["--example", "triangle"], ["--example", "disc"]]),
       flags=flag_lists())
def test_any_flag_values_give_a_result_or_one_line(source, flags):
    check_contract(["plan", *source, *flags, "--max-candidates", str(FUZZ_MAX_CANDIDATES)])


# --- suite files and output folders --------------------------------------------------------------

#: Values a suite file's fields are drawn from (YAML texts) beside good ones: at the edges of every
#: range and beyond them.
SUITE_EDGES = ("0", "-1", "2.5", "1.0e-6", "1.0e-9", "0.0", ".nan", ".inf", "1.0e+300", "1e300", "a", "[]", "{}",
               "null", "true", "1000000000", "9223372036854775808", "7" * 30, "7" * 4400, "1e-3", "-5e-3", "-1E+2",
               "1e400", "-1e400", "1e9")
SUITE_FILES = ("part.png", "square.svg", "dark.png", "pipe.png", "missing.png", "../outside.png", "/etc/hostname",
               "link.png", "''", "5")
#: States of the output folder before the suite runs (see _prepare_out).
OUT_STATES = ("new", "empty", "user", "foreign", "linked-media", "linked-rows", "file", "under-file", "blank",
              "pipe-report", "stale-lock")


def _value(good):
    """Mostly a good value (a strategy), else one of the edges."""
    return st.one_of(*[good] * 8, st.sampled_from(SUITE_EDGES))


@st.composite
def suite_texts(draw):
    """A suite file: mostly well formed, with values drawn from the edges of every range."""
    if draw(st.integers(0, 9)) == 0:  # any text at all
        return draw(st.text(alphabet=st.sampled_from(list("ab:{}[],-!&*|>'\"\n\t #%@.01")), max_size=60))
    small = st.sampled_from(["1", "2", "3"])
    cases = []
    for _ in range(draw(st.sampled_from([1, 1, 2, 3, 0]))):
        kind = draw(st.sampled_from(["example", "shapes", "image", "outline", "part"] * 3 + ["junk"]))
        if kind == "part":
            noise = draw(st.sampled_from(["", ", camera_noise: {pixel_sigma: 2.0}",
                                          f", camera_noise: {{blur_sigma: {draw(_value(small))}}}",
                                          ", camera_noise: {wobble: 1}"]))
            cases.append(f"{{part: {draw(st.sampled_from(['part1', 'square-1'] * 4 + ['nope']))}, "
                         f"poses: {draw(_value(small))}{noise}}}")
        elif kind == "example":
            setting = draw(st.sampled_from(["spacing: ", "finger_radius: ", "fingers: "] * 3 + ["sparkle: "]))
            good = st.sampled_from(["1.0e-3", "1.5e-3"]) if "fingers" not in setting else small
            cases.append(f"{{example: {draw(st.sampled_from(['disc', 'square-1', 'triangle'] * 3 + ['nope', '[1]']))}, "
                         f"settings: {{{setting}{draw(_value(good))}}}}}")
        elif kind == "shapes":
            cases.append(f"{{shapes: {{generator: {draw(st.sampled_from(['random-notched'] * 6 + ['blobs']))}, "
                         f"count: {draw(_value(small))}}}}}")
        elif kind == "image":
            cases.append(f"{{image: {draw(st.sampled_from(SUITE_FILES[:1] * 8 + SUITE_FILES[2:]))}, "
                         f"pixel_size: {draw(_value(st.just('1.0e-4')))}}}")
        elif kind == "outline":
            cases.append(f"{{outline: {draw(st.sampled_from(SUITE_FILES[1:2] * 8 + SUITE_FILES[2:]))}, "
                         f"units: {draw(st.sampled_from(['mm'] * 6 + ['in', 'ft']))}}}")
        else:
            cases.append(draw(st.sampled_from(SUITE_EDGES)))
    lines = [f"cases: [{', '.join(cases)}]"]
    for key in draw(st.lists(st.sampled_from(["name", "seed", "verification", "media", "defaults", "junk"]),
                             max_size=3, unique=True)):
        value = {"name": _value(st.just("nightly")), "seed": _value(st.just("7")), "media": _value(small),
                 "verification": st.sampled_from(["planar", "none", "full", "x"]),
                 "defaults": st.builds("{{spacing: {}}}".format, _value(st.just("1.0e-3")))}.get(key, small)
        lines.append(f"{key}: {draw(value)}")
    return "\n".join(draw(st.permutations(lines)))


def _prepare_inputs(root: Path) -> Path:
    """The suite's folder with its input files (and files outside it); returns the folder."""
    from drakegrasp.catalog import get_example
    from drakegrasp.geometry.outline_files import write_svg
    from drakegrasp.vision.render import render_shape

    suites = root / "suites"
    suites.mkdir()
    example = get_example("square-2")
    cv2.imwrite(str(suites / "part.png"), render_shape(example.shape, example.render_pixel_size).image)
    cv2.imwrite(str(suites / "dark.png"), np.zeros((40, 40), np.uint8))
    cv2.imwrite(str(root / "outside.png"), np.zeros((40, 40), np.uint8))
    write_svg(get_example("square-1").shape, suites / "square.svg")
    os.mkfifo(suites / "pipe.png")
    os.symlink(root / "outside.png", suites / "link.png")
    (root / "victim").mkdir()
    (root / "victim" / "a.txt").write_text("the user's, outside the suite's folder")
    return suites


def _prepare_out(root: Path, state: str) -> str:
    """The --out of ``state``: new, empty, holding the user's files, another suite's results
    (made by the stand-ins), a linked media folder or rows file, a file, under a file, or ''."""
    from suite_support import use_stand_ins

    out = root / "out"
    if state in ("new", "blank"):
        return "" if state == "blank" else str(out)
    if state in ("file", "under-file"):
        out.write_text("a file of the user's")
        return str(out / "sub") if state == "under-file" else str(out)
    out.mkdir()
    (out / "notes.txt").write_text("the user's notes")
    (out / MEDIA_FOLDER).mkdir()
    (out / MEDIA_FOLDER / "mine").mkdir()
    (out / MEDIA_FOLDER / "mine" / "media.json").write_text("{}")
    if state == "user":
        (out / "report.html").write_text("the user's page")
    elif state == "foreign":
        other = root / "other.yaml"
        other.write_text("name: other\nmedia: 1\ncases: [{example: square-1}]")
        with pytest.MonkeyPatch.context() as patch, contextlib.redirect_stdout(io.StringIO()):
            use_stand_ins(patch)
            assert main(["suite", str(other), "--out", str(out), "--no-progress"]) == 0
    elif state == "linked-media":
        os.rename(out / MEDIA_FOLDER, root / "media-was")
        os.symlink(root / "victim", out / MEDIA_FOLDER)
    elif state == "linked-rows":
        os.symlink(root / "victim" / "a.txt", out / "results.jsonl")
    elif state == "pipe-report":  # a pipe where the report goes: never opened (it would wait for a reader)
        os.mkfifo(out / "report.html")
    elif state == "stale-lock":  # the lock of a suite that was killed: nobody holds it
        (out / ".drakegrasp-suite.lock").write_text("999999\n")
    return str(out)


MEDIA_FOLDER = "media"
#: The files a suite writes into its folder (and its manifest).
OUTPUT_NAMES = ("results.jsonl", "timings.jsonl", "report.json", "report.html", ".drakegrasp-suite.json")


@given(text=suite_texts(), state=st.sampled_from(OUT_STATES),
       flags=st.lists(st.sampled_from([["--resume"], ["--overwrite"], ["--only", "000-0000"], ["--no-media"]] * 3
                                      + [["--workers", "2"], ["--workers", "100000"], ["--data-root", "ROOT"],
                                         ["--scheduler", "tcp://127.0.0.1:1"], ["--scheduler", "not a url"]]),
                      max_size=2))
def test_any_suite_and_output_folder_give_a_result_or_one_line_and_lose_nothing(text, state, flags):
    from suite_support import folder_state, use_stand_ins

    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        suites = _prepare_inputs(root)
        (suites / "s.yaml").write_text(text)
        out = _prepare_out(root, state)
        argv = ["suite", str(suites / "s.yaml"), "--out", out, "--no-progress",
                *[str(root) if x == "ROOT" else x for group in flags for x in group]]
        before = folder_state(root)
        with pytest.MonkeyPatch.context() as patch:
            use_stand_ins(patch)
            code = check_contract(argv)
        after = folder_state(root)
        if code == 2:
            assert after == before, argv  # refused: nothing written at all
        replaceable = {"out/.drakegrasp-suite.lock"}  # held by each suite in turn
        if ["--overwrite"] in flags:  # outputs of another suite, or files of their names: replaced
            replaceable |= {p for p in before if p.startswith("out/") and not p.startswith("out/media/mine")
                            and p.split("/")[1] in OUTPUT_NAMES + ("media",)}
        for path, digest in before.items():  # everything else there was is there, unchanged
            if path not in replaceable:
                assert after.get(path) == digest, (argv, path)
