"""Suite files: every field checked, unknown keys refused, runs expanded with their own seeds."""

from __future__ import annotations

import pytest

from drakegrasp.errors import DrakeGraspError
from drakegrasp.suites.shapes import random_notched
from drakegrasp.suites.spec import load_suite, only, run_seed

GOOD = """
name: nightly
seed: 7
verification: planar
defaults: {spacing: 1.0e-3, delta_g: 1.0e-3}
cases:
  - part: part1
    poses: 3
    camera_noise: {pixel_sigma: 2.0, yaw_error: 0.01}
  - example: square-2
    settings: {finger_radius: 1.5e-3}
  - shapes: {generator: random-notched, count: 4}
"""


def write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_a_suite_expands_into_runs_with_seeds_of_their_own(tmp_path):
    spec = load_suite(write(tmp_path, GOOD))
    assert spec.name == "nightly" and len(spec.runs) == 3 + 1 + 4
    assert [r.id for r in spec.runs][:4] == ["000-0000", "000-0001", "000-0002", "001-0000"]
    assert len({r.seed for r in spec.runs}) == len(spec.runs)
    assert spec.runs[0].camera_noise == {"pixel_sigma": 2.0, "yaw_error": 0.01}
    assert spec.runs[3].settings == {"spacing": 1e-3, "delta_g": 1e-3, "finger_radius": 1.5e-3}
    # a run's seed depends on the suite's seed, its case and its index only
    assert spec.runs[1].seed == run_seed(7, 0, 1) != run_seed(8, 0, 1)
    again = load_suite(write(tmp_path, GOOD.replace("poses: 3", "poses: 5"), "t.yaml"))
    assert [r.seed for r in again.runs[:3]] == [r.seed for r in spec.runs[:3]]
    assert only(spec, "001-0000")[0].target == "square-2"


@pytest.mark.parametrize("text, needle", [
    ("name: x\ncases: []", "cases"),
    ("cases: [{part: nope}]", "'nope'"),
    ("cases: [{part: part1, poses: 0}]", "poses"),
    ("cases: [{part: part1, poses: 2.5}]", "poses"),
    ("cases: [{part: part1, colour: red}]", "colour"),
    ("cases: [{part: part1, camera_noise: {pixel_sigma: .nan}}]", "pixel_sigma"),
    ("cases: [{part: part1, camera_noise: {wobble: 1}}]", "wobble"),
    ("cases: [{part: part1, example: disc}]", "exactly one"),
    ("cases: [{image: missing.png, pixel_size: 1e-4}]", "missing.png"),
    ("cases: [{shapes: {generator: blobs}}]", "blobs"),
    ("cases: [{shapes: {generator: random-notched, count: 10000000}}]", "count"),
    ("verification: full\ncases: [{shapes: {generator: random-notched, count: 2}}]", "not shapes cases"),
    ("verification: fuller\ncases: [{example: disc}]", "fuller"),
    ("seed: -1\ncases: [{example: disc}]", "seed"),
    ("defaults: {spacing: -1}\ncases: [{example: disc}]", "spacing"),
    ("defaults: {sparkle: 1}\ncases: [{example: disc}]", "sparkle"),
    ("extra: 1\ncases: [{example: disc}]", "extra"),
    ("defaults: []\ncases: [{example: disc}]", "defaults must be a mapping"),
    ("defaults: 0\ncases: [{example: disc}]", "defaults must be a mapping"),
    ("cases: [{part: part1, camera_noise: []}]", "camera_noise must be a mapping"),
    ("cases: [{example: disc, settings: false}]", "settings must be a mapping"),
    ("cases: {{{", "YAML"),
    ("- just a list", "mapping"),
])
def test_every_bad_field_is_one_error_naming_it(tmp_path, text, needle):
    with pytest.raises(DrakeGraspError) as caught:
        load_suite(write(tmp_path, text))
    assert needle in str(caught.value) and "\n" not in str(caught.value)


def test_numbers_in_exponent_form_are_numbers_as_on_the_command_line(tmp_path):
    # YAML 1.1 (PyYAML) reads 1e-3 as the text "1e-3"; a suite reads it as the command line does
    spec = load_suite(write(tmp_path, "defaults: {spacing: 1e-3, delta_g: 2E-3}\n"
                                      "cases: [{example: disc, settings: {weights: [5e-1, 0.5], finger_radius: +1.5e-3}}]"))
    assert spec.runs[0].settings == {"spacing": 1e-3, "delta_g": 2e-3, "weights": [0.5, 0.5], "finger_radius": 1.5e-3}
    for text in ("-1e-3", "-5E+2", "-.5e1"):  # negative: refused as a number out of range, not as text
        with pytest.raises(DrakeGraspError) as caught:
            load_suite(write(tmp_path, f"defaults: {{spacing: {text}}}\ncases: [{{example: disc}}]"))
        assert "must be from" in str(caught.value) and "spacing" in str(caught.value), text
    with pytest.raises(DrakeGraspError, match="finite"):
        load_suite(write(tmp_path, "defaults: {spacing: 1e400}\ncases: [{example: disc}]"))


def test_an_unknown_run_and_a_missing_file_are_named(tmp_path):
    spec = load_suite(write(tmp_path, GOOD))
    with pytest.raises(DrakeGraspError, match="999-0000"):
        only(spec, "999-0000")
    with pytest.raises(DrakeGraspError, match="nowhere.yaml"):
        load_suite(str(tmp_path / "nowhere.yaml"))


def test_generated_shapes_are_valid_and_repeat_with_their_seed():
    shapes = [random_notched(seed) for seed in range(40)]
    assert random_notched(11).shape == shapes[11].shape
    assert len({s.shape for s in shapes}) == 40
    assert sum(len(s.shape.holes) > 0 for s in shapes) > 5


def test_a_full_suite_takes_parts_and_examples_with_their_camera_errors(tmp_path):
    text = "verification: full\ncases:\n  - part: part2\n    poses: 2\n    camera_noise: {xy_error: 0.001}\n" \
           "  - example: square-1\n"
    spec = load_suite(write(tmp_path, text))
    assert [r.verification for r in spec.runs] == ["full"] * 3
    assert [r.kind for r in spec.runs] == ["part", "part", "example"]
    assert spec.runs[0].camera_noise == {"xy_error": 0.001} and spec.runs[0].seed != spec.runs[1].seed
