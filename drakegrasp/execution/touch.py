"""Touch localisation: the part's pose error that the camera leaves, measured by touching its edge.

A camera plan puts the part where the image says it is; a few millimetres of error in that pose
move a fingertip planned for a hole of about its own size onto the part beside it (docs/limits.md).
Before the grasp, the fingers touch the part's outer edge at sites chosen on the camera's outline
(:func:`touch_sites`): each fingertip is lowered ``touch_standoff`` outside the believed edge and
moves along the edge's inward normal until it meets the part. Each touch measures how far the
true edge lies from the believed one along that normal. The correction that carries the believed
part onto the true one is a similarity (:class:`Correction`: a shift, a turn and a scale about the
outline's centroid), since the camera's errors in its height and focal length scale the outline it
sees (a 1.3 % scale moves a hole 100 mm from the centre by 1.3 mm); four touches whose normals do
not all meet in one point fix it (:func:`estimate_correction`), and the grasp planned on the
camera's outline is carried with it (:func:`corrected_points`). With only three touches left (one
failed) the scale is kept as the camera has it.

A site's edge must be straight for ``touch_edge_margin`` on either side (a line through the
outline's points there within ``touch_flatness``), so that the pose error slides the touch along
one line; its fingertip must be lowered clear of the part and meet the believed part first at the
site. Of the candidate sites, the ``touch_count`` chosen make the correction best determined: the
largest smallest singular value of the touches' Jacobian (:func:`jacobian`), the turn and the scale
taken as the displacements they give at the outline's radius of gyration (lengths, like the
shift). Directions the touches cannot see (a disc's turn) are left uncorrected: their singular
values fall below ``touch_min_singular``.

Plain numbers and shapely: no pydrake. Every length in metres, every angle in radians.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Optional

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import LineString, Point

#: At most this many candidate sites (evenly along the outline) enter the exhaustive choice.
MAX_CANDIDATES = 36
#: Gauss-Newton iterations of :func:`estimate_correction` at most, and the step (m, or m of arc at
#: the radius of gyration) below which it stops.
MAX_ITERATIONS = 12
STEP_TOLERANCE = 1e-8
#: A touch meets the believed part "at the site" when its first contact lies this close (m) to it.
SITE_TOLERANCE = 0.2e-3
#: Points of the outline read along a site's edge (over twice ``touch_edge_margin``) for its straightness.
EDGE_SAMPLES = 17
#: Segments per quarter circle of the grown outlines' round corners.
QUAD_SEGMENTS = 32


@dataclass(frozen=True)
class TouchSite:
    """One touch: the believed edge point ``point`` and its outward normal ``normal`` (2D), the
    fingertip's start ``start`` (its centre, ``standoff`` plus its radius out along the normal) and
    the travel (m) to the believed edge along ``-normal``."""

    point: tuple[float, float]
    normal: tuple[float, float]
    start: tuple[float, float]
    travel: float

    def to_dict(self) -> dict:
        return {"point": list(self.point), "normal": list(self.normal), "start": list(self.start),
                "travel": self.travel}


@dataclass(frozen=True)
class Correction:
    """The correction from the believed part to the true one: a turn ``dtheta`` and a scale
    ``1 + dscale`` about ``centre``, then a shift ``(dx, dy)`` (believed point p ->
    (1 + dscale) R(dtheta) (p - centre) + centre + d). ``observed`` is how many of its directions
    the touches determined (4 normally); ``residual`` (m) the largest difference left between
    the measured and the predicted travels."""

    dx: float
    dy: float
    dtheta: float
    dscale: float
    centre: tuple[float, float]
    observed: int
    residual: float

    def matrix(self) -> np.ndarray:
        """The 3 x 3 homogeneous transform of the correction."""
        c, s = np.cos(self.dtheta), np.sin(self.dtheta)
        A = (1.0 + self.dscale) * np.array([[c, -s], [s, c]])
        centre = np.asarray(self.centre, float)
        X = np.eye(3)
        X[:2, :2] = A
        X[:2, 2] = centre - A @ centre + (self.dx, self.dy)
        return X

    def to_dict(self) -> dict:
        return {"dx": self.dx, "dy": self.dy, "dtheta": self.dtheta, "dscale": self.dscale,
                "centre": list(self.centre), "observed": self.observed, "residual": self.residual}


def corrected_points(points, correction: Correction) -> np.ndarray:
    """Points (N x 2) carried by the correction."""
    X = correction.matrix()
    return np.asarray(points, float) @ X[:2, :2].T + X[:2, 2]


def corrected_vectors(vectors, correction: Correction) -> np.ndarray:
    """Unit directions (N x 2) turned by the correction (a scale does not change a direction)."""
    c, s = np.cos(correction.dtheta), np.sin(correction.dtheta)
    return np.asarray(vectors, float) @ np.array([[c, -s], [s, c]]).T


def corrected_geometry(geometry, correction: Correction):
    """A shapely geometry carried by the correction."""
    X = correction.matrix()
    return shapely.affinity.affine_transform(geometry, [X[0, 0], X[0, 1], X[1, 0], X[1, 1], X[0, 2], X[1, 2]])


def first_touch_travel(grown, start: np.ndarray, direction: np.ndarray, limit: float) -> Optional[float]:
    """How far (m) a fingertip centre moves from ``start`` along ``direction`` before it enters
    ``grown`` (the part grown by the fingertip's radius), or None within ``limit``. A start inside
    ``grown`` gives 0 (the fingertip is lowered onto the part)."""
    start = np.asarray(start, float)
    if grown.contains(Point(start)):
        return 0.0
    hit = LineString([start, start + limit * np.asarray(direction, float)]).intersection(grown.boundary)
    if hit.is_empty:
        return None
    points = shapely.get_coordinates(hit)
    return float(np.min(np.linalg.norm(points - start, axis=1)))


def _outer_ring(material):
    """The exterior ring of the material's largest polygon, counter-clockwise."""
    polygons = list(getattr(material, "geoms", [material]))
    largest = max(polygons, key=lambda p: p.area)
    return shapely.geometry.polygon.orient(largest, 1.0).exterior


def _candidates(material, radius: float, params) -> list[TouchSite]:
    """Sites every ``touch_site_spacing`` along the outer edge where a touch can be made."""
    ring = _outer_ring(material)
    grown = material.buffer(radius, quad_segs=QUAD_SEGMENTS)
    standoff = params.touch_standoff
    sites = []
    for p, normal in zip(*_straight_places(ring, material, params)):
        start = p + (radius + standoff) * normal
        travel = first_touch_travel(grown, start, -normal, 2.0 * standoff)
        if travel is None or travel <= 0.0 or abs(travel - standoff) > SITE_TOLERANCE:
            continue  # lowered onto the part, or another part of the edge is met first
        sites.append(TouchSite(tuple(map(float, p)), tuple(map(float, normal)), tuple(map(float, start)), travel))
    return sites


def _straight_places(ring, material, params) -> tuple[np.ndarray, np.ndarray]:
    """The points every ``touch_site_spacing`` along the (counter-clockwise) ``ring`` whose edge is
    straight for ``touch_edge_margin`` on either side, and their outward normals: the ring's
    points there (``EDGE_SAMPLES`` along it, and its vertices within the margin) lie within
    ``touch_flatness`` of the line through them, and the ring does not turn back within it."""
    margin, length = params.touch_edge_margin, ring.length
    s = np.arange(0.0, length, params.touch_site_spacing)
    u = np.linspace(-margin, margin, EDGE_SAMPLES)
    along = _along(ring, (s[:, None] + u[None, :]) % length)
    p = along[:, EDGE_SAMPLES // 2]
    mean = along.mean(axis=1)
    vt = np.linalg.svd(along - mean[:, None, :], full_matrices=False)[2]
    chord = along[:, -1] - along[:, 0]
    tangent = vt[:, 0] * np.sign(np.einsum("ij,ij->i", vt[:, 0], chord))[:, None]
    across = vt[:, 1]
    offsets = np.einsum("nkj,nj->nk", along - mean[:, None, :], across)
    vertices = np.asarray(ring.coords)[:-1]
    near = np.linalg.norm(vertices[None, :, :] - p[:, None, :], axis=2) <= margin
    vertex_offsets = np.einsum("nmj,nj->nm", vertices[None, :, :] - mean[:, None, :], across)
    high = np.maximum(offsets.max(axis=1), np.where(near, vertex_offsets, -np.inf).max(axis=1))
    low = np.minimum(offsets.min(axis=1), np.where(near, vertex_offsets, np.inf).min(axis=1))
    normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])  # outward on a counter-clockwise ring
    outside = ~shapely.contains_xy(material, *(p + 1e-4 * normal).T)
    keep = (high - low <= params.touch_flatness) & (np.linalg.norm(chord, axis=1) >= 1.5 * margin) & outside
    return p[keep], normal[keep]


def _along(ring, distances: np.ndarray) -> np.ndarray:
    """The ring's points at arc lengths ``distances`` (any shape, m, within its length): shape + (2,)."""
    xy = np.asarray(ring.coords)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    return np.stack([np.interp(distances, arc, xy[:, 0]), np.interp(distances, arc, xy[:, 1])], axis=-1)


def radius_of_gyration(material) -> tuple[np.ndarray, float]:
    """The material's centroid and its area's radius of gyration about it (m)."""
    centre = np.asarray(material.centroid.coords[0])
    polygons = list(getattr(material, "geoms", [material]))
    second = 0.0
    for polygon in polygons:
        for ring, sign in [(polygon.exterior, 1.0)] + [(r, -1.0) for r in polygon.interiors]:
            xy = np.asarray(shapely.geometry.polygon.orient(shapely.Polygon(ring), 1.0).exterior.coords) - centre
            x0, y0, x1, y1 = xy[:-1, 0], xy[:-1, 1], xy[1:, 0], xy[1:, 1]
            cross = x0 * y1 - x1 * y0
            second += sign * float(np.sum(cross * (x0 ** 2 + x0 * x1 + x1 ** 2 + y0 ** 2 + y0 * y1 + y1 ** 2))) / 12.0
    return centre, float(np.sqrt(max(second, 0.0) / material.area))


def jacobian(sites, centre: np.ndarray, length: float) -> np.ndarray:
    """The touches' travels' first-order change (rows) with the correction (dx, dy, length dtheta,
    length dscale): the edge at p moves by d + dtheta k x r + dscale r (r = p - centre), so the
    travel shortens by that motion's part along the outward normal n."""
    rows = []
    for site in sites:
        r, n = np.asarray(site.point) - centre, np.asarray(site.normal)
        rows.append([-n[0], -n[1], -(r[0] * n[1] - r[1] * n[0]) / length, -float(np.dot(r, n)) / length])
    return np.array(rows)


#: The corrections' models, richest first: the columns of :func:`jacobian` each estimates (shift x
#: and y, turn, scale). Localisation takes the first whose chosen sites see all its directions.
MODELS = {"shift, turn and scale": (0, 1, 2, 3), "shift and turn": (0, 1, 2), "shift and scale": (0, 1, 3),
          "shift": (0, 1)}


def touch_sites(material, radius: float, params) -> tuple[list[TouchSite], float, str]:
    """The ``touch_count`` touch sites on ``material`` (the believed part, a shapely geometry) for
    a fingertip of ``radius``, the smallest singular value of their Jacobian (:func:`jacobian`) and
    the correction's model (a key of ``MODELS``): the richest model for which some sites give a
    smallest singular value of at least ``touch_min_singular``, and the sites that give the
    largest. No sites (and model "") where the outer edge has too few straight, clear places or
    none that fix the shift."""
    count = int(params.touch_count)
    candidates = _candidates(material, radius, params)
    if len(candidates) < count:
        return [], 0.0, ""
    step = max(1, int(np.ceil(len(candidates) / MAX_CANDIDATES)))
    candidates = candidates[::step]
    centre, length = radius_of_gyration(material)
    J = jacobian(candidates, centre, length)
    sets = np.array(list(itertools.combinations(range(len(candidates)), count)))
    for model, columns in MODELS.items():
        smallest = np.linalg.svd(J[sets][:, :, columns], compute_uv=False)[:, -1]
        best = int(np.argmax(smallest))
        if smallest[best] >= params.touch_min_singular:
            return [candidates[i] for i in sets[best]], float(smallest[best]), model
    return [], 0.0, ""


def estimate_correction(material, radius: float, sites, travels, params, model: str) -> Correction:
    """The correction of ``model`` (a key of ``MODELS``) that makes the touches' predicted
    travels on ``material`` (the believed part) equal the measured ``travels`` (m, per site: how
    far each fingertip moved before it met the true part), by Gauss-Newton on the predicted
    travels. Where the touches do not see every direction of the model (one of four touches
    failed), the next model in ``MODELS`` that they see is taken; ``observed`` says how many
    directions were estimated (0: none, the camera's pose is kept)."""
    centre, length = radius_of_gyration(material)
    J = jacobian(sites, centre, length)
    names = list(MODELS)
    columns = ()
    for name in names[names.index(model):]:
        cols = MODELS[name]
        if len(sites) >= len(cols) and np.linalg.svd(J[:, cols], compute_uv=False)[-1] >= params.touch_min_singular:
            columns = cols
            break
    x = np.zeros(4)
    if not columns:
        return _correction(x, centre, length, 0, np.nan)
    pinv = np.linalg.pinv(J[:, columns])
    measured = np.asarray(travels, float)
    limit = 4.0 * params.touch_standoff
    residual = np.inf
    for _ in range(MAX_ITERATIONS):
        grown = corrected_geometry(material, _correction(x, centre, length, 0, 0.0)).buffer(
            radius, quad_segs=QUAD_SEGMENTS)
        r = measured - np.array([_travel_or_limit(grown, s, limit) for s in sites])
        residual = float(np.max(np.abs(r)))
        step = pinv @ r
        x[list(columns)] += step
        if np.linalg.norm(step) < STEP_TOLERANCE:
            break
    return _correction(x, centre, length, len(columns), residual)


def _correction(x: np.ndarray, centre: np.ndarray, length: float, observed: int, residual: float) -> Correction:
    return Correction(float(x[0]), float(x[1]), float(x[2] / length), float(x[3] / length),
                      tuple(float(c) for c in centre), observed, residual)


def _travel_or_limit(grown, site: TouchSite, limit: float) -> float:
    travel = first_touch_travel(grown, np.asarray(site.start), -np.asarray(site.normal), limit)
    return limit if travel is None else travel


@dataclass
class Localisation:
    """What the touches found: the sites, each touch's measured travel (m; None: it met nothing
    within twice the standoff; 0: its fingertip was lowered onto the part), the sites' smallest
    singular value, the correction's model (a key of ``MODELS``) and the correction from the
    touches that met the part (None where they do not fix its shift: the grasp then goes where
    the camera put it). ``reason`` names the touches that failed."""

    sites: list[TouchSite]
    travels: list[Optional[float]]
    singular: float
    model: str
    correction: Optional[Correction]
    reason: str = ""

    def to_dict(self) -> dict:
        return {"sites": [s.to_dict() for s in self.sites], "travels": list(self.travels),
                "singular": self.singular, "model": self.model,
                "correction": None if self.correction is None else self.correction.to_dict(), "reason": self.reason}


def localisation_of(material, radius: float, sites, singular: float, model: str, travels, params) -> Localisation:
    """The localisation from the touches' measured ``travels`` at ``sites`` chosen for ``model``
    (:func:`touch_sites`; see :class:`Localisation`)."""
    travels = [None if t is None else float(t) for t in travels]
    if not sites:
        return Localisation([], [], 0.0, "", None, "the outer edge has no straight places that fix the part's shift")
    failed = [(k, "met nothing within " f"{2 * params.touch_standoff * 1e3:g} mm" if t is None else
               "was lowered onto the part") for k, t in enumerate(travels) if t is None or t <= 0.0]
    why = "; ".join(f"touch {k + 1} {what}" for k, what in failed)
    good = [k for k in range(len(sites)) if k not in {f for f, _ in failed}]
    correction = estimate_correction(material, radius, [sites[k] for k in good], [travels[k] for k in good],
                                     params, model)
    if correction.observed == 0:
        return Localisation(list(sites), travels, singular, model, None, why)
    return Localisation(list(sites), travels, singular, model, correction, why)


def touched_travel(true_grown, site: TouchSite, params) -> Optional[float]:
    """The travel of a touch at ``site`` on the part grown by the fingertip's radius
    (``true_grown``): the planar model of the cell's touch, without its sensing error."""
    return first_touch_travel(true_grown, np.asarray(site.start), -np.asarray(site.normal), 2.0 * params.touch_standoff)
