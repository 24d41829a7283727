"""Grasp points on the object grown by the finger radius (method.md section 2).

For every edge point of every segment: the contact c, tangent t, outward
normal n, the grasp point g = c + R_f n, and g moved by +dg and -dg along the
grown object. Contacts where the finger disc would overlap the material are
dropped here, so a segment keeps only the contacts a finger can reach; a
segment left with none takes no part in any grasp.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from itertools import combinations

import numpy as np

from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import CONCAVE, HOLE, EdgeModel, Segment, arc_offset_motion
from drakegrasp.geometry.shapes import Line

#: Segments of the grown object's round joins (per quarter circle) when the
#: material is buffered by R_f for the false-minimum test; chord error
#: R_f (1 - cos(pi / (4 * 32))), about 3e-4 R_f.
GROWN_OBJECT_QUAD_SEGMENTS = 32
#: Cell size of the containment raster, as a fraction of the edge point spacing s.
RASTER_CELL_FRACTION = 0.125
#: Width (cells) of the band around the grown object's boundary in which the raster
#: gives no answer and the exact polygon test decides; covers OpenCV's fill rule.
RASTER_BAND_CELLS = 3
#: Most cells a containment raster may have (larger parts use coarser cells).
RASTER_MAX_CELLS = 4_000_000


@dataclass(frozen=True, eq=False)
class GraspPointSet:
    """Feasible grasp points of all segments, concatenated (one row per contact)."""

    contacts: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    g: np.ndarray
    g_plus: np.ndarray
    g_minus: np.ndarray
    segment_of_point: np.ndarray
    """Kept-segment index (into ``segments``) of each row."""
    segments: tuple[int, ...]
    """Model segment indices that kept at least one feasible contact, in model order."""
    starts: np.ndarray
    """Row range of each kept segment: rows starts[i] .. starts[i+1]-1."""
    is_concave: np.ndarray
    is_hole: np.ndarray
    n_infeasible: int
    curvature: np.ndarray = None
    """Signed curvature (1/m, concave > 0) of the part's edge at each contact (step 4 "settled")."""
    end_distance: np.ndarray = None
    """(n, 2): distance (m) along its segment from each contact back to the segment's start and on
    to its end, in the direction of its tangent (+inf on a closed segment, which has none: a full
    circle, or a hole's edge traced as one run); see :func:`segment_end_distances`. None:
    unknown (no segment end margin applies)."""
    by_axis: dict = field(init=False)
    """name -> (x, y): the arrays g, g_plus, g_minus, tangents and normals axis by axis, and
    "motions": one (6, n) array, the x of g moved by -dg, 0, +dg, then their y."""

    def __post_init__(self):
        object.__setattr__(self, "by_axis", coordinates_by_axis(self))

    def rows(self, i: int) -> np.ndarray:
        return np.arange(self.starts[i], self.starts[i + 1])

    def counts(self) -> np.ndarray:
        return self._counts

    @cached_property
    def _counts(self) -> np.ndarray:
        return np.diff(self.starts)


def coordinates_by_axis(points) -> dict:
    """The coordinates of a point set (anything with g, g_plus, g_minus, tangents and normals
    as (n, 2) arrays) axis by axis, as contiguous 1-D arrays the array planners gather from;
    "motions" stacks g_minus, g and g_plus, their x then their y, as one (6, n) array."""
    by_axis = {name: tuple(np.ascontiguousarray(getattr(points, name)[:, k]) for k in range(2))
               for name in ("g", "g_plus", "g_minus", "tangents", "normals")}
    by_axis["motions"] = np.stack([points.g_minus[:, 0], points.g[:, 0], points.g_plus[:, 0],
                                   points.g_minus[:, 1], points.g[:, 1], points.g_plus[:, 1]])
    return by_axis


class GrownObject:
    """Queries on the material and the material grown by the finger radius."""

    def __init__(self, model: EdgeModel, params: PlannerParams):
        import shapely

        self._shapely = shapely
        self.material = model.material
        self.finger_radius = params.finger_radius
        self.tolerance = params.clearance_tolerance * model.spacing
        self.grown = model.material.buffer(params.finger_radius + self.tolerance,
                                           quad_segs=GROWN_OBJECT_QUAD_SEGMENTS)
        shapely.prepare(self.grown)
        self.raster = ContainmentRaster(self.grown, RASTER_CELL_FRACTION * model.spacing)
        """Settles :meth:`contains` away from the boundary (the compiled kernel reads it too)."""

    def clearance(self, centres: np.ndarray) -> np.ndarray:
        """Gap between a finger disc centred at each point and the material (m; < 0 overlaps)."""
        if len(centres) == 0:
            return np.zeros(0)
        return self._shapely.distance(self.material, self._shapely.points(centres)) - self.finger_radius

    def fits(self, centres: np.ndarray) -> np.ndarray:
        """Whether a finger disc centred at each point keeps a clearance >= -tolerance: the same
        answers as :meth:`fits_exact`, from the boundary segments near each point
        (:class:`BoundarySegments`); the exact distance decides the few points within
        ``FITS_EXACT_BAND`` of the threshold."""
        centres = np.asarray(centres, float).reshape(-1, 2)
        if len(centres) == 0:
            return np.zeros(0, dtype=bool)
        threshold = self.finger_radius - self.tolerance
        if not threshold > 0:
            return self.fits_exact(centres)
        distance = self.boundary.distance(centres, threshold + FITS_EXACT_BAND)
        distance[self._shapely.contains_xy(self._prepared_material, centres[:, 0], centres[:, 1])] = 0.0
        ok = distance >= threshold
        near = np.flatnonzero(np.abs(distance - threshold) <= FITS_EXACT_BAND)
        if len(near):
            ok[near] = self.fits_exact(centres[near])
        return ok

    def fits_exact(self, centres: np.ndarray) -> np.ndarray:
        """:meth:`fits` by GEOS's distance to the whole material (the readable version)."""
        return self.clearance(centres) >= -self.tolerance

    @cached_property
    def boundary(self) -> "BoundarySegments":
        return BoundarySegments(self.material, self.finger_radius)

    @cached_property
    def _prepared_material(self):
        self._shapely.prepare(self.material)  # an index for containment; the geometry is unchanged
        return self.material

    def contains_exact(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies inside the grown object (within the clearance tolerance)."""
        points = np.asarray(points, float).reshape(-1, 2)
        return self.contains_exact_xy(points[:, 0], points[:, 1])

    def contains_exact_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """:meth:`contains_exact` of points given as 1-D arrays of their coordinates."""
        return self._shapely.contains_xy(self.grown, x, y)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Same answers as :meth:`contains_exact`; a raster settles points away from the boundary."""
        points = np.asarray(points, float).reshape(-1, 2)
        return self.contains_xy(points[:, 0], points[:, 1])

    def contains_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """:meth:`contains` of points given as 1-D arrays of their coordinates."""
        state = self.raster.lookup_xy(x, y)
        unknown = np.flatnonzero(state == ContainmentRaster.UNKNOWN)
        inside = state == ContainmentRaster.INSIDE
        if len(unknown):
            inside[unknown] = self._shapely.contains_xy(self.grown, x[unknown], y[unknown])
        return inside


#: Points whose distance to the material, from the nearby boundary segments, lies within this
#: (m) of the fit threshold R_f - tol are decided by GEOS's distance to the whole material: the
#: two computations of a point-to-segment distance agree to about 1e-17 m at the parts' sizes,
#: so any difference in rounding cannot change an answer.
FITS_EXACT_BAND = 1e-12
#: Cell size of :class:`BoundarySegments`' grid, as a multiple of the finger radius.
BOUNDARY_CELL_FRACTION = 1.0


class BoundarySegments:
    """The material's boundary segments binned on a grid, for distances up to a cutoff.

    :meth:`distance` gives, for each point, the distance to the nearest boundary segment (the
    distance to the material for a point outside it), computed as GEOS computes a point's
    distance to a segment, when that is below the cutoff, and +inf otherwise.
    """

    def __init__(self, material, cell: float):
        import shapely

        rings = []
        for polygon in shapely.get_parts(material):
            rings += [np.asarray(polygon.exterior.coords)] + [np.asarray(r.coords) for r in polygon.interiors]
        a = np.concatenate([r[:-1] for r in rings]) if rings else np.zeros((0, 2))
        b = np.concatenate([r[1:] for r in rings]) if rings else np.zeros((0, 2))
        self.a, self.b = a, b
        self.cell = BOUNDARY_CELL_FRACTION * cell
        self._binned_for = None

    def _bin(self, cutoff: float) -> None:
        """Every segment in each cell its bounding box grown by ``cutoff`` overlaps (the grid's
        origin one cell beyond the grown boxes, so that every cell index is positive)."""
        self.origin = np.minimum(self.a.min(axis=0), self.b.min(axis=0)) - cutoff - self.cell
        lo = (np.minimum(self.a, self.b) - cutoff - self.origin) / self.cell
        hi = (np.maximum(self.a, self.b) + cutoff - self.origin) / self.cell
        c0, c1 = np.floor(lo).astype(np.int64), np.floor(hi).astype(np.int64)
        self.columns = int(c1[:, 0].max(initial=0)) + 2
        nx, ny = c1[:, 0] - c0[:, 0] + 1, c1[:, 1] - c0[:, 1] + 1
        count = nx * ny
        seg = np.repeat(np.arange(len(self.a)), count)
        k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        cx = c0[seg, 0] + k % nx[seg]
        cy = c0[seg, 1] + k // nx[seg]
        key = cy * self.columns + cx
        order = np.argsort(key, kind="stable")
        self.keys, self.segs = key[order], np.ascontiguousarray(seg[order], dtype=np.int64)
        self._binned_for = cutoff

    @cached_property
    def _ends(self) -> tuple:
        return tuple(np.ascontiguousarray(v) for v in (self.a[:, 0], self.a[:, 1], self.b[:, 0], self.b[:, 1]))

    def distance(self, points: np.ndarray, cutoff: float, compiled: bool | None = None) -> np.ndarray:
        """Distance (m) from each point (N x 2) to the nearest boundary segment, where below
        ``cutoff`` (m), else +inf. ``compiled``: the minimum over each point's segments in the
        compiled kernel (None: where it was built); the same distances either way."""
        out = np.full(len(points), np.inf)
        if len(self.a) == 0 or len(points) == 0:
            return out
        if self._binned_for != cutoff:
            self._bin(cutoff)
        cell = np.floor((points - self.origin) / self.cell).astype(np.int64)
        key = cell[:, 1] * self.columns + cell[:, 0]
        valid = (cell[:, 0] >= 0) & (cell[:, 0] < self.columns) & (cell[:, 1] >= 0)
        start = np.searchsorted(self.keys, key, side="left")
        stop = np.searchsorted(self.keys, key, side="right")
        stop[~valid] = start[~valid]
        count = stop - start
        if count.sum() == 0:
            return out
        from drakegrasp.planning import kernel

        if compiled if compiled is not None else kernel.available():
            nearest = np.empty(len(points))
            px, py = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
            kernel._kernel.segment_distance(px, py, len(points), start.astype(np.int64), count.astype(np.int64),
                                            self.segs, len(self.segs), *self._ends, len(self.a), nearest)
            return np.where(nearest < cutoff, nearest, np.inf)
        which = np.repeat(np.arange(len(points)), count)
        seg = self.segs[np.repeat(start - np.cumsum(count) + count, count) + np.arange(count.sum())]
        d = point_segment_distance(points[which], self.a[seg], self.b[seg])
        has = np.flatnonzero(count)
        nearest = np.minimum.reduceat(d, np.cumsum(count)[has] - count[has])
        out[has] = np.where(nearest < cutoff, nearest, np.inf)
        return out


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from each point p to the segment a b (all N x 2), by GEOS's rule
    (``Distance::pointToSegment``): to an end point when the projection falls outside the
    segment, else |cross| / |b - a| written as |s| sqrt(len2)."""
    px, py, ax, ay, bx, by = p[:, 0], p[:, 1], a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    dx, dy = bx - ax, by - ay
    len2 = dx * dx + dy * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        r = ((px - ax) * dx + (py - ay) * dy) / len2
        s = ((ay - py) * dx - (ax - px) * dy) / len2
        middle = np.abs(s) * np.sqrt(len2)
    to_a = np.hypot(px - ax, py - ay)
    to_b = np.hypot(px - bx, py - by)
    return np.where((len2 == 0) | (r <= 0), to_a, np.where(r >= 1, to_b, middle))


class ContainmentRaster:
    """Cells of a polygon's bounding box marked inside, outside, or near the boundary (unknown)."""

    OUTSIDE, INSIDE, UNKNOWN = 0, 1, 2

    def __init__(self, polygon, cell: float):
        import cv2

        xmin, ymin, xmax, ymax = polygon.bounds
        margin = (RASTER_BAND_CELLS + 2) * cell
        area = (xmax - xmin + 2 * margin) * (ymax - ymin + 2 * margin)
        cell = max(cell, float(np.sqrt(area / RASTER_MAX_CELLS)))
        margin = (RASTER_BAND_CELLS + 2) * cell
        self.origin = np.array([xmin - margin, ymin - margin])
        self.cell = cell
        self.shape = (int(np.ceil((ymax - ymin + 2 * margin) / cell)), int(np.ceil((xmax - xmin + 2 * margin) / cell)))
        grid = np.zeros(self.shape, np.uint8)
        shift = 8
        rings = [np.asarray(polygon.exterior.coords)] + [np.asarray(r.coords) for r in polygon.interiors]
        fixed = [np.rint(((r - self.origin) / cell - 0.5) * (1 << shift)).astype(np.int32).reshape(-1, 1, 2)
                 for r in rings]
        cv2.fillPoly(grid, fixed[:1], self.INSIDE, lineType=cv2.LINE_8, shift=shift)
        if len(fixed) > 1:
            cv2.fillPoly(grid, fixed[1:], self.OUTSIDE, lineType=cv2.LINE_8, shift=shift)
        cv2.polylines(grid, fixed, True, self.UNKNOWN, thickness=RASTER_BAND_CELLS, lineType=cv2.LINE_8,
                      shift=shift)
        # the margin keeps the band off the outermost cells, which lookups off the raster read
        assert not (grid[[0, -1]].any() or grid[:, [0, -1]].any())
        self.grid = grid

    def lookup(self, points: np.ndarray) -> np.ndarray:
        """State of the cell of each point; points off the raster are outside."""
        return self.lookup_xy(points[:, 0], points[:, 1])

    def lookup_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """:meth:`lookup` of points given as 1-D arrays of their coordinates."""
        rows, cols = self.shape
        col = np.floor((x - self.origin[0]) / self.cell)
        row = np.floor((y - self.origin[1]) / self.cell)
        np.clip(col, 0, cols - 1, out=col)
        np.clip(row, 0, rows - 1, out=row)
        return self.grid.ravel()[(row * cols + col).astype(np.intp)]


def _moved_on_edge_path(model: EdgeModel, seg: Segment, g_edge: np.ndarray, d: float) -> np.ndarray:
    """Move grasp points of an image segment by arc length d along the edge's offset polyline."""
    closed = np.vstack([g_edge, g_edge[:1]])
    step = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(step)])
    period = s[-1]
    target = s[seg.point_indices] + d
    target = np.mod(target, period)
    return np.stack([np.interp(target, s, closed[:, 0]), np.interp(target, s, closed[:, 1])], axis=1)


def segment_end_distances(model: EdgeModel, seg: Segment) -> np.ndarray:
    """(n, 2): distance (m) along ``seg`` from each of its contacts back to its start and on to its
    end, in the direction of travel (the contacts' tangents).

    An analytic side or arc ends at its vertices (arc lengths 0 and L): (s, L - s); a full circle
    has no end (+inf). An image segment is a run of edge points: its ends are taken half a
    spacing beyond its first and last points (where the run meets the next one, or the dropped
    points of a corner), distances measured along the edge's polyline; a run that covers its
    whole closed edge has no end (+inf).
    """
    if seg.primitive is not None:
        if _is_full_circle(seg.primitive):
            return np.full((seg.n_points, 2), np.inf)
        s = np.asarray(seg.arc_lengths, float)
        return np.stack([s, seg.primitive.length - s], axis=1)
    edge = model.edges[seg.edge_index]
    idx = np.asarray(seg.point_indices)
    n = len(edge.points)
    if len(idx) >= n:
        return np.full((len(idx), 2), np.inf)
    steps = np.linalg.norm(edge.points[(idx[1:]) % n] - edge.points[idx[:-1] % n], axis=1)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    return np.stack([along, along[-1] - along], axis=1) + 0.5 * model.spacing


def _is_full_circle(prim) -> bool:
    return not isinstance(prim, Line) and abs(abs(prim.sweep) - 2 * np.pi) < 1e-12


def segment_grasp_points(model: EdgeModel, seg: Segment, params: PlannerParams):
    """(g, g_plus, g_minus) of every contact of one segment, before feasibility."""
    r, dg = params.finger_radius, params.path_displacement
    g = seg.contacts + r * seg.normals
    if seg.primitive is not None:
        if isinstance(seg.primitive, Line):
            return g, g + dg * seg.tangents, g - dg * seg.tangents
        return g, arc_offset_motion(seg.primitive, g, dg), arc_offset_motion(seg.primitive, g, -dg)
    edge = model.edges[seg.edge_index]
    g_edge = edge.points + r * edge.normals
    return g, _moved_on_edge_path(model, seg, g_edge, dg), _moved_on_edge_path(model, seg, g_edge, -dg)


def grasp_point_set(model: EdgeModel, params: PlannerParams, grown: GrownObject) -> GraspPointSet:
    """Feasible grasp points of every segment of ``model``."""
    keep_rows, kept, n_infeasible = [], [], 0
    for index, seg in enumerate(model.segments):
        g, gp, gm = segment_grasp_points(model, seg, params)
        ok = grown.fits(g)
        n_infeasible += int(np.count_nonzero(~ok))
        if ok.any():
            keep_rows.append((seg, g[ok], gp[ok], gm[ok], ok, segment_end_distances(model, seg)[ok],
                              np.asarray(seg.curvature, float)[ok]))
            kept.append(index)
    counts = [int(np.count_nonzero(row[4])) for row in keep_rows]
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    def cat(values, width=2):
        return np.concatenate(values) if values else np.zeros((0, width))

    return GraspPointSet(
        contacts=cat([row[0].contacts[row[4]] for row in keep_rows]),
        tangents=cat([row[0].tangents[row[4]] for row in keep_rows]),
        normals=cat([row[0].normals[row[4]] for row in keep_rows]),
        g=cat([row[1] for row in keep_rows]),
        g_plus=cat([row[2] for row in keep_rows]),
        g_minus=cat([row[3] for row in keep_rows]),
        segment_of_point=np.repeat(np.arange(len(kept), dtype=np.int64), counts),
        segments=tuple(kept),
        starts=starts,
        is_concave=np.array([model.segments[i].kind == CONCAVE for i in kept], dtype=bool),
        is_hole=np.array([model.segments[i].edge_kind == HOLE for i in kept], dtype=bool),
        n_infeasible=n_infeasible,
        end_distance=np.concatenate([row[5] for row in keep_rows]) if keep_rows else np.zeros((0, 2)),
        curvature=np.concatenate([row[6] for row in keep_rows]) if keep_rows else np.zeros(0),
    )


def segment_combinations(points: GraspPointSet, n_fingers: int, mode: str) -> list[tuple[int, ...]]:
    """Which kept segments (indices into ``points.segments``) take part together (method.md 3)."""
    all_segments = range(len(points.segments))
    if mode == "all":
        return list(combinations(all_segments, n_fingers))
    concave = [i for i in all_segments if points.is_concave[i]]
    other = [i for i in all_segments if not points.is_concave[i]]
    if len(concave) >= n_fingers:
        return list(combinations(concave, n_fingers))
    return [tuple(sorted(concave + list(extra))) for extra in combinations(other, n_fingers - len(concave))]
