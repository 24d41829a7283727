"""Images in, a clean binary mask of the part out (method.md 1.1)."""

from __future__ import annotations

import os
import re

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.errors import ImageError

#: Smallest image side (pixels) that can hold a part with a border of table.
MIN_IMAGE_SIDE_PX = 8
#: Most pixels of an image file read (a 10000 x 10000 image; the largest cameras' are about
#: 1e8): judged from the file's header before it is decoded, so that a small file that declares
#: a huge image (a PNG of 60000 x 60000 zeros is a few kilobytes) is refused at once.
MAX_IMAGE_PIXELS = 100_000_000


def image_size(path: str):
    """(width, height) that the image file's header declares, or None if Pillow (matplotlib's
    own) does not know the format (OpenCV reads more)."""
    import warnings

    try:
        from PIL import Image, UnidentifiedImageError
    except ImportError:  # pragma: no cover - a dependency of matplotlib
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Pillow's DecompressionBombWarning: the bound is ours
        try:
            with Image.open(path) as image:
                return tuple(image.size)
        except Image.DecompressionBombError as error:  # beyond twice Pillow's own limit: (pixels, 1)
            found = re.search(r"\d+", str(error))
            return (int(found[0]) if found else MAX_IMAGE_PIXELS + 1, 1)
        except (UnidentifiedImageError, OSError, ValueError, SyntaxError):
            return None


def check_image_size(path: str) -> None:
    """An ImageError if the image file declares more than ``MAX_IMAGE_PIXELS`` pixels."""
    size = image_size(path)
    if size is not None and size[0] * size[1] > MAX_IMAGE_PIXELS:
        shown = f"{size[0]} x {size[1]} pixels" if size[1] > 1 else f"{size[0]} pixels"
        raise ImageError(f"image file {path!r} declares {shown}, more than the {MAX_IMAGE_PIXELS} "
                         "an image may have")


def load_image(path: str, depth: bool = False) -> np.ndarray:
    """Read an image file: grey levels (uint8) or, with ``depth``, distances in metres (float).

    Depth files are ``.npy`` arrays in metres or 16-bit PNGs in millimetres
    (Drake's ImageDepth16U convention).
    """
    import cv2

    if not os.path.exists(path):
        raise ImageError(f"image file not found: {path!r}")
    if not os.path.isfile(path) or not os.access(path, os.R_OK):
        raise ImageError(f"image file is not a readable file: {path!r}")
    if depth and path.lower().endswith(".npy"):
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as error:
            raise ImageError(f"not a depth array: {path!r} ({error})") from None
        return np.asarray(data, dtype=float)
    check_image_size(path)
    try:
        image = cv2.imread(path, cv2.IMREAD_UNCHANGED if depth else cv2.IMREAD_GRAYSCALE)
    except cv2.error as error:  # a header Pillow does not read that OpenCV's own limits refuse
        reason = str(error).strip().splitlines()[-1] if str(error).strip() else "cv2.error"
        raise ImageError(f"cannot decode the image file {path!r}: {reason}") from None
    if image is None:
        raise ImageError(f"not an image (or an unsupported format): {path!r}")
    if depth:
        if image.ndim != 2:
            raise ImageError(f"depth image must have one channel, got shape {image.shape} in {path!r}")
        scale = 1e-3 if image.dtype == np.uint16 else 1.0
        return image.astype(float) * scale
    return image


def _check_image(image: np.ndarray, what: str) -> np.ndarray:
    image = np.asarray(image)
    if image.ndim == 3 and image.shape[2] in (3, 4):
        image = image[..., :3].mean(axis=2)
    if image.ndim != 2:
        raise ImageError(f"{what} must be a 2D array (or colour image), got shape {image.shape}")
    if min(image.shape) < MIN_IMAGE_SIDE_PX:
        raise ImageError(f"{what} of {image.shape[1]}x{image.shape[0]} pixels is too small to hold a part")
    return image


def grey_mask(image: np.ndarray, params: VisionParams) -> np.ndarray:
    """Part pixels of a light part on a dark table: Otsu's threshold unless a level is given."""
    import cv2

    image = _check_image(image, "image")
    grey = image if image.dtype == np.uint8 else np.clip(np.rint(image), 0, 255).astype(np.uint8)
    if params.threshold_level is None:
        if int(grey.max()) == int(grey.min()):
            raise ImageError(f"image has a single grey level ({int(grey.max())}): no part to separate")
        level, _ = cv2.threshold(grey, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    else:
        level = params.threshold_level
    return _clean(grey > level, params)


def depth_mask(depth: np.ndarray, params: VisionParams, table_depth: float | None = None) -> np.ndarray:
    """Part pixels of a depth image: nearer than the table by more than ``depth_threshold``.

    ``table_depth`` (m) is the camera's distance to the table; by default the
    median of the finite depths (the table fills most of a top-down view).
    """
    depth = _check_image(np.asarray(depth, float), "depth image")
    finite = np.isfinite(depth) & (depth > 0)
    if not finite.any():
        raise ImageError("depth image has no valid (finite, positive) depth")
    table = float(np.median(depth[finite])) if table_depth is None else float(table_depth)
    return _clean(finite & (depth < table - params.depth_threshold), params)


def _clean(mask: np.ndarray, params: VisionParams) -> np.ndarray:
    """Opening and closing against speckle, then the largest part region with its holes
    (holes smaller than ``min_region_area_px`` are filled)."""
    import cv2

    m = mask.astype(np.uint8)
    r = params.morphology_radius_px
    if r > 0:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, kernel)
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, kernel)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    if n <= 1 or stats[1:, cv2.CC_STAT_AREA].max() < params.min_region_area_px:
        raise ImageError("no part found in the image (nothing separates from the table)")
    part = labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if part[0, :].any() or part[-1, :].any() or part[:, 0].any() or part[:, -1].any():
        raise ImageError("the part touches the image border: its outside edge is not fully visible")
    n, labels, stats, _ = cv2.connectedComponentsWithStats((~part).astype(np.uint8), connectivity=4)
    background = labels[0, 0]
    for label in range(n):
        if label != background and stats[label, cv2.CC_STAT_AREA] < params.min_region_area_px:
            part[labels == label] = True
    return part


def coverage(image: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """How much of each pixel the part covers, in [0, 1], for sub-pixel edge tracing.

    A camera pixel integrates light over its area, so at an edge its grey level lies
    between the table's and the part's: (grey - table) / (part - table), with the two
    levels the medians away from the edge. Only the one-pixel band around the cleaned
    mask keeps its grey value; inside it is 1 and outside 0, so specks stay removed.
    """
    import cv2

    grey = np.asarray(image, float)
    if grey.ndim == 3:
        grey = grey[..., :3].mean(axis=2)
    m = mask.astype(np.uint8)
    kernel = np.ones((3, 3), np.uint8)
    inner, outer = cv2.erode(m, kernel).astype(bool), cv2.dilate(m, kernel).astype(bool)
    far_in = cv2.erode(m, kernel, iterations=2).astype(bool)
    far_out = ~cv2.dilate(m, kernel, iterations=2).astype(bool)
    if not far_in.any() or not far_out.any():
        return mask.astype(float)
    table, part = float(np.median(grey[far_out])), float(np.median(grey[far_in]))
    if part - table <= 0:
        return mask.astype(float)
    soft = np.clip((grey - table) / (part - table), 0.0, 1.0)
    return np.where(inner, 1.0, np.where(outer, soft, 0.0))
