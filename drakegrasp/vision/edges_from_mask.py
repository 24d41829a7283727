"""From a part mask to an edge model (method.md 1.2-1.7).

Edges are traced at sub-pixel precision (marching squares at level 1/2 of the
lightly smoothed mask), oriented so that the material lies to the left (decided
from the mask itself, not from the tracer's orientation), smoothed, resampled
at the spacing s in table coordinates, and split into concave and non-concave
segments by the curvature: concave above epsilon, with hysteresis (a concave
run ends only below epsilon_exit) and a minimum concave run length, so that
pixel noise neither splits a bay nor makes a kink of the border concave.
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.edges import CONCAVE, HOLE, NON_CONCAVE, OUTSIDE, Edge, EdgeModel, Segment
from drakegrasp.errors import ImageError
from drakegrasp.vision.camera import ImageScale

#: Background padding (pixels) so that every traced border is closed.
PAD_PX = 2
#: Distance (pixels) to the side of an edge where the mask is probed for material.
SIDE_PROBE_PX = 1.0
#: Fewest resampled points an edge may have.
MIN_EDGE_POINTS = 8


def trace_borders(mask: np.ndarray, params: VisionParams, cover: np.ndarray | None = None) -> list[np.ndarray]:
    """Closed sub-pixel borders (level 1/2 of the pixel coverage, or of the mask) as (u, v)
    pixel arrays (first point not repeated)."""
    from scipy.ndimage import gaussian_filter
    from skimage.measure import find_contours

    padded = np.pad(mask.astype(float) if cover is None else cover, PAD_PX)
    if params.image_smoothing_px > 0:
        padded = gaussian_filter(padded, params.image_smoothing_px)
    borders = []
    for rc in find_contours(padded, 0.5):
        if len(rc) < 4:
            continue
        uv = rc[:, ::-1] - PAD_PX
        if np.allclose(uv[0], uv[-1]):
            uv = uv[:-1]
        borders.append(uv)
    return borders


def _polygon_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def material_on_left(uv: np.ndarray, mask: np.ndarray) -> bool:
    """Probe the mask just left of the direction of travel (in pixel coordinates)."""
    d = np.roll(uv, -1, axis=0) - np.roll(uv, 1, axis=0)
    norm = np.hypot(d[:, 0], d[:, 1])
    ok = norm > 0
    left = np.stack([-d[ok, 1], d[ok, 0]], axis=1) / norm[ok, None]
    probe = np.rint(uv[ok] + SIDE_PROBE_PX * left).astype(int)
    h, w = mask.shape
    inside = (probe[:, 0] >= 0) & (probe[:, 0] < w) & (probe[:, 1] >= 0) & (probe[:, 1] < h)
    hits = mask[probe[inside, 1], probe[inside, 0]]
    return bool(np.count_nonzero(hits) * 2 > len(hits))


def resample_closed(points: np.ndarray, spacing: float, smoothing: float) -> np.ndarray:
    """Smooth a closed polyline (Gaussian, sigma = ``smoothing`` metres of arc length) and
    resample it uniformly at about ``spacing``."""
    from scipy.ndimage import gaussian_filter1d

    closed = np.vstack([points, points[:1]])
    step = np.hypot(*np.diff(closed, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(step)])
    perimeter = s[-1]
    n_dense = max(int(math.ceil(perimeter / (spacing / 8))), MIN_EDGE_POINTS)
    t = np.linspace(0.0, perimeter, n_dense, endpoint=False)
    dense = np.stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])], axis=1)
    sigma = smoothing / (perimeter / n_dense)
    if sigma > 0:
        dense = gaussian_filter1d(dense, sigma, axis=0, mode="wrap")
    closed = np.vstack([dense, dense[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    n = max(int(round(s[-1] / spacing)), MIN_EDGE_POINTS)
    t = np.arange(n) * (s[-1] / n)
    return np.stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])], axis=1)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Map angles into (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


def edge_geometry(points: np.ndarray, tangent_window: int):
    """Tangents, outward normals and signed curvature of a closed edge with material on its left."""
    d = tangent_window
    delta = np.roll(points, -d, axis=0) - np.roll(points, d, axis=0)
    theta = np.arctan2(delta[:, 1], delta[:, 0])
    tangents = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    chord = np.hypot(*(np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)).T)
    k_sign = -1.0  # material on the left: a left turn is convex
    curvature = k_sign * _wrap(np.roll(theta, -1) - np.roll(theta, 1)) / chord
    normals = np.stack([tangents[:, 1], -tangents[:, 0]], axis=1)
    return tangents, normals, curvature


def cyclic_runs(label: np.ndarray) -> list[np.ndarray]:
    """Maximal runs of equal labels along a closed edge, as index arrays (a run may wrap past 0)."""
    n = len(label)
    changes = np.flatnonzero(label != np.roll(label, 1))
    if len(changes) == 0:
        return [np.arange(n)]
    bounds = list(changes) + [changes[0] + n]
    return [np.arange(a, b) % n for a, b in zip(bounds[:-1], bounds[1:])]


def concave_mask(curvature: np.ndarray, params: VisionParams, window: int = 1) -> np.ndarray:
    """Which points of a closed edge are concave (method.md 1.6, with hysteresis).

    A point is concave when it lies in a run of kappa > epsilon_exit that reaches
    kappa > epsilon somewhere: pixel noise on a true bay then cannot dip it below
    the test and split it, while a straight side, whose noise stays under
    epsilon, never becomes concave. A concave run shorter than the minimum
    concave run length is a corner or a kink of the traced border (its extent
    is that of the curvature estimator, not of a concavity with a defined
    normal), and is not concave. A run that closes the whole edge (a hole) is
    kept whatever its length.
    """
    low = curvature > params.concave_exit_epsilon()
    concave = np.zeros(len(curvature), dtype=bool)
    min_points = math.ceil(params.min_concave_run_length(window) / params.spacing - 1e-9)
    for run in cyclic_runs(low):
        whole_edge = len(run) == len(curvature)
        if low[run[0]] and (curvature[run] > params.epsilon()).any() and (whole_edge or len(run) >= min_points):
            concave[run] = True
    return concave


def split_segments(curvature: np.ndarray, params: VisionParams, window: int = 1) -> list[tuple[str, np.ndarray]]:
    """Maximal cyclic runs: concave (see :func:`concave_mask`) and non-concave, the latter split
    at sharp convex corners (kappa < -kappa_corner) whose points are dropped."""
    from scipy.ndimage import gaussian_filter1d

    corner = curvature < -params.kappa_corner()
    for shift in range(1, params.corner_margin(window) + 1):
        corner = corner | np.roll(corner, shift) | np.roll(corner, -shift)
    smooth = curvature
    if params.curvature_smoothing_points > 0:
        # normalized convolution over the points that are not corners, so that a corner's
        # large negative curvature does not leak into the concave run beside it
        weight = (~corner).astype(float)
        sigma = params.curvature_smoothing_points
        with np.errstate(invalid="ignore", divide="ignore"):
            smooth = (gaussian_filter1d(curvature * weight, sigma, mode="wrap")
                      / gaussian_filter1d(weight, sigma, mode="wrap"))
    label = np.where(concave_mask(smooth, params, window), 1, 0)
    label[corner & (label == 0)] = -1
    out = []
    for run in cyclic_runs(label):
        kind = label[run[0]]
        if kind == -1 or len(run) < params.min_segment_points:
            continue
        out.append((CONCAVE if kind == 1 else NON_CONCAVE, run))
    return out


def edge_model_from_mask(mask: np.ndarray, scale: ImageScale, params: VisionParams,
                         frame: str = "C", cover: np.ndarray | None = None) -> EdgeModel:
    """The edge model of the part in ``mask``, in table-plane coordinates of ``frame``;
    ``cover`` (pixel coverage in [0, 1], see :func:`..mask.coverage`) places edges between pixels."""
    import shapely

    borders = trace_borders(mask, params, cover)
    if not borders:
        raise ImageError("no closed border found in the part mask")
    oriented = []
    for uv in borders:
        if abs(_polygon_area(uv)) < params.min_region_area_px:
            continue
        if not material_on_left(uv, mask):
            uv = uv[::-1]
        oriented.append(uv)
    if not oriented:
        raise ImageError("every border in the image is smaller than min_region_area_px")
    # The outside edge encloses the largest area; every other border is a hole.
    areas = [abs(_polygon_area(uv)) for uv in oriented]
    order = [int(np.argmax(areas))] + [i for i in range(len(oriented)) if i != int(np.argmax(areas))]
    edges, segments, rings = [], [], []
    for rank, i in enumerate(order):
        p = scale.to_table(oriented[i], mask.shape)
        rings.append(p)
        points = resample_closed(p, params.spacing, params.contour_smoothing_px * scale.pixel_size)
        window = params.window(scale.pixel_size)
        tangents, normals, curvature = edge_geometry(points, window)
        kind = OUTSIDE if rank == 0 else HOLE
        edge_index = len(edges)
        edges.append(Edge(kind, points, tangents, normals, curvature))
        for seg_kind, idx in split_segments(curvature, params, window):
            segments.append(Segment(kind=seg_kind, edge_index=edge_index, edge_kind=kind,
                                    contacts=points[idx], tangents=tangents[idx], normals=normals[idx],
                                    curvature=curvature[idx], point_indices=idx))
    material = shapely.make_valid(shapely.Polygon(rings[0], rings[1:]))
    if material.geom_type != "Polygon":
        material = max(getattr(material, "geoms", [material]), key=lambda g: g.area)
    return EdgeModel(edges=tuple(edges), segments=tuple(segments), spacing=params.spacing,
                     material=material, frame=frame, pixel_size=scale.pixel_size, source="image",
                     info={"image_shape": list(mask.shape), "pixel_size": scale.pixel_size})
