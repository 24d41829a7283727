"""Regenerate the palm camera test images of this folder (needs Drake: ``pydrake``).

    .venv/bin/python tests/data/vision/make_images.py            # every image
    .venv/bin/python tests/data/vision/make_images.py part1-a    # only those named

For every case of ``drakegrasp.benchmarks.images.CASES`` (the table the vision and pipeline
benchmarks render from), builds the Drake station of the scenario, renders the palm camera's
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

from drakegrasp.benchmarks.images import CASES, names, palm_image

HERE = Path(__file__).resolve().parent


def make_case(name: str) -> dict:
    """Render image ``name`` in its station and write its files here; its metadata."""
    import cv2

    meta = palm_image(name)
    grey, depth = meta.pop("grey"), meta.pop("depth_image", None)
    meta["image"], meta["depth"] = f"{name}.png", f"{name}.depth.npz" if depth is not None else None
    if not cv2.imwrite(str(HERE / meta["image"]), grey, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise OSError(f"could not write {meta['image']}")
    if depth is not None:
        np.savez_compressed(HERE / meta["depth"], depth=np.asarray(depth, np.float32))
    (HERE / f"{name}.json").write_text(json.dumps(meta, indent=1) + "\n")
    return meta


def main(wanted: list[str]) -> int:
    unknown = sorted(set(wanted) - set(names()))
    if unknown:
        print(f"unknown case(s): {unknown}", file=sys.stderr)
        return 2
    for name, _, _ in CASES:
        if not wanted or name in wanted:
            meta = make_case(name)
            print(f"{name}: {meta['part']}, camera {meta['camera_height_above_top']:.4f} m above its top")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
