"""From a part mask to an edge model (method.md 1.2-1.7).

Edges are traced at sub-pixel precision (marching squares at level 1/2 of the
lightly smoothed mask), oriented so that the material lies to the left (decided
from the mask itself, not from the tracer's orientation), smoothed, cut at
their convex corners into open pieces, each resampled at the spacing s from its
corner's vertex as an analytic side is (an edge without corners is resampled
uniformly all round), and split into concave and non-concave segments by the
curvature: concave above epsilon, with hysteresis (a concave run ends only
below epsilon_exit) and a minimum concave run length, so that pixel noise
neither splits a bay nor makes a kink of the border concave.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.geometry.edges import CONCAVE, HOLE, NON_CONCAVE, OUTSIDE, Edge, EdgeModel, Segment, outward_normals
from drakegrasp.errors import ImageError
from drakegrasp.vision.camera import ImageScale

#: Background padding (pixels) so that every traced border is closed.
PAD_PX = 2
#: Distance (pixels) to the side of an edge where the mask is probed for material.
SIDE_PROBE_PX = 1.0
#: Fewest resampled points an edge may have.
MIN_EDGE_POINTS = 8
#: Largest step (pixels) of the dense resampling of a traced edge: finer than the tracer's
#: vertices, so that a sharp corner is not cut short by where the dense samples fall.
DENSE_STEP_PX = 0.25
#: Samples of the edge in each local quadratic fit of a piece's tangent and curvature.
FIT_SAMPLES = 17
#: Frames whose z axis points up from the table, towards the camera. In them the
#: material-on-the-left traversal of an edge goes round the part the way an analytic
#: outline's loops do (counter-clockwise seen from above), so the points of a piece between
#: two corners are counted from its first vertex, as the analytic rule counts them. In the
#: camera frame C (image axes, z into the table) the traversal goes the other way round the
#: part, and they are counted from its last vertex: both then place the same points.
FRAMES_Z_UP = ("T", "P", "H")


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


def outward_normals_px(uv: np.ndarray) -> np.ndarray:
    """Unit normals of a closed border traced with the material on its left (pixel
    coordinates, as :func:`material_on_left` decides), pointing away from the material; zero
    where two neighbours coincide."""
    d = np.roll(uv, -1, axis=0) - np.roll(uv, 1, axis=0)
    norm = np.hypot(d[:, 0], d[:, 1])
    return np.stack([d[:, 1], -d[:, 0]], axis=1) / np.where(norm > 0, norm, 1.0)[:, None]


def material_on_left(uv: np.ndarray, mask: np.ndarray) -> bool:
    """Probe the mask just left of the direction of travel (in pixel coordinates)."""
    outward = outward_normals_px(uv)  # the right of the direction of travel
    ok = np.hypot(outward[:, 0], outward[:, 1]) > 0
    probe = np.rint(uv[ok] - SIDE_PROBE_PX * outward[ok]).astype(int)
    h, w = mask.shape
    inside = (probe[:, 0] >= 0) & (probe[:, 0] < w) & (probe[:, 1] >= 0) & (probe[:, 1] < h)
    hits = mask[probe[inside, 1], probe[inside, 0]]
    return bool(np.count_nonzero(hits) * 2 > len(hits))


class ClosedCurve:
    """A closed polyline parametrized by arc length (cyclic): the smoothed traced edge."""

    def __init__(self, points: np.ndarray):
        self.closed = np.vstack([points, points[:1]])
        self.s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(self.closed, axis=0).T))])
        self.period = float(self.s[-1])

    def at(self, t: np.ndarray) -> np.ndarray:
        """Points at arc lengths ``t`` (any real numbers; taken modulo the perimeter)."""
        t = np.mod(np.asarray(t, float), self.period)
        return np.stack([np.interp(t, self.s, self.closed[:, 0]), np.interp(t, self.s, self.closed[:, 1])],
                        axis=-1)


def smooth_closed(points: np.ndarray, spacing: float, smoothing: float,
                  pixel_size: float = math.inf) -> ClosedCurve:
    """A closed polyline smoothed along its arc length (Gaussian, sigma = ``smoothing`` metres),
    densely resampled (at most spacing / 8 and a quarter pixel apart) so that later
    resamplings at s, and the corners' positions, lose nothing of it."""
    from scipy.ndimage import gaussian_filter1d

    raw = ClosedCurve(points)
    step = min(spacing / 8, DENSE_STEP_PX * pixel_size)
    n_dense = max(int(math.ceil(raw.period / step)), MIN_EDGE_POINTS)
    dense = raw.at(np.linspace(0.0, raw.period, n_dense, endpoint=False))
    sigma = smoothing / (raw.period / n_dense)
    if sigma > 0:
        dense = gaussian_filter1d(dense, sigma, axis=0, mode="wrap")
    return ClosedCurve(dense)


def uniform_arc_lengths(curve: ClosedCurve, spacing: float) -> np.ndarray:
    """Arc lengths of a uniform closed resampling at about ``spacing``."""
    n = max(int(round(curve.period / spacing)), MIN_EDGE_POINTS)
    return np.arange(n) * (curve.period / n)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Map angles into (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


def edge_geometry(points: np.ndarray, tangent_window: int):
    """Tangents, outward normals and signed curvature of a closed edge with material on its left."""
    d = tangent_window
    delta = np.roll(points, -d, axis=0) - np.roll(points, d, axis=0)
    theta = np.arctan2(delta[:, 1], delta[:, 0])
    tangents = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    j = np.arange(len(points))
    curvature = _signed_curvature(points, theta, (j + 1) % len(points), (j - 1) % len(points))
    return tangents, outward_normals(tangents), curvature


def _signed_curvature(points: np.ndarray, theta: np.ndarray, nxt: np.ndarray, prv: np.ndarray) -> np.ndarray:
    """kappa_j = K wrap(theta_next - theta_prev) / |P_next - P_prev| (method.md 1.5) for the
    given neighbours of every point, with K = -1: material on the left, a left turn is convex."""
    chord = np.hypot(*(points[nxt] - points[prv]).T)
    return -1.0 * _wrap(theta[nxt] - theta[prv]) / chord


def cyclic_runs(label: np.ndarray) -> list[np.ndarray]:
    """Maximal runs of equal labels along a closed edge, as index arrays (a run may wrap past 0)."""
    n = len(label)
    changes = np.flatnonzero(label != np.roll(label, 1))
    if len(changes) == 0:
        return [np.arange(n)]
    bounds = list(changes) + [changes[0] + n]
    return [np.arange(a, b) % n for a, b in zip(bounds[:-1], bounds[1:])]


def open_runs(label: np.ndarray) -> list[np.ndarray]:
    """Maximal runs of equal labels along an open piece of edge (no run wraps)."""
    if len(label) == 0:
        return []
    bounds = [0, *np.flatnonzero(label[1:] != label[:-1]) + 1, len(label)]
    return [np.arange(a, b) for a, b in zip(bounds[:-1], bounds[1:])]


def concave_mask(curvature: np.ndarray, params: VisionParams, window: int = 1, closed: bool = True) -> np.ndarray:
    """Which points of an edge are concave (method.md 1.6, with hysteresis).

    A point is concave when it lies in a run of kappa > epsilon_exit that reaches
    kappa > epsilon somewhere: pixel noise on a true bay then cannot dip it below
    the test and split it, while a straight side, whose noise stays under
    epsilon, never becomes concave. A concave run shorter than the minimum
    concave run length is a corner or a kink of the border (its extent
    is that of the curvature estimator, not of a concavity with a defined
    normal), and is not concave. A run that closes the whole edge (a hole) is
    kept whatever its length. ``closed`` = False: the points are an open piece
    of edge between two convex corners, and runs do not wrap.
    """
    low = curvature > params.concave_exit_epsilon()
    concave = np.zeros(len(curvature), dtype=bool)
    min_points = math.ceil(params.min_concave_run_length(window) / params.spacing - 1e-9)
    for run in (cyclic_runs if closed else open_runs)(low):
        whole_edge = closed and len(run) == len(curvature)
        if low[run[0]] and (curvature[run] > params.epsilon()).any() and (whole_edge or len(run) >= min_points):
            concave[run] = True
    return concave


def _widened(flag: np.ndarray, points: int, closed: bool) -> np.ndarray:
    """``flag`` grown by ``points`` on either side (cyclically on a closed edge)."""
    out = flag.copy()
    n = len(flag)
    for shift in range(1, min(points, n) + 1):
        if closed:
            out |= np.roll(flag, shift) | np.roll(flag, -shift)
        else:
            out[shift:] |= flag[:-shift]
            out[:-shift] |= flag[shift:]
    return out


def split_segments(curvature: np.ndarray, params: VisionParams, window: int = 1,
                   closed: bool = True) -> list[tuple[str, np.ndarray]]:
    """Maximal runs: concave (see :func:`concave_mask`) and non-concave, the latter split
    at sharp convex corners (kappa < -kappa_corner) whose points are dropped. Runs wrap past
    the first point of a closed edge, not past the ends of an open piece (``closed`` = False)."""
    from scipy.ndimage import gaussian_filter1d

    corner = _widened(curvature < -params.kappa_corner(), params.corner_margin(window), closed)
    smooth = curvature
    if params.curvature_smoothing_points > 0 and len(curvature):
        # normalized convolution over the points that are not corners, so that a corner's
        # large negative curvature does not leak into the concave run beside it
        weight = (~corner).astype(float)
        sigma = params.curvature_smoothing_points
        mode = "wrap" if closed else "constant"
        with np.errstate(invalid="ignore", divide="ignore"):
            smooth = (gaussian_filter1d(curvature * weight, sigma, mode=mode)
                      / gaussian_filter1d(weight, sigma, mode=mode))
    label = np.where(concave_mask(smooth, params, window, closed), 1, 0)
    label[corner & (label == 0)] = -1
    out = []
    for run in (cyclic_runs if closed else open_runs)(label):
        kind = label[run[0]]
        if kind == -1 or len(run) < params.min_segment_points:
            continue
        out.append((CONCAVE if kind == 1 else NON_CONCAVE, run))
    return out


def _convex_turning(curve: ClosedCurve, t0: float, t1: float, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative convex turning (rad) of ``curve`` from arc length t0 to t1, sampled every
    ``step``: a left turn (material on the left) is convex; right turns count zero, so that a
    concave arc beside a corner does not move the corner's middle."""
    t = np.linspace(t0, t1, max(int(math.ceil((t1 - t0) / step)), 2) + 1)
    d = np.diff(curve.at(t), axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.maximum(_wrap(np.diff(heading)), 0.0)
    return t[1:-1], np.cumsum(turn)


def find_corners(curve: ClosedCurve, params: VisionParams, window: int) -> tuple[np.ndarray, np.ndarray]:
    """Arc lengths (in [0, perimeter), increasing) of the convex corners of a closed edge, and
    the curvature estimate at each.

    A corner is a run of kappa < -kappa_corner on a uniform resampling at s; its position is
    where the convex turning of the smoothed edge, across the run widened by the tangent
    window on either side (never past half-way to the next run), reaches half its total: a
    sub-sample place, independent of where the samples happen to fall. An edge that is
    corner all round (a small convex disc) has no corners to cut at.
    """
    t = uniform_arc_lengths(curve, params.spacing)
    _, _, kappa = edge_geometry(curve.at(t), window)
    return corners_from_curvature(curve, kappa, t, params, window)


def corners_from_curvature(curve: ClosedCurve, kappa: np.ndarray, t: np.ndarray, params: VisionParams,
                           window: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`find_corners` given the curvature ``kappa`` of the uniform resampling at arc lengths
    ``t`` (the fast vision computes it for every edge at once)."""
    flag = kappa < -params.kappa_corner()
    if not flag.any() or flag.all():
        return np.zeros(0), np.zeros(0)
    step = curve.period / len(t)
    runs = [run for run in cyclic_runs(flag) if flag[run[0]]]
    # unwrapped [first, last] arc length of every run
    spans = [(t[run[0]], t[run[0]] + (len(run) - 1) * step) for run in runs]
    corners, curvature = [], []
    for i, (a, b) in enumerate(spans):
        prev_b = spans[i - 1][1] - (curve.period if i == 0 else 0.0)
        next_a = spans[(i + 1) % len(spans)][0] + (curve.period if i == len(spans) - 1 else 0.0)
        lo = max(a - window * step, 0.5 * (prev_b + a))
        hi = min(b + window * step, 0.5 * (b + next_a))
        ts, turning = _convex_turning(curve, lo, hi, params.spacing / 16)
        corners.append(float(np.interp(0.5 * turning[-1], turning, ts)) % curve.period)
        curvature.append(float(kappa[runs[i]].min()))
    order = np.argsort(corners)
    return np.asarray(corners)[order], np.asarray(curvature)[order]


def _line_intersection(p1: np.ndarray, t1: np.ndarray, p2: np.ndarray, t2: np.ndarray):
    """(u, v) with p1 + u t1 = p2 + v t2, or None for (nearly) parallel lines."""
    det = t1[0] * -t2[1] - t1[1] * -t2[0]
    if abs(det) < 1e-6:
        return None
    r = p2 - p1
    return (r[0] * -t2[1] - r[1] * -t2[0]) / det, (t1[0] * r[1] - t1[1] * r[0]) / det


def corner_vertices(curve: ClosedCurve, corners: np.ndarray, clearance: float,
                    spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The vertex of each corner, and how much longer (m) the pieces before and after it are,
    measured to the vertex, than traced to the corner's middle.

    The smoothing rounds a corner, which shortens the traced edge there (the more the sharper
    the corner). The vertex is where the sides' tangent lines, taken just outside the rounded
    part (``clearance`` from the corner), meet; each piece gains its distance along its tangent
    line from there to the vertex, less the traced arc length it replaces. A corner whose
    lines meet behind the tangent points, or too far out, keeps its traced middle and gains
    nothing.
    """
    vertices = curve.at(corners).reshape(-1, 2)
    before, after = np.zeros(len(corners)), np.zeros(len(corners))
    for k, c in enumerate(corners):
        p1, p2 = curve.at(c - clearance), curve.at(c + clearance)
        t1 = p1 - curve.at(c - clearance - spacing)
        t2 = curve.at(c + clearance + spacing) - p2
        t1, t2 = t1 / np.hypot(*t1), t2 / np.hypot(*t2)
        uv = _line_intersection(p1, t1, p2, -t2)
        if uv is None:
            continue
        u, v = uv
        if 0 <= u <= clearance + spacing and 0 <= v <= clearance + spacing:
            vertices[k] = p1 + u * t1
            before[k], after[k] = u - clearance, v - clearance
    return vertices, before, after


def piece_arc_lengths(length: float, params: VisionParams, pixel_size: float) -> np.ndarray:
    """Distances from its first vertex of the points on a piece of edge ``length`` long from
    vertex to vertex: s, 2s, ..., n s with n = floor(L / s) - 1, the rule of the analytic
    sides, with L lengthened by the piece length tolerance so that a side k s long does not
    lose its last point to the pixel noise of its vertices."""
    n = analytic_point_count(length, params, pixel_size)
    return params.spacing * np.arange(1, max(n, 0) + 1, dtype=float)


def analytic_point_count(length: float, params: VisionParams, pixel_size: float) -> int:
    """floor(L / s) - 1, the analytic rule's count for a side or arc ``length`` long, with L
    lengthened by the piece length tolerance (pixels of vertex noise)."""
    return int(math.floor((length + params.piece_length_tolerance_px * pixel_size) / params.spacing)) - 1


def _fit_windows(t: np.ndarray, start: float, end: float, half_width: float,
                 clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """Arc-length windows [a, b] of the local fits at ``t`` on a piece from ``start`` to
    ``end``: 2 ``half_width`` long and centred on t where the piece allows, otherwise slid
    inwards so as to stay ``clearance`` from either corner (the rounded part of the traced
    edge), and never longer than what is left of the piece."""
    clearance = min(clearance, 0.25 * (end - start))
    lo, hi = start + clearance, end - clearance
    width = min(2 * half_width, hi - lo)
    a = np.clip(t - 0.5 * width, lo, hi - width)
    return a, a + width


def piece_geometry(curve: ClosedCurve, t: np.ndarray, start: float, end: float, window: int,
                   spacing: float, clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit tangents (method.md 1.4) at arc lengths ``t`` of a piece from corner
    ``start`` to corner ``end``.

    Each tangent comes from a least-squares quadratic in arc length fitted to the edge over a
    window of (delta + 1) s either side, slid inwards near a corner so that it stays clear of
    the rounded corner: no estimate straddles a corner, and a point next to one gets the
    side's own tangent, extrapolated, rather than a one-sided chord's, which is off by half
    the turning over the chord. Points within the clearance of a corner are moved onto the
    fit too, off the rounded part of the edge.
    """
    a, b = _fit_windows(t, start, end, (window + 1) * spacing, clearance)
    u = np.linspace(0.0, 1.0, FIT_SAMPLES)[None, :] * (b - a)[:, None] + a[:, None]  # (n, m)
    x = (u - t[:, None]) / spacing  # well scaled
    design = np.stack([np.ones_like(x), x, x * x], axis=2)  # (n, m, 3)
    coef = np.linalg.solve(np.einsum("nmi,nmj->nij", design, design),
                           np.einsum("nmi,nmk->nik", design, curve.at(u)))  # (n, 3, 2)
    tangents = coef[:, 1] / np.hypot(coef[:, 1, 0], coef[:, 1, 1])[:, None]
    rounded = (t < start + clearance) | (t > end - clearance)
    return np.where(rounded[:, None], coef[:, 0], curve.at(t)).reshape(-1, 2), tangents.reshape(-1, 2)


def piece_curvature(points: np.ndarray, tangents: np.ndarray) -> np.ndarray:
    """Signed curvature (method.md 1.5) of an open piece from its tangents: neighbours clamped
    to the piece, so the estimate is one-sided at its ends (zero for a single point). Taken
    from the fitted tangents rather than from the fits' own second derivatives, whose
    shorter support lets a kink of the border dip a bay's curvature under epsilon_exit."""
    n = len(points)
    if n < 2:
        return np.zeros(n)
    j = np.arange(n)
    theta = np.arctan2(tangents[:, 1], tangents[:, 0])
    return _signed_curvature(points, theta, np.minimum(j + 1, n - 1), np.maximum(j - 1, 0))


@dataclass(frozen=True)
class Piece:
    """Points of an open piece of edge between two convex corners, with their geometry."""

    points: np.ndarray
    tangents: np.ndarray
    curvature: np.ndarray


def corner_pieces(curve: ClosedCurve, corners: np.ndarray, params: VisionParams, window: int,
                  pixel_size: float, from_first: bool = True) -> tuple[list[Piece], np.ndarray]:
    """The edge cut at its corners: piece k runs from corner k to corner k + 1 (cyclic), and
    its points are placed from the vertex of corner k, or of corner k + 1 when not
    ``from_first`` (see :data:`FRAMES_Z_UP` and :func:`corner_vertices`). Also returns the
    vertices."""
    clearance = params.corner_clearance_px * pixel_size
    vertices, before, after = corner_vertices(curve, corners, clearance, params.spacing)
    ends = np.concatenate([corners[1:], [corners[0] + curve.period]])
    pieces = []
    for k, (start, end) in enumerate(zip(corners, ends)):
        gain_start, gain_end = after[k], before[(k + 1) % len(corners)]  # vertex to vertex
        offsets = piece_arc_lengths(end - start + gain_start + gain_end, params, pixel_size)
        t = start - gain_start + offsets if from_first else (end + gain_end - offsets)[::-1]
        points, tangents = piece_geometry(curve, t, start, end, window, params.spacing, clearance)
        pieces.append(Piece(points, tangents, piece_curvature(points, tangents)))
    return pieces, vertices


def corner_anchored_edge(curve: ClosedCurve, corners: np.ndarray, corner_curvature: np.ndarray,
                         params: VisionParams, window: int, pixel_size: float, from_first: bool = True):
    """Edge points, tangents, normals, curvature and segments (kind, point indices) of an
    edge cut at its convex corners.

    Every piece is listed between its two corners: each corner's vertex appears twice in a
    row, with the tangent of the piece point next to it on either side, so that the edge
    offset by the finger radius runs straight along each side up to the vertex (as an
    analytic side's does) and crosses the corner's round join as one chord. Corner entries
    belong to no segment; their curvature is the uniform estimate at the corner.
    """
    pieces, corner_points = corner_pieces(curve, corners, params, window, pixel_size, from_first)
    points, tangents, curvature, segments = [], [], [], []
    offset = 0
    for k, piece in enumerate(pieces):
        k_end = (k + 1) % len(pieces)
        if len(piece.points):
            first, last = piece.tangents[0], piece.tangents[-1]
        else:
            chord = corner_points[k_end] - corner_points[k]
            first = last = chord / max(float(np.hypot(*chord)), 1e-300)
        points += [corner_points[k:k + 1], piece.points, corner_points[k_end:k_end + 1]]
        tangents += [first[None], piece.tangents, last[None]]
        curvature += [corner_curvature[k:k + 1], piece.curvature, corner_curvature[k_end:k_end + 1]]
        for kind, idx in split_segments(piece.curvature, params, window, closed=False):
            segments.append((kind, offset + 1 + idx))
        offset += len(piece.points) + 2
    tangents = np.concatenate(tangents)
    return np.concatenate(points), tangents, outward_normals(tangents), np.concatenate(curvature), segments


def closed_point_count(perimeter: float, params: VisionParams, pixel_size: float) -> int:
    """How many points an edge without corners gets: floor(P / s) - 1 (with the piece length
    tolerance), as many as the analytic rule puts on a full circle of that perimeter (one arc
    whose start vertex is excluded), when ``closed_count_like_outline``; else round(P / s)."""
    if params.closed_count_like_outline:
        n = analytic_point_count(perimeter, params, pixel_size)
    else:
        n = int(round(perimeter / params.spacing))
    return max(n, MIN_EDGE_POINTS)


def closed_edge(curve: ClosedCurve, params: VisionParams, window: int, pixel_size: float):
    """Points, tangents, normals, curvature and segments of an edge resampled uniformly all
    round (an edge without convex corners, or corner anchoring switched off)."""
    points = curve.at(np.arange(n := closed_point_count(curve.period, params, pixel_size)) * (curve.period / n))
    tangents, normals, curvature = edge_geometry(points, window)
    return points, tangents, normals, curvature, split_segments(curvature, params, window)


def edge_model_from_mask(mask: np.ndarray, scale: ImageScale, params: VisionParams,
                         frame: str = "C", cover: np.ndarray | None = None,
                         depth_ratio: Optional[Callable[[np.ndarray, np.ndarray], np.ndarray]] = None) -> EdgeModel:
    """The edge model of the part in ``mask``, in table-plane coordinates of ``frame``;
    ``cover`` (pixel coverage in [0, 1], see :func:`..mask.coverage`) places edges between pixels.
    ``depth_ratio`` (see :func:`..camera.edge_surface_ratio`; given the traced points and their
    outward normals in pixels) scales each traced point about the principal point by its
    edge's depth over the plane's, which removes the parallax of edges that do not lie in the
    plane of ``scale``."""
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
    window = params.window(scale.pixel_size)
    for rank, i in enumerate(order):
        p = scale.to_table(oriented[i], mask.shape)
        if depth_ratio is not None:
            p = p * depth_ratio(oriented[i], outward_normals_px(oriented[i]))[:, None]
        rings.append(p)
        curve = smooth_closed(p, params.spacing, params.contour_smoothing_px * scale.pixel_size, scale.pixel_size)
        corners, corner_curvature = (find_corners(curve, params, window) if params.corner_anchored
                                     else (np.zeros(0), np.zeros(0)))
        if len(corners):
            points, tangents, normals, curvature, runs = corner_anchored_edge(
                curve, corners, corner_curvature, params, window, scale.pixel_size, frame in FRAMES_Z_UP)
        else:
            points, tangents, normals, curvature, runs = closed_edge(curve, params, window, scale.pixel_size)
        kind = OUTSIDE if rank == 0 else HOLE
        edge_index = len(edges)
        edges.append(Edge(kind, points, tangents, normals, curvature))
        for seg_kind, idx in runs:
            segments.append(Segment(kind=seg_kind, edge_index=edge_index, edge_kind=kind,
                                    contacts=points[idx], tangents=tangents[idx], normals=normals[idx],
                                    curvature=curvature[idx], point_indices=idx))
    material = shapely.make_valid(shapely.Polygon(rings[0], rings[1:]))
    if material.geom_type != "Polygon":
        material = max(getattr(material, "geoms", [material]), key=lambda g: g.area)
    return EdgeModel(edges=tuple(edges), segments=tuple(segments), spacing=params.spacing,
                     material=material, frame=frame, pixel_size=scale.pixel_size, source="image",
                     info={"image_shape": list(mask.shape), "pixel_size": scale.pixel_size})
