"""Sub-pixel borders of a part mask (method.md 1.2) without a loop over pixels or segments.

The same borders as :func:`..edges_from_mask.trace_borders`, point for point and to the last
bit: the level-1/2 isolines of the padded, Gaussian-smoothed coverage, as scikit-image's
``find_contours`` traces them (marching squares, its case table, its interpolation, its
orientation, its start points and its order of contours). Where it differs is how:

- which pixels lie above the level is read from OpenCV's smoothing in single precision,
  except within :data:`CLASSIFY_MARGIN` of the level, where the smoothed value is computed
  exactly (:func:`exact_smoothing`, scipy's operations in scipy's order, see
  :mod:`.filters`), as it is at every corner of a square an isoline crosses, where the
  isoline's points are interpolated;
- the squares' segments come from vectorized look-ups, and are chained into closed borders
  by pointer doubling instead of dictionaries.

scikit-image chains the segments in the order it finds them (squares in raster order, two
segments of a saddle in its table's order). Each point of an isoline starts one segment and
ends another, so every border is a cycle of segments; its contour is numbered by its first
segment found, and it starts where its last segment found ends (that segment closes it).
Where that does not hold, an isoline through a grid vertex (a point equal to its square's
corner) or one that leaves the array, :func:`trace_part` falls back to the readable tracer.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.vision.edges_from_mask import PAD_PX, trace_borders
from drakegrasp.vision.fast_mask import PartMask
from drakegrasp.vision.filters import gaussian_radius, gaussian_weights

#: The isoline traced: half coverage.
LEVEL = 0.5
#: Coverage (0 to 1) within which of the level a pixel's single-precision smoothed value does
#: not decide its side: there the exact value does. The single-precision value errs by at
#: most about 1e-6 (seven-tap sums of values in [0, 1] with weights summing to 1; measured
#: 1.3e-7 on the palm camera's images).
CLASSIFY_MARGIN = 1e-4
#: Fewest points (with the first repeated at the end) of a border that is kept, as in
#: :func:`..edges_from_mask.trace_borders`.
MIN_TRACED_POINTS = 4

# Edges of a square: top, bottom, left, right. Segments of each square case (bit 1: upper
# left above the level, 2: upper right, 4: lower left, 8: lower right), from edge to edge,
# with the part (the high values) on the right of the direction of travel; saddles 6 and 9
# have two segments, the low values connected across the saddle (scikit-image's default).
_T, _B, _L, _R = 0, 1, 2, 3
_NONE = -1
_FIRST = np.array([(_NONE, _NONE), (_T, _L), (_R, _T), (_R, _L), (_L, _B), (_T, _B), (_R, _T), (_R, _B),
                   (_B, _R), (_T, _L), (_B, _T), (_B, _L), (_L, _R), (_T, _R), (_L, _T), (_NONE, _NONE)])
_SECOND = np.full((16, 2), _NONE)
_SECOND[6], _SECOND[9] = (_L, _B), (_B, _R)


def _square_edges(r: np.ndarray, c: np.ndarray, edge: np.ndarray, width: int) -> np.ndarray:
    """Ids of the grid edges ``edge`` (codes above) of squares (r, c): 2 (r W + c) for the
    horizontal edge right of pixel (r, c), plus 1 for the vertical edge below it."""
    row = r + (edge == _B)
    col = c + (edge == _R)
    return 2 * (row * width + col) + (edge >= _L)


def _table(values: np.ndarray, dtype) -> np.ndarray:
    """``values`` as a 256-entry look-up table for OpenCV."""
    table = np.zeros(256, dtype=dtype)
    table[:len(values)] = values
    return table


def image_of(code: np.ndarray, values: np.ndarray, dtype=np.float64) -> np.ndarray:
    """``values[code]`` as an array of ``dtype`` (an OpenCV table look-up for 8-bit codes)."""
    import cv2

    if code.dtype == np.uint8:
        return cv2.LUT(code, _table(values, dtype))
    return values[code].astype(dtype)


def exact_smoothing(code: np.ndarray, values: np.ndarray, points: np.ndarray, sigma: float,
                    reflect: bool = True) -> np.ndarray:
    """scipy's ``gaussian_filter(values[code], sigma)`` (mode reflect) at the pixels ``points``
    (flat indices, increasing), to the last bit, reading only the pixels it needs. Without
    ``reflect`` the image is extended only where one of ``points`` lies within the radius of
    its edge (the caller knows it is table there, so that no extension is needed)."""
    mark = np.zeros(code.shape, dtype=np.uint8)
    mark.ravel()[points] = 1
    return smoothing_at_marks(code, values, mark, sigma, reflect)[1]


def smoothing_at_marks(code: np.ndarray, values: np.ndarray, mark: np.ndarray, sigma: float,
                       reflect: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """:func:`exact_smoothing` at the pixels where ``mark`` (uint8, the image's shape) is 1:
    their flat indices (increasing) and smoothed values."""
    import cv2

    radius = gaussian_radius(sigma)
    if radius == 0:
        points = np.flatnonzero(mark.view(bool))
        return points, values[code.ravel()[points]]
    weights = gaussian_weights(sigma, radius)[radius:]
    height, width = code.shape
    x, y, w, h = cv2.boundingRect(mark)
    if reflect or x < radius or y < radius or x + w > width - radius or y + h > height - radius:
        # read through the image extended as scipy extends it
        code, mark, grown = np.pad(code, radius, mode="symmetric"), np.pad(mark, radius), True
    else:
        grown = False
    src, step = code.ravel(), code.shape[1]
    # the first pass (along axis 0) where the second one reads it; a marked pixel's neighbours
    # along its row then follow it in ``wide``
    wide = np.flatnonzero(cv2.dilate(mark, np.ones((1, 2 * radius + 1), np.uint8)).view(bool))
    first = values[src[wide]] * weights[0]
    for j in range(radius, 0, -1):
        first += (values[src[wide - j * step]] + values[src[wide + j * step]]) * weights[j]
    at = np.flatnonzero(mark.ravel()[wide])
    out = first[at] * weights[0]
    for j in range(radius, 0, -1):
        out += (first[at - j] + first[at + j]) * weights[j]
    points = wide[at]
    if grown:  # back to the image's own flat indices
        rows, cols = np.divmod(points, step)
        points = (rows - radius) * width + (cols - radius)
    return points, out


def above_level(code: np.ndarray, values: np.ndarray, sigma: float, reflect: bool) -> np.ndarray:
    """Where scipy's ``gaussian_filter(values[code], sigma)`` exceeds :data:`LEVEL` (bool)."""
    import cv2

    radius = gaussian_radius(sigma)
    if radius == 0:
        return image_of(code, values > LEVEL, np.uint8).view(bool)
    kernel = gaussian_weights(sigma, radius).astype(np.float32)
    approx = cv2.sepFilter2D(image_of(code, values, np.float32), cv2.CV_32F, kernel, kernel,
                             borderType=cv2.BORDER_REFLECT)
    high = approx > LEVEL
    unsure = cv2.inRange(approx, LEVEL - CLASSIFY_MARGIN, LEVEL + CLASSIFY_MARGIN)
    if cv2.countNonZero(unsure):
        points = np.flatnonzero(unsure.view(bool))
        high.ravel()[points] = exact_smoothing(code, values, points, sigma, reflect) > LEVEL
    return high


def _cycles(nxt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For a permutation ``nxt`` (segment -> the segment that continues it), each segment's
    cycle's first and last segment (the smallest and largest index)."""
    first, last, jump = np.arange(len(nxt)), np.arange(len(nxt)), nxt.copy()
    span = 1
    while span < len(nxt):
        first = np.minimum(first, first[jump])
        last = np.maximum(last, last[jump])
        jump = jump[jump]
        span *= 2
    return first, last


def _steps_to(nxt: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Steps from each segment along ``nxt`` to its cycle's ``end`` segment (list ranking)."""
    n = len(nxt)
    is_end = end == np.arange(n)
    steps = np.where(is_end, 0, 1)
    jump = np.where(is_end, np.arange(n), nxt)
    span = 1
    while span < n:
        steps = steps + steps[jump]
        jump = jump[jump]
        span *= 2
    return steps


def crossed_squares(high: np.ndarray) -> np.ndarray:
    """Flat indices (increasing) of the upper left pixels of the squares whose corners do not
    all lie on one side of the level."""
    w = high.shape[1]
    across_rows = high[:, 1:] != high[:, :-1]
    across_cols = high[1:] != high[:-1]
    k = np.flatnonzero((across_rows[:-1] | across_rows[1:]) | (across_cols[:, :-1] | across_cols[:, 1:]))
    return k + k // (w - 1)


def isolines(high: np.ndarray, ul: np.ndarray, corners: np.ndarray, row0: int,
             col0: int) -> Optional[list[np.ndarray]]:
    """scikit-image's ``find_contours(image, LEVEL)`` of an image of which ``high`` is the
    crop's test image > LEVEL (rows from ``row0``, columns from ``col0``; no isoline beyond
    it, none reaching its edge), ``ul`` the squares the isolines cross and ``corners`` the
    exact values (n, 4) at their upper left, upper right, lower left and lower right corners.
    (row, column) arrays, first point repeated at the end; None where the isolines are not
    simple closed curves through edge interiors."""
    w = high.shape[1]
    r, c = np.divmod(ul, w)
    hv = high.ravel()
    case = hv[ul] + 2 * hv[ul + 1].astype(np.int64) + 4 * hv[ul + w] + 8 * hv[ul + w + 1]
    if len(case) == 0:
        return None
    saddle = _SECOND[case, 0] != _NONE
    # segments in scikit-image's order: square by square, a saddle's two in table order
    position = np.arange(len(case)) + np.concatenate([[0], np.cumsum(saddle)[:-1]])
    n = len(case) + int(saddle.sum())
    square_of, seg_from, seg_to = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    for where, pick, which in ((position, _FIRST[case], np.arange(len(case))),
                               (position[saddle] + 1, _SECOND[case[saddle]], np.flatnonzero(saddle))):
        square_of[where], seg_from[where], seg_to[where] = which, pick[:, 0], pick[:, 1]
    seg_r, seg_c = r[square_of], c[square_of]
    from_id = _square_edges(seg_r, seg_c, seg_from, w)
    to_id = _square_edges(seg_r, seg_c, seg_to, w)
    order = np.argsort(from_id)
    sorted_from = from_id[order]
    if np.any(sorted_from[1:] == sorted_from[:-1]):
        return None
    at = np.minimum(np.searchsorted(sorted_from, to_id), n - 1)
    if not np.array_equal(sorted_from[at], to_id):
        return None  # an isoline that does not close in the crop
    nxt = order[at]
    # each segment's starting point on its grid edge, as scikit-image interpolates it: top
    # (upper left to upper right), bottom (lower left to lower right), left, right
    ends = np.array([(0, 1), (2, 3), (0, 2), (1, 3)])[seg_from]
    v = corners[square_of]
    a = np.take_along_axis(v, ends[:, :1], axis=1)[:, 0]
    b = np.take_along_axis(v, ends[:, 1:], axis=1)[:, 0]
    fraction = (LEVEL - a) / (b - a)
    vertical = seg_from >= _L
    er, ec = seg_r + (seg_from == _B), seg_c + (seg_from == _R)
    base = np.where(vertical, er + row0, ec + col0).astype(np.float64)
    along = base + fraction
    if np.any((along == base) | (along == base + 1.0)):
        return None  # through a grid vertex: scikit-image may join such isolines otherwise
    point_r = np.where(vertical, along, (er + row0).astype(np.float64))
    point_c = np.where(vertical, (ec + col0).astype(np.float64), along)
    first, last = _cycles(nxt)
    start = nxt[last]
    steps = _steps_to(nxt, last)
    ordered = np.lexsort((steps[start] - steps, first))
    bounds = np.flatnonzero(np.diff(first[ordered])) + 1
    contours = []
    for idx in np.split(ordered, bounds):
        idx = np.concatenate([idx, idx[:1]])
        contours.append(np.column_stack([point_r[idx], point_c[idx]]))
    return contours


def corner_values(code: np.ndarray, values: np.ndarray, ul: np.ndarray, sigma: float,
                  reflect: bool) -> np.ndarray:
    """The exact smoothed values (n, 4) at the four corners of squares ``ul`` (see
    :func:`isolines`), each corner computed once."""
    w = code.shape[1]
    corners = np.stack([ul, ul + 1, ul + w, ul + w + 1], axis=1)
    mark = np.zeros(code.shape, dtype=np.uint8)
    mark.ravel()[corners.ravel()] = 1
    points, exact = smoothing_at_marks(code, values, mark, sigma, reflect)
    return exact[np.searchsorted(points, corners)]


def trace_part(part: PartMask, params: VisionParams) -> list[np.ndarray]:
    """:func:`..edges_from_mask.trace_borders` of the whole image's mask and coverage, from
    their crop: closed borders as (u, v) pixel arrays (first point not repeated)."""
    (h, w), (height, width) = part.mask.shape, part.shape
    # the padding of the readable tracer, where the crop reaches the image's edge (elsewhere
    # the crop's own margin of table stands for it; reads never reach past it, see
    # :func:`.fast_mask.crop_margin`)
    pads = ((PAD_PX if part.row0 == 0 else 0, PAD_PX if part.row0 + h == height else 0),
            (PAD_PX if part.col0 == 0 else 0, PAD_PX if part.col0 + w == width else 0))
    code = part.code
    clipped = any(p for pair in pads for p in pair)
    if clipped:
        code = np.pad(code, pads)
    sigma = params.image_smoothing_px if params.image_smoothing_px > 0 else 0.0
    high = above_level(code, part.values, sigma, clipped)
    ul = crossed_squares(high)
    # rows and columns of the crop's first pixel in the padded image
    row0, col0 = part.row0 + PAD_PX - pads[0][0], part.col0 + PAD_PX - pads[1][0]
    contours = None
    if len(ul):
        contours = isolines(high, ul, corner_values(code, part.values, ul, sigma, clipped), row0, col0)
    if contours is None:
        return trace_borders(part.full(part.mask), params, part.full(part.cover))
    return [rc[:-1, ::-1] - PAD_PX for rc in contours if len(rc) >= MIN_TRACED_POINTS]
