"""The part's mask and pixel coverage (method.md 1.1), computed on a crop around the part.

The same mask and coverage as :func:`..mask.grey_mask` and :func:`..mask.coverage`, pixel
for pixel and to the last bit, but every step after the threshold runs on the bounding box
of the thresholded pixels, widened by :func:`crop_margin`: the opening and closing, the
connected components (the largest region, the holes it fills) and the coverage's band. The
margin is wide enough that no step can tell the crop from the whole image: each one reads at
most its own reach beyond the pixels it changes, and beyond the crop every pixel is table.
The coverage's two levels, medians over the whole image's table and the part's inside, are
found by counting the pixels at or below a level, a few levels tried (see
:func:`_median_by_counting`), instead of sorting a million pixels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.errors import ImageError
from drakegrasp.vision.filters import gaussian_radius
from drakegrasp.vision.mask import _check_image

#: Grey levels of an 8-bit image.
GREY_LEVELS = 256
#: Pixels of table kept around the part beyond what the steps reach (see :func:`crop_margin`).
CROP_SLACK_PX = 4
#: Step (pixels) of the subsample whose median is the first guess of each coverage level.
SUBSAMPLE_STEP = 16
#: Steps (3 x 3 erosions or dilations) from the part to where :func:`..mask.coverage` takes
#: its two levels (the medians of the part and of the table away from the edge).
COVERAGE_STEPS = 2


@dataclass(frozen=True)
class PartMask:
    """The cleaned part mask and its coverage on a crop of an image.

    ``mask`` (bool) holds the crop's pixels of the whole image's mask, rows ``row0`` to
    ``row0 + mask.shape[0]``, columns from ``col0``; ``shape`` is the image's. The coverage
    (the readable code's, or the mask as 0 and 1 without ``subpixel_edges``) is
    ``values[code]``: ``code`` (crop, integers) indexes ``values`` (floats), where code 0
    is 0.0 and every pixel outside the crop is 0. ``band`` (uint8 0/1) marks the pixels whose
    coverage may lie between 0 and 1: the mask dilated less the mask eroded (3 x 3).
    """

    mask: np.ndarray
    code: np.ndarray
    values: np.ndarray
    band: np.ndarray
    row0: int
    col0: int
    shape: tuple[int, int]

    @property
    def cover(self) -> np.ndarray:
        """The coverage on the crop."""
        return self.values[self.code]

    def full(self, crop: np.ndarray) -> np.ndarray:
        """A crop-sized array placed in an image-sized one, zero around it."""
        out = np.zeros(self.shape, dtype=crop.dtype)
        out[self.row0:self.row0 + crop.shape[0], self.col0:self.col0 + crop.shape[1]] = crop
        return out


def crop_margin(params: VisionParams) -> int:
    """Pixels of table kept around the thresholded pixels' bounding box. The opening and
    closing reach 2 r (r = ``morphology_radius_px``) and the part lies within r of the box;
    the coverage's levels are taken :data:`COVERAGE_STEPS` pixels out, and its band is one
    pixel out of the part. The sub-pixel tracer's isolines cross squares within the
    Gaussian's radius R plus one of the band, whose smoothed values read R further: with
    this margin nothing reads past the crop's edge where it is not the image's, and the
    smoothing there, mode reflect, reflects table (see :mod:`.fast_trace`)."""
    r = max(int(params.morphology_radius_px), 0)
    sigma = params.image_smoothing_px
    radius = gaussian_radius(sigma) if sigma > 0 else 0
    return 2 * r + max(2 * radius + 1, COVERAGE_STEPS) + CROP_SLACK_PX


def _crop_box(binary: np.ndarray, margin: int) -> tuple[int, int, int, int]:
    import cv2

    x, y, w, h = cv2.boundingRect(binary)
    if w == 0 or h == 0:
        raise ImageError("no part found in the image (nothing separates from the table)")
    height, width = binary.shape
    return max(y - margin, 0), min(y + h + margin, height), max(x - margin, 0), min(x + w + margin, width)


def _largest_region(m: np.ndarray, params: VisionParams):
    """The largest 8-connected region of ``m`` (uint8, crop) with the readable code's checks:
    its mask, bounding box (x, y, w, h) and hole borders (see :func:`_fill_small_holes`).

    One region whose border lies inside the crop (the usual case, told by the contour
    tracer, which follows 8-connected regions and 4-connected holes) needs no labelling;
    otherwise the regions are labelled and counted as :func:`..mask._clean` does (and the
    holes are labelled too: None).
    """
    import cv2

    x, y, w, h = cv2.boundingRect(m)
    inside = x > 0 and y > 0 and x + w < m.shape[1] and y + h < m.shape[0]
    contours, hierarchy = cv2.findContours(m, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE) if inside else ((), None)
    if len(contours) and int(np.count_nonzero(hierarchy[0, :, 3] == -1)) == 1:
        if cv2.countNonZero(m) < params.min_region_area_px:
            raise ImageError("no part found in the image (nothing separates from the table)")
        return m != 0, (x, y, w, h), [c for c, up in zip(contours, hierarchy[0, :, 3]) if up != -1]
    n, labels = cv2.connectedComponents(m, connectivity=8)
    areas = np.bincount(labels.ravel(), minlength=n)
    if n <= 1 or areas[1:].max() < params.min_region_area_px:
        raise ImageError("no part found in the image (nothing separates from the table)")
    part = labels == 1 + int(np.argmax(areas[1:]))
    return part, cv2.boundingRect(part.view(np.uint8)), None


def _fill_small_holes(part: np.ndarray, holes, params: VisionParams) -> np.ndarray:
    """Holes (4-connected table regions inside the part) smaller than ``min_region_area_px``
    filled. ``holes``: the contour tracer's hole borders (their first point is a part pixel
    with the hole to its right), each measured by a flood fill within its bounding box; or
    None to label the table regions instead."""
    import cv2

    if holes is None:
        n, labels = cv2.connectedComponents((~part).view(np.uint8), connectivity=4)
        if n <= 2:
            return part
        areas = np.bincount(labels.ravel(), minlength=n)
        small = areas < params.min_region_area_px
        small[0] = small[labels[0, 0]] = False  # the part itself; the table around it
        if small.any():
            part |= small[labels]
        return part
    for contour in holes:
        x, y, w, h = cv2.boundingRect(contour)
        sx, sy = int(contour[0, 0, 0]) + 1 - x, int(contour[0, 0, 1]) - y
        window = (~part[y:y + h, x:x + w]).view(np.uint8)  # a copy: the hole is 1 in it
        if not (0 <= sx < w and window[sy, sx] == 1):
            return _fill_small_holes(part, None, params)
        area, _, _, (fx, fy, fw, fh) = cv2.floodFill(window, None, (sx, sy), 2, flags=4)
        if fx < 1 or fy < 1 or fx + fw > w - 1 or fy + fh > h - 1:  # not inside its border: label instead
            return _fill_small_holes(part, None, params)
        if area < params.min_region_area_px:
            part[y:y + h, x:x + w] |= window == 2
    return part


def clean_crop(binary: np.ndarray, params: VisionParams) -> tuple[np.ndarray, int, int]:
    """:func:`..mask._clean` of a uint8 image (non-zero = part) on a crop: the crop's mask
    and the crop's first row and column."""
    import cv2

    r0, r1, c0, c1 = _crop_box(binary, crop_margin(params))
    m = binary[r0:r1, c0:c1]
    r = params.morphology_radius_px
    if r > 0:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, kernel)
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, kernel)
    else:
        m = np.ascontiguousarray(m)
    part, (x, y, w, h), holes = _largest_region(m, params)
    if c0 + x == 0 or r0 + y == 0 or c0 + x + w == binary.shape[1] or r0 + y + h == binary.shape[0]:
        raise ImageError("the part touches the image border: its outside edge is not fully visible")
    return _fill_small_holes(part, holes, params), r0, c0


def _binary_of_grey(grey: np.ndarray, params: VisionParams) -> np.ndarray:
    """grey > level as uint8 (255 = part), with Otsu's level unless one is given."""
    import cv2

    if params.threshold_level is None:
        _, binary = cv2.threshold(grey, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    else:  # an 8-bit grey g > level exactly when g > floor(level), which OpenCV compares
        _, binary = cv2.threshold(grey, float(params.threshold_level), 255, cv2.THRESH_BINARY)
    return binary


def grey_part_mask(image: np.ndarray, params: VisionParams) -> PartMask:
    """:func:`..mask.grey_mask` (and, with ``subpixel_edges``, :func:`..mask.coverage`) of an
    image, on a crop."""
    import cv2

    checked = _check_image(image, "image")
    grey = checked if checked.dtype == np.uint8 else np.clip(np.rint(checked), 0, 255).astype(np.uint8)
    grey = np.ascontiguousarray(grey)
    binary = _binary_of_grey(grey, params)
    if params.threshold_level is None and cv2.countNonZero(binary) in (0, binary.size):
        low, high, _, _ = cv2.minMaxLoc(grey)  # the readable code checks this first
        if int(low) == int(high):
            raise ImageError(f"image has a single grey level ({int(high)}): no part to separate")
    part, r0, c0 = clean_crop(binary, params)
    grey8 = grey if checked.dtype == np.uint8 else None  # a grey 8-bit image (not colour, not float)
    return coverage_crop(grey8, image, part, r0, c0, grey.shape, params.subpixel_edges)


def depth_part_mask(depth: np.ndarray, params: VisionParams, table_depth: float | None = None) -> PartMask:
    """:func:`..mask.depth_mask` on a crop (the threshold itself on the whole image)."""
    depth = _check_image(np.asarray(depth, float), "depth image")
    finite = np.isfinite(depth) & (depth > 0)
    if not finite.any():
        raise ImageError("depth image has no valid (finite, positive) depth")
    table = float(np.median(depth[finite])) if table_depth is None else float(table_depth)
    binary = (finite & (depth < table - params.depth_threshold)).view(np.uint8)
    part, r0, c0 = clean_crop(binary, params)
    return coverage_crop(None, None, part, r0, c0, depth.shape, subpixel=False)


def _median_by_counting(count_le, n: int, guess: int) -> float:
    """np.median of ``n`` grey levels (integers 0-255) given ``count_le(v)``, how many of them
    are <= v: the smallest level whose count reaches each middle rank, found by bisection
    that first tries ``guess`` (one or two counts when the guess is right)."""
    counts = {-1: 0, GREY_LEVELS - 1: n}

    def le(v: int) -> int:
        if v not in counts:
            counts[v] = int(count_le(v))
        return counts[v]

    levels = []
    for rank in ((n // 2,) if n % 2 else (n // 2 - 1, n // 2)):
        lo, hi = -1, GREY_LEVELS - 1  # le(lo) <= rank < le(hi)
        for probe in (guess, guess - 1):
            if lo < probe < hi:
                lo, hi = (lo, probe) if le(probe) > rank else (probe, hi)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (lo, mid) if le(mid) > rank else (mid, hi)
        levels.append(hi)
        guess = hi
    return float(levels[0]) if len(levels) == 1 else (float(levels[0]) + float(levels[1])) / 2.0


def _count_at_most(grey: np.ndarray, level: int, where: Optional[np.ndarray] = None) -> int:
    """How many pixels of ``grey`` (uint8) are <= ``level`` (among ``where``, uint8 0/1)."""
    import cv2

    _, at_most = cv2.threshold(grey, level, 1, cv2.THRESH_BINARY_INV)
    return cv2.countNonZero(at_most if where is None else cv2.bitwise_and(at_most, where))


def _guess(values: np.ndarray) -> int:
    return int(np.median(values)) if len(values) else GREY_LEVELS // 2


def coverage_crop(grey8: Optional[np.ndarray], image: Optional[np.ndarray], part: np.ndarray, r0: int, c0: int,
                  shape: tuple[int, int], subpixel: bool = True) -> PartMask:
    """:func:`..mask.coverage` of the whole image (``shape``) on the crop of ``part`` (rows
    from ``r0``, columns from ``c0``), as codes and values (see :class:`PartMask`).
    ``grey8`` is the image when it is a 2D 8-bit image, ``image`` the image as given.

    In an 8-bit image the coverage of a band pixel depends on its grey level alone: the code
    is the grey level (255 inside, whose coverage is 1, and 0 outside, whose coverage is 0)
    and there is a value per level; the two levels are found by counting the pixels at or
    below a level (see :func:`_median_by_counting`) where a median would sort the table.
    Other images (float, colour) keep the readable code's medians, a code per band pixel.
    Without ``subpixel`` (or where the readable code falls back to it) the coverage is the
    mask, code 1 being 1.0.
    """
    import cv2

    h, w = part.shape
    m = part.view(np.uint8)
    kernel = np.ones((3, 3), np.uint8)
    inner, outer = cv2.erode(m, kernel), cv2.dilate(m, kernel)
    band = outer - inner
    as_mask = PartMask(part, m.copy(), np.array([0.0, 1.0]), band, r0, c0, shape)
    if not subpixel:
        return as_mask
    far_in = cv2.erode(m, kernel, iterations=COVERAGE_STEPS)
    near = cv2.dilate(m, kernel, iterations=COVERAGE_STEPS)
    if grey8 is not None:
        crop = grey8[r0:r0 + h, c0:c0 + w]
        n_in, n_out = cv2.countNonZero(far_in), grey8.size - cv2.countNonZero(near)
        if n_in == 0 or n_out == 0:
            return as_mask
        sample = (slice(None, None, SUBSAMPLE_STEP), slice(None, None, SUBSAMPLE_STEP))
        table = _median_by_counting(lambda v: _count_at_most(grey8, v) - _count_at_most(crop, v, near), n_out,
                                    _guess(grey8[sample]))
        level = _median_by_counting(lambda v: _count_at_most(crop, v, far_in), n_in,
                                    _guess(crop[sample][far_in[sample].view(bool)]))
        if level - table <= 0:
            return as_mask
        values = np.clip((np.arange(GREY_LEVELS, dtype=np.float64) - table) / (level - table), 0.0, 1.0)
        code = cv2.max(cv2.bitwise_and(crop, crop, mask=outer), inner * np.uint8(GREY_LEVELS - 1))
        return PartMask(part, code, values, band, r0, c0, shape)
    grey = np.asarray(image, float)
    if grey.ndim == 3:
        grey = grey[..., :3].mean(axis=2)
    far_out = np.ones(grey.shape, dtype=bool)
    far_out[r0:r0 + h, c0:c0 + w] = ~near.view(bool)
    if not far_in.any() or not far_out.any():
        return as_mask
    crop = grey[r0:r0 + h, c0:c0 + w]
    table, level = float(np.median(grey[far_out])), float(np.median(crop[far_in.view(bool)]))
    if level - table <= 0:
        return as_mask
    rows, cols = np.nonzero(band)
    code = inner.astype(np.int64)  # 1 inside, band pixels numbered from 2
    code[rows, cols] = 2 + np.arange(len(rows))
    values = np.concatenate([[0.0, 1.0], np.clip((crop[rows, cols] - table) / (level - table), 0.0, 1.0)])
    return PartMask(part, code, values, band, r0, c0, shape)
