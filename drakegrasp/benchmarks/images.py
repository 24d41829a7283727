"""The palm camera images the vision and pipeline benchmarks time: rendered on the fly, or read.

By default each image is rendered when a benchmark asks for it, from the catalog shape in the
Drake station (the first image of the palm camera, as ``tests/data/vision/make_images.py``
renders the tests' stored images), so an installed package needs no data files. A folder of
stored images in that folder's format (``NAME.json`` beside ``NAME.png`` and, for the parts,
``NAME.depth.npz``) can be read instead (``folder=``), which needs no Drake.

An image is a dict: its metadata (the fields of ``make_images.py``: name, part, scenario,
held_out, intrinsics in pixels, X_TC and X_TP as 4 x 4 lists with T the table frame,
part_height and camera_height_above_top in m, spacing, path_displacement and finger_radius in
m, plan_flags) with ``grey`` (uint8, rows as the camera gave them) and, for the parts,
``depth_image`` (float32, metres along +Z_C).
"""

from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Optional

import numpy as np

#: (name, scenario YAML, held out) of every image, as the tests' stored images were made: the real
#: parts in three poses each, the numerical examples and the plate with holes once each (seed 1).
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
#: The fingertip whose radius the real parts' ``plan_flags`` give (the paper's; see make_images.py).
REAL_PART_FINGERTIP = "grooved"


def names() -> list[str]:
    """Every image's name, in ``CASES`` order."""
    return [name for name, _, _ in CASES]


def plan_flags(meta: dict) -> list[str]:
    """``drakegrasp plan`` flags that map the image onto the plane of the part's top, with the
    part's own spacing, path displacement and finger radius."""
    k = meta["intrinsics"]
    return ["--intrinsics", *(repr(k[key]) for key in ("fx", "fy", "cx", "cy")),
            "--camera-height", repr(meta["camera_height_above_top"]),
            "--spacing", repr(meta["spacing"]), "--delta-g", repr(meta["path_displacement"]),
            "--finger-radius", repr(meta["finger_radius"])]


@lru_cache(maxsize=None)
def _rendered(name: str) -> dict:
    from drakegrasp.catalog import get_example, is_real_part
    from drakegrasp.cell import load_scenario, make_station
    from drakegrasp.cell.camera import view_of
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.hardware.fingertips import FINGERTIP_RADIUS

    cases = {case[0]: case for case in CASES}
    if name not in cases:
        raise InvalidParameterError(f"no palm camera image {name!r}; one of {names()}")
    _, scenario_yaml, held_out = cases[name]
    view = view_of(make_station(load_scenario(data=scenario_yaml)))
    image = view.image
    example = get_example(view.part)
    real = is_real_part(view.part)
    meta = {
        "name": name, "part": view.part, "scenario": scenario_yaml, "held_out": held_out,
        "intrinsics": image.intrinsics.to_dict(), "X_TC": image.X_TC.tolist(), "X_TP": view.X_TP.tolist(),
        "part_height": view.part_height, "camera_height_above_top": float(image.X_TC[2, 3] - view.part_height),
        "spacing": example.spacing, "path_displacement": example.path_displacement,
        "finger_radius": FINGERTIP_RADIUS[REAL_PART_FINGERTIP] if real else example.finger_radius,
    }
    meta["plan_flags"] = plan_flags(meta)
    meta["grey"] = np.ascontiguousarray(image.gray)
    if real:
        meta["depth_image"] = np.asarray(image.depth, np.float32)
    for array in (meta["grey"], meta.get("depth_image")):
        if array is not None:
            array.setflags(write=False)  # shared by every caller of this process
    return meta


def _stored(name: str, folder: Path) -> dict:
    import cv2

    from drakegrasp.errors import InvalidParameterError

    path = folder / f"{name}.json"
    if not path.is_file():
        raise InvalidParameterError(f"no stored image {name!r} ({path})")
    meta = json.loads(path.read_text())
    if not _is_image_metadata(meta):
        raise InvalidParameterError(f"{path} is not a stored palm camera image's metadata")
    meta["grey"] = cv2.imread(str(folder / meta["image"]), cv2.IMREAD_GRAYSCALE)
    if meta["grey"] is None:
        raise InvalidParameterError(f"cannot read {folder / meta['image']}")
    if meta.get("depth"):
        with np.load(folder / meta["depth"]) as data:
            meta["depth_image"] = np.asarray(data["depth"], dtype=np.float32)
    return meta


def palm_image(name: str, folder: Optional[Path] = None) -> dict:
    """Image ``name``: rendered in the station (None, the default; Drake), or read from ``folder``."""
    if folder is None:
        return dict(_rendered(name))
    return _stored(name, Path(folder))


def palm_images(folder: Optional[Path] = None) -> list[dict]:
    """Every image: each of ``CASES`` rendered, or every stored image of ``folder``, sorted by name."""
    if folder is None:
        return sorted((palm_image(name) for name in names()), key=lambda meta: meta["name"])
    paths = sorted(Path(folder).glob("*.json"))
    return [_stored(path.stem, Path(folder)) for path in paths if _is_image_metadata(json.loads(path.read_text()))]


def _is_image_metadata(meta) -> bool:
    return isinstance(meta, dict) and {"name", "image", "intrinsics", "plan_flags"} <= set(meta)


def write_image(meta: dict, folder: Path) -> str:
    """Write the grey image as ``folder/NAME.png`` (lossless) for a ``drakegrasp plan`` process; its path."""
    import cv2

    path = os.path.join(folder, f"{meta['name']}.png")
    if not cv2.imwrite(path, np.asarray(meta["grey"]), [cv2.IMWRITE_PNG_COMPRESSION, 1]):
        raise OSError(f"could not write {path}")
    return path
