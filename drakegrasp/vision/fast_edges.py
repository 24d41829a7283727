"""From a part mask to an edge model (method.md 1.2-1.7), all edges and pieces at once.

The same edge model as :func:`..edges_from_mask.edge_model_from_mask`, to the last bit, from
the crop of :mod:`.fast_mask` and the borders of :mod:`.fast_trace`. The readable code runs
its steps edge by edge and piece by piece; here each step runs once over the points of every
edge (or every piece between two corners) laid end to end, with index arithmetic for the
neighbours within each: the contour smoothing (grouped by kernel radius), the curvature of
the corner search, the corner vertices, the pieces' quadratic fits (one batched solve), their
curvature, and the segment labelling (:mod:`.fast_segments`). What stays per edge is what
reads an edge's own arc-length table (``np.interp``) or is a handful of corners.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from typing import Callable, Optional

import numpy as np

from drakegrasp.config import VisionParams
from drakegrasp.errors import ImageError
from drakegrasp.geometry.edges import HOLE, OUTSIDE, Edge, EdgeModel, Segment, outward_normals
from drakegrasp.vision.camera import ImageScale
from drakegrasp.vision.edges_from_mask import (
    DENSE_STEP_PX, FIT_SAMPLES, FRAMES_Z_UP, MIN_EDGE_POINTS, SIDE_PROBE_PX, ClosedCurve, _wrap,
    analytic_point_count, closed_point_count, corners_from_curvature, outward_normals_px, uniform_arc_lengths)
from drakegrasp.vision.fast_mask import PartMask
from drakegrasp.vision.fast_segments import Sequences, split_all
from drakegrasp.vision.fast_trace import trace_part
from drakegrasp.vision.filters import correlate_symmetric, gaussian_radius, gaussian_weights

#: Determinant below which two tangent lines count as parallel, as in
#: :func:`..edges_from_mask._line_intersection`.
PARALLEL_DETERMINANT = 1e-6
#: Smallest chord length (m) divided by, as in :func:`..edges_from_mask.corner_anchored_edge`.
MIN_CHORD = 1e-300


@contextmanager
def single_threaded_opencv():
    """OpenCV on one thread while the fast vision runs (its setting restored afterwards): on
    crops of a few hundred thousand pixels its worker threads save little, and on a loaded
    machine waiting for them costs more than the work (measured on two shared cores: median
    17 ms with one thread, 28 ms with two, for the same 15 ms of work)."""
    import cv2

    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(threads)


def _areas(points: np.ndarray, seqs: Sequences) -> list[float]:
    """:func:`..edges_from_mask._polygon_area` of closed polylines laid end to end (each sum
    over a polyline's own fresh array, as the readable code sums it)."""
    x, y = points[:, 0], points[:, 1]
    nxt = seqs.neighbour(1)
    terms = x * y[nxt] - x[nxt] * y
    return [0.5 * float(np.sum(terms[a:a + n].copy())) for a, n in zip(seqs.starts, seqs.lengths)]


def _material_on_left(points: np.ndarray, seqs: Sequences, part: PartMask) -> np.ndarray:
    """:func:`..edges_from_mask.material_on_left` of closed borders laid end to end, probing
    the crop of the mask."""
    d = points[seqs.neighbour(1)] - points[seqs.neighbour(-1)]
    norm = np.hypot(d[:, 0], d[:, 1])
    outward = np.stack([d[:, 1], -d[:, 0]], axis=1) / np.where(norm > 0, norm, 1.0)[:, None]
    ok = np.hypot(outward[:, 0], outward[:, 1]) > 0
    probe = np.rint(points[ok] - SIDE_PROBE_PX * outward[ok]).astype(int)
    height, width = part.shape
    inside = (probe[:, 0] >= 0) & (probe[:, 0] < width) & (probe[:, 1] >= 0) & (probe[:, 1] < height)
    rows, cols, border = probe[inside, 1] - part.row0, probe[inside, 0] - part.col0, seqs.seq[ok][inside]
    h, w = part.mask.shape
    in_crop = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    hits = np.zeros(len(rows), dtype=bool)
    hits[in_crop] = part.mask[rows[in_crop], cols[in_crop]]
    count = len(seqs.lengths)
    return np.bincount(border, weights=hits, minlength=count) * 2 > np.bincount(border, minlength=count)


def at(curve: ClosedCurve, t: np.ndarray) -> np.ndarray:
    """``curve.at(t)``, without the modulo where every arc length is already in
    [0, perimeter) (where it changes nothing)."""
    t = np.asarray(t, float)
    if t.size and not (t.min() >= 0.0 and t.max() < curve.period):
        t = np.mod(t, curve.period)
    return np.stack([np.interp(t, curve.s, curve.closed[:, 0]), np.interp(t, curve.s, curve.closed[:, 1])], axis=-1)


def smooth_all(rings: list[np.ndarray], spacing: float, smoothing: float, pixel_size: float) -> list[ClosedCurve]:
    """:func:`..edges_from_mask.smooth_closed` of every ring."""
    dense, sigmas = [], []
    for p in rings:
        raw = ClosedCurve(p)
        step = min(spacing / 8, DENSE_STEP_PX * pixel_size)
        n_dense = max(int(math.ceil(raw.period / step)), MIN_EDGE_POINTS)
        dense.append(at(raw, np.linspace(0.0, raw.period, n_dense, endpoint=False)))
        sigmas.append(smoothing / (raw.period / n_dense))
    radii = [gaussian_radius(sigma) if sigma > 0 else None for sigma in sigmas]
    for radius in sorted(set(r for r in radii if r is not None)):
        group = [i for i, r in enumerate(radii) if r == radius]
        # coordinates along the last axis, each edge extended periodically by the radius
        ext = np.concatenate([dense[i][np.mod(np.arange(-radius, len(dense[i]) + radius), len(dense[i]))]
                              for i in group]).T.copy()
        blocks = [len(dense[i]) + 2 * radius for i in group]
        n = ext.shape[1] - 2 * radius
        per_edge = np.array([gaussian_weights(sigmas[i], radius)[radius:] for i in group])  # (edges, radius + 1)
        weights = np.repeat(per_edge.T, blocks, axis=1)[:, :n]
        out = correlate_symmetric(ext, weights, radius, n)
        start = 0
        for i, block in zip(group, blocks):
            dense[i] = out[:, start:start + len(dense[i])].T
            start += block
    return [ClosedCurve(d) for d in dense]


def closed_geometry(points: np.ndarray, lengths, window: int):
    """:func:`..edges_from_mask.edge_geometry` of closed edges laid end to end: tangents,
    outward normals and signed curvature."""
    seqs = Sequences(lengths, closed=True)
    delta = points[seqs.neighbour(window)] - points[seqs.neighbour(-window)]
    theta = np.arctan2(delta[:, 1], delta[:, 0])
    tangents = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    return tangents, outward_normals(tangents), _curvature(points, theta, seqs.neighbour(1), seqs.neighbour(-1))


def _curvature(points: np.ndarray, theta: np.ndarray, nxt: np.ndarray, prv: np.ndarray) -> np.ndarray:
    chord = np.hypot(*(points[nxt] - points[prv]).T)
    return -1.0 * _wrap(theta[nxt] - theta[prv]) / chord


def corner_vertices(curve: ClosedCurve, corners: np.ndarray, clearance: float, spacing: float):
    """:func:`..edges_from_mask.corner_vertices`, all corners of an edge at once."""
    k = len(corners)
    p = at(curve, np.concatenate([corners, corners - clearance, corners + clearance,
                                 corners - clearance - spacing, corners + clearance + spacing]))
    vertices, p1, p2, q1, q2 = (p[i * k:(i + 1) * k] for i in range(5))
    t1, t2 = p1 - q1, q2 - p2
    t1 = t1 / np.hypot(t1[:, 0], t1[:, 1])[:, None]
    t2 = t2 / np.hypot(t2[:, 0], t2[:, 1])[:, None]
    det = t1[:, 0] * t2[:, 1] - t1[:, 1] * t2[:, 0]
    r = p2 - p1
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (r[:, 0] * t2[:, 1] - r[:, 1] * t2[:, 0]) / det
        v = (t1[:, 0] * r[:, 1] - t1[:, 1] * r[:, 0]) / det
    reach = clearance + spacing
    ok = (np.abs(det) >= PARALLEL_DETERMINANT) & (u >= 0) & (u <= reach) & (v >= 0) & (v <= reach)
    vertices = vertices.copy()
    vertices[ok] = p1[ok] + u[ok, None] * t1[ok]
    return vertices, np.where(ok, u - clearance, 0.0), np.where(ok, v - clearance, 0.0)


def piece_arc_lengths(curve: ClosedCurve, corners, before, after, params: VisionParams, pixel_size: float,
                      from_first: bool) -> list[tuple[np.ndarray, float, float]]:
    """Arc lengths of each piece's points (see :func:`..edges_from_mask.corner_pieces`), with
    the piece's first and last corner."""
    ends = np.concatenate([corners[1:], [corners[0] + curve.period]])
    out = []
    for k, (start, end) in enumerate(zip(corners, ends)):
        gain_start, gain_end = after[k], before[(k + 1) % len(corners)]
        n = analytic_point_count(end - start + gain_start + gain_end, params, pixel_size)
        offsets = params.spacing * np.arange(1, max(n, 0) + 1, dtype=float)
        out.append((start - gain_start + offsets if from_first else (end + gain_end - offsets)[::-1], start, end))
    return out


def _fit(x: np.ndarray, on_curve: np.ndarray) -> np.ndarray:
    """Least-squares quadratic coefficients (n, 3, 2) of the samples ``on_curve`` (n, m, 2)
    at the scaled arc lengths ``x`` (n, m): the readable code's ``einsum`` normal equations
    of the design (1, x, x^2) and ``solve``, for all points at once. ``einsum`` sums the m
    samples one after the other; so does a sum over the first axis of a C-ordered (m, n)
    array, except for n = 1, where that axis is contiguous and numpy sums it pairwise: a lone
    point goes through ``einsum`` itself."""
    if len(x) == 1:
        design = np.stack([np.ones_like(x), x, x * x], axis=2)
        return np.linalg.solve(np.einsum("nmi,nmj->nij", design, design), np.einsum("nmi,nmk->nik", design, on_curve))
    x = np.ascontiguousarray(x.T)
    columns = (None, x, x * x)
    targets = [np.ascontiguousarray(on_curve[:, :, k].T) for k in range(2)]
    normal = np.empty((x.shape[1], 3, 3))
    rhs = np.empty((x.shape[1], 3, 2))
    for i in range(3):
        for j in range(i, 3):
            if columns[i] is None:
                products = np.ones_like(x) if columns[j] is None else columns[j]
            else:
                products = columns[i] * columns[j]
            normal[:, i, j] = normal[:, j, i] = products.sum(axis=0)
        for k, target in enumerate(targets):
            rhs[:, i, k] = (target if columns[i] is None else columns[i] * target).sum(axis=0)
    return np.linalg.solve(normal, rhs)


def piece_geometry(curves: list[ClosedCurve], pieces: list[list[tuple[np.ndarray, float, float]]],
                   window: int, spacing: float, clearance: float):
    """:func:`..edges_from_mask.piece_geometry` and ``piece_curvature`` of every piece of every
    edge: points, tangents and curvature laid end to end, and the pieces' lengths."""
    t = np.concatenate([p[0] for edge in pieces for p in edge] or [np.zeros(0)])
    lengths = np.array([len(p[0]) for edge in pieces for p in edge], dtype=np.int64)
    if len(t) == 0:
        empty = np.zeros((0, 2))
        return empty, empty, np.zeros(0), lengths
    start = np.repeat([p[1] for edge in pieces for p in edge], lengths)
    end = np.repeat([p[2] for edge in pieces for p in edge], lengths)
    clr = np.minimum(clearance, 0.25 * (end - start))
    lo, hi = start + clr, end - clr
    width = np.minimum(2 * ((window + 1) * spacing), hi - lo)
    a = np.clip(t - 0.5 * width, lo, hi - width)
    b = a + width
    u = np.linspace(0.0, 1.0, FIT_SAMPLES)[None, :] * (b - a)[:, None] + a[:, None]
    x = (u - t[:, None]) / spacing
    on_curve, at_t = np.empty(u.shape + (2,)), np.empty((len(t), 2))
    i = 0
    for curve, edge in zip(curves, pieces):
        n = sum(len(p[0]) for p in edge)
        on_curve[i:i + n] = at(curve, u[i:i + n])
        at_t[i:i + n] = at(curve, t[i:i + n])
        i += n
    coef = _fit(x, on_curve)
    tangents = coef[:, 1] / np.hypot(coef[:, 1, 0], coef[:, 1, 1])[:, None]
    rounded = (t < start + clearance) | (t > end - clearance)
    points = np.where(rounded[:, None], coef[:, 0], at_t)
    # curvature from the tangents, neighbours clamped to the piece (zero on a one-point piece)
    seqs = Sequences(lengths[lengths > 0], closed=False)
    curvature = np.zeros(len(t))
    first, last = seqs.starts[seqs.seq], seqs.starts[seqs.seq] + seqs.n - 1
    nxt, prv = np.minimum(np.arange(len(t)) + 1, last), np.maximum(np.arange(len(t)) - 1, first)
    theta = np.arctan2(tangents[:, 1], tangents[:, 0])
    several = seqs.n > 1
    curvature[several] = _curvature(points, theta, nxt[several], prv[several])
    return points, tangents, curvature, lengths


def _assemble(piece_points, piece_tangents, piece_curvature, lengths, corner_points, corner_curvature, runs):
    """The readable ``corner_anchored_edge``'s lists for one edge: each piece between the
    vertices of its corners (each vertex twice in a row), and the segments (kind, indices)."""
    points, tangents, curvature, segments = [], [], [], []
    offset, start = 0, 0
    count = len(lengths)
    for k, n in enumerate(lengths):
        k_end = (k + 1) % count
        piece = slice(start, start + n)
        if n:
            first, last = piece_tangents[start], piece_tangents[start + n - 1]
        else:
            chord = corner_points[k_end] - corner_points[k]
            first = last = chord / max(float(np.hypot(*chord)), MIN_CHORD)
        points += [corner_points[k:k + 1], piece_points[piece], corner_points[k_end:k_end + 1]]
        tangents += [first[None], piece_tangents[piece], last[None]]
        curvature += [corner_curvature[k:k + 1], piece_curvature[piece], corner_curvature[k_end:k_end + 1]]
        segments += [(kind, offset + 1 + idx) for kind, idx in runs[k]]
        offset += n + 2
        start += n
    tangents = np.concatenate(tangents)
    return np.concatenate(points), tangents, outward_normals(tangents), np.concatenate(curvature), segments


def _oriented_borders(part: PartMask, params: VisionParams) -> list[np.ndarray]:
    """The traced borders, largest first, material on the left (as the readable code orders them)."""
    borders = trace_part(part, params)
    if not borders:
        raise ImageError("no closed border found in the part mask")
    seqs = Sequences([len(uv) for uv in borders], closed=True)
    points = np.concatenate(borders)
    big = [i for i, area in enumerate(_areas(points, seqs)) if abs(area) >= params.min_region_area_px]
    if not big:
        raise ImageError("every border in the image is smaller than min_region_area_px")
    left = _material_on_left(points, seqs, part)
    oriented = [borders[i] if left[i] else borders[i][::-1] for i in big]
    areas = [abs(a) for a in _areas(np.concatenate(oriented), Sequences([len(uv) for uv in oriented], closed=True))]
    largest = int(np.argmax(areas))
    return [oriented[largest]] + [uv for i, uv in enumerate(oriented) if i != largest]


def _anchored(curves, corners, params: VisionParams, window: int, px: float, from_first: bool) -> list:
    """The readable ``corner_anchored_edge`` of every edge with corners (pieces of all of
    them fitted at once): (points, tangents, normals, curvature, segments) per edge."""
    clearance = params.corner_clearance_px * px
    vertex_data = [corner_vertices(c, k[0], clearance, params.spacing) for c, k in zip(curves, corners)]
    pieces = [piece_arc_lengths(c, k[0], before, after, params, px, from_first)
              for c, k, (_, before, after) in zip(curves, corners, vertex_data)]
    points, tangents, curvature, lengths = piece_geometry(curves, pieces, window, params.spacing, clearance)
    runs = split_all(curvature, lengths, params, window, closed=False)
    out, start, piece = [], 0, 0
    for (vertices, _, _), edge_pieces, (_, corner_curvature) in zip(vertex_data, pieces, corners):
        k = len(edge_pieces)
        n = int(lengths[piece:piece + k].sum())
        out.append(_assemble(points[start:start + n], tangents[start:start + n], curvature[start:start + n],
                             lengths[piece:piece + k], vertices, corner_curvature, runs[piece:piece + k]))
        start, piece = start + n, piece + k
    return out


def _closed(curves, params: VisionParams, window: int, px: float) -> list:
    """The readable ``closed_edge`` of every edge without corners (all at once)."""
    counts = [closed_point_count(c.period, params, px) for c in curves]
    points = np.concatenate([at(c, np.arange(n) * (c.period / n)) for c, n in zip(curves, counts)])
    tangents, normals, curvature = closed_geometry(points, counts, window)
    runs = split_all(curvature, counts, params, window, closed=True)
    bounds = np.cumsum([0] + counts)
    return [(points[a:b], tangents[a:b], normals[a:b], curvature[a:b], r)
            for a, b, r in zip(bounds[:-1], bounds[1:], runs)]


def edge_model_fast(part: PartMask, scale: ImageScale, params: VisionParams, frame: str = "C",
                    depth_ratio: Optional[Callable[[np.ndarray, np.ndarray], np.ndarray]] = None) -> EdgeModel:
    """:func:`..edges_from_mask.edge_model_from_mask` of the mask and coverage of ``part``."""
    import shapely

    window, px = params.window(scale.pixel_size), scale.pixel_size
    rings = []
    for uv in _oriented_borders(part, params):
        p = scale.to_table(uv, part.shape)
        rings.append(p * depth_ratio(uv, outward_normals_px(uv))[:, None] if depth_ratio is not None else p)
    curves = smooth_all(rings, params.spacing, params.contour_smoothing_px * px, px)
    corners = [(np.zeros(0), np.zeros(0))] * len(curves)
    if params.corner_anchored:
        ts = [uniform_arc_lengths(curve, params.spacing) for curve in curves]
        _, _, kappa = closed_geometry(np.concatenate([at(c, t) for c, t in zip(curves, ts)]), [len(t) for t in ts],
                                      window)
        bounds = np.cumsum([0] + [len(t) for t in ts])
        corners = [corners_from_curvature(c, kappa[bounds[i]:bounds[i + 1]], ts[i], params, window)
                   for i, c in enumerate(curves)]
    anchored = [i for i in range(len(curves)) if len(corners[i][0])]
    plain = [i for i in range(len(curves)) if not len(corners[i][0])]
    geometry = {}
    if anchored:
        geometry.update(zip(anchored, _anchored([curves[i] for i in anchored], [corners[i] for i in anchored],
                                                params, window, px, frame in FRAMES_Z_UP)))
    if plain:
        geometry.update(zip(plain, _closed([curves[i] for i in plain], params, window, px)))
    edges, segments = [], []
    for rank in range(len(curves)):
        points, tangents, normals, curvature, runs = geometry[rank]
        kind = OUTSIDE if rank == 0 else HOLE
        edges.append(Edge(kind, points, tangents, normals, curvature))
        for seg_kind, idx in runs:
            segments.append(Segment(kind=seg_kind, edge_index=rank, edge_kind=kind, contacts=points[idx],
                                    tangents=tangents[idx], normals=normals[idx], curvature=curvature[idx],
                                    point_indices=idx))
    material = shapely.make_valid(shapely.Polygon(rings[0], rings[1:]))
    if material.geom_type != "Polygon":
        material = max(getattr(material, "geoms", [material]), key=lambda g: g.area)
    return EdgeModel(edges=tuple(edges), segments=tuple(segments), spacing=params.spacing,
                     material=material, frame=frame, pixel_size=scale.pixel_size, source="image",
                     info={"image_shape": list(part.shape), "pixel_size": scale.pixel_size})
