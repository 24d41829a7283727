"""Regenerate the palm camera test images of this folder (needs Drake: ``pydrake``).

    .venv/bin/python tests/data/vision/make_images.py            # every image
    .venv/bin/python tests/data/vision/make_images.py part1-a    # only those named

For every case below, builds the Drake station of the scenario, renders the palm camera's
first image and writes, under the case's name:

- ``NAME.png``: the grey image (8-bit, lossless), as the camera delivered it (rows not
  reversed: the image a user would pass to ``drakegrasp plan NAME.png``);
- ``NAME.depth.npz`` (parts only): the depth image, metres along the optical axis,
  float32 as Drake rendered it (``np.load(...)["depth"]``);
- ``NAME.json``: the metadata: scenario, intrinsics (pixels), X_TC and X_TP (4 x 4, T the
  table frame), the part's height, the camera's height above the part's top, the
  ``drakegrasp plan`` flags of the image, and whether the case is held out from tuning.

Cases marked held out were not used to choose anything: no parameter, margin or tolerance of
the fast vision was set by looking at them (its one measured margin, the single-precision
error behind ``fast_trace.CLASSIFY_MARGIN``, came from part1-a). The fast vision has no tuned
parameters (it reproduces the readable one), and every case, held out or not, was among the
images it was checked against while it was written; the tests treat them all alike.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

#: (name, scenario YAML, held out). The real parts in three poses each (the first one the
#: pose of ``models/scenarios.yaml`` where it names one), and the numerical examples and
#: the plate with holes once each, near the camera (seed 1, as in the README's known limits).
CASES = (
    ("part1-a", "part: part1\npose: {x: 0.01, y: -0.005, yaw: 0.4}", False),
    ("part1-b", "part: part1\npose: {x: -0.02, y: 0.012, yaw: -1.1}", False),
    ("part1-c", "part: part1\npose: {x: 0.004, y: 0.02, yaw: 2.6}", True),
    ("part2-a", "part: part2\npose: {x: -0.005, y: 0.008, yaw: 0.9}", False),
    ("part2-b", "part: part2\npose: {x: 0.015, y: -0.01, yaw: -2.2}", False),
    ("part2-c", "part: part2\npose: {x: -0.012, y: -0.018, yaw: 0.15}", True),
    ("part3-a", "part: part3\npose: {x: -0.01, y: 0.01, yaw: -0.3}", False),
    ("part3-b", "part: part3\npose: {x: 0.02, y: 0.004, yaw: 1.7}", False),
    ("part3-c", "part: part3\npose: {x: -0.006, y: -0.014, yaw: -2.8}", True),
    ("triangle", "part: triangle\nseed: 1", False),
    ("square-1", "part: square-1\nseed: 1", False),
    ("square-2", "part: square-2\nseed: 1", False),
    ("square-3", "part: square-3\nseed: 1", True),
    ("square-plain", "part: square-plain\nseed: 1", False),
    ("disc", "part: disc\nseed: 1", False),
    ("plate-holes", "part: plate-holes\nseed: 1", True),
)


def plan_flags(meta: dict) -> list[str]:
    """``drakegrasp plan`` flags that map the image onto the plane of the part's top, with the
    part's own spacing, path displacement and finger radius (the paper's settings for the real
    parts)."""
    k = meta["intrinsics"]
    return ["--intrinsics", *(repr(k[name]) for name in ("fx", "fy", "cx", "cy")),
            "--camera-height", repr(meta["camera_height_above_top"]),
            "--spacing", repr(meta["spacing"]), "--delta-g", repr(meta["path_displacement"]),
            "--finger-radius", repr(meta["finger_radius"])]


def make_case(name: str, scenario_yaml: str, held_out: bool) -> dict:
    import cv2

    from drakegrasp.catalog import get_example, is_real_part
    from drakegrasp.cell import load_scenario, make_station
    from drakegrasp.cell.camera import view_of

    view = view_of(make_station(load_scenario(data=scenario_yaml)))
    image = view.image
    example = get_example(view.part)
    real = is_real_part(view.part)
    meta = {
        "name": name, "part": view.part, "scenario": scenario_yaml, "held_out": held_out,
        "intrinsics": image.intrinsics.to_dict(), "X_TC": image.X_TC.tolist(), "X_TP": view.X_TP.tolist(),
        "part_height": view.part_height,
        "camera_height_above_top": float(image.X_TC[2, 3] - view.part_height),
        "spacing": example.spacing, "path_displacement": example.path_displacement,
        # the paper's fingertips on the real parts (as the benchmark's command line uses them)
        "finger_radius": 3.3e-3 if real else example.finger_radius,
        "image": f"{name}.png", "depth": f"{name}.depth.npz" if real else None,
    }
    meta["plan_flags"] = plan_flags(meta)
    if not cv2.imwrite(str(HERE / meta["image"]), image.gray, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise OSError(f"could not write {meta['image']}")
    if meta["depth"]:
        np.savez_compressed(HERE / meta["depth"], depth=np.asarray(image.depth, np.float32))
    (HERE / f"{name}.json").write_text(json.dumps(meta, indent=1) + "\n")
    return meta


def main(names: list[str]) -> int:
    unknown = sorted(set(names) - {case[0] for case in CASES})
    if unknown:
        print(f"unknown case(s): {unknown}", file=sys.stderr)
        return 2
    for name, scenario_yaml, held_out in CASES:
        if not names or name in names:
            meta = make_case(name, scenario_yaml, held_out)
            print(f"{name}: {meta['part']}, camera {meta['camera_height_above_top']:.4f} m above its top")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
