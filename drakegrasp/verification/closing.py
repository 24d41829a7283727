"""Fingers closed on the true part as the cell closes them: from the believed grasp points, along
the believed approach, until each fingertip meets the part.

A grasp planned from a camera image is believed to be where the image puts it. The hand does not
place its fingertips there: each finger comes in along its approach direction (the believed
inward normal, -n) and stops where its disc of radius R_f first touches the true part. That is the
grasp the part then feels: :func:`close_on_part` returns it, with the true contact (the part's
boundary point nearest the fingertip's centre) and the finger's approach direction as the
direction the finger pushes along (its servo knows only the believed normal).

Where the cell lowers each finger is its Drop point (``starts``: on the believed normal, beside
the believed contact, where the believed outline leaves the tip the most room). A finger whose
Drop point lies on the true part is lowered onto it (:func:`lowered_onto_part`: the grasp fails
there, whatever the fingers would do next); the others close from their Drop points. Without
``starts``, a finger believed inside the grown part (its believed point lies too deep) is backed
off along +n, at most ``BACK_OFF`` R_f, to where its disc just touches the part, and one believed
outside closes from its believed point (so a finger believed in a hole or bay starts there, not
across it). A finger that passes the part by within ``TRAVEL`` R_f ends its travel there without
a contact (the check then finds the grasp mobile).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Point
from shapely.ops import nearest_points

from drakegrasp.verification.verdict import GraspGeometry

#: How far (in R_f, along +n) a finger believed inside the grown part may back off to its touching point.
BACK_OFF = 4.0
#: Length (m) of the first step along a finger's approach used to tell whether it presses into the
#: part where it stands (far below any tolerance of the check).
PROBE_STEP = 1e-9
#: How far (in R_f, past the believed grasp point) a finger travels before it stops without a contact.
TRAVEL = 4.0
#: Segments per quarter circle of the grown part's round corners (the touching point's error is
#: R_f (1 - cos(pi / 4 / QUAD_SEGMENTS)), 0.2 micrometres for a 3.3 mm fingertip).
QUAD_SEGMENTS = 64


def close_on_part(material, grasp: GraspGeometry, finger_radius: float,
                  starts=None) -> tuple[GraspGeometry, tuple[bool, ...]]:
    """``grasp`` (believed, in the true part's frame) closed on ``material`` (a shapely Polygon of
    the true part, same frame): the closed grasp (true contacts, the fingertips' centres where
    they stopped, and the approach normals) and, per finger, whether it touched the part.
    ``starts`` (per finger, a point in the same frame or None) are where the fingers are lowered
    (their Drop points); a finger without one starts as the module docstring says."""
    r = float(finger_radius)
    grown = material.buffer(r, quad_segs=QUAD_SEGMENTS)
    boundary = material.boundary
    contacts, centres, touched = [], [], []
    starts = [None] * len(grasp.grasp_points) if starts is None else list(starts)
    for g, n, drop in zip(np.asarray(grasp.grasp_points, float), np.asarray(grasp.normals, float), starts):
        n = n / np.linalg.norm(n)
        start = _backed_off(grown, g, n, BACK_OFF * r) if drop is None else np.asarray(drop, float)
        centre = None if start is None else _first_touch(grown, start, -n, TRAVEL * r + float(np.dot(start - g, n)))
        touched.append(centre is not None)
        centre = g - TRAVEL * r * n if centre is None else centre
        contact = np.array(nearest_points(boundary, Point(centre))[0].coords[0])
        centres.append(centre)
        contacts.append(contact)
    return GraspGeometry.of(contacts, centres, grasp.normals, grasp.segments), tuple(touched)


def lowered_onto_part(material, starts, tip_radius: float) -> tuple[bool, ...]:
    """Per finger, whether its fingertip (a disc of ``tip_radius``) lowered at its start point
    (None: not known, False) would come down on ``material``."""
    return tuple(bool(s is not None and material.distance(Point(np.asarray(s, float))) < tip_radius)
                 for s in starts)


def _backed_off(grown, g: np.ndarray, n: np.ndarray, limit: float):
    """Where the finger starts: ``g`` if it is outside the grown part, else the first point along +n
    (within ``limit``) where it leaves it (None if it does not)."""
    if not grown.contains(Point(g)):
        return g
    hit = _crossings(grown, g, g + limit * n)
    return None if hit is None else hit[np.argmin(np.linalg.norm(hit - g, axis=1))]


def _first_touch(grown, start: np.ndarray, d: np.ndarray, travel: float):
    """The first point of start + t d, 0 <= t <= travel, where the disc presses into the part
    (``start`` itself if it does there), or None."""
    if grown.contains(Point(start + PROBE_STEP * d)):
        return start
    hit = _crossings(grown, start, start + travel * d)
    if hit is None:
        return None
    return hit[np.argmin(np.linalg.norm(hit - start, axis=1))]


def _crossings(grown, a: np.ndarray, b: np.ndarray):
    """The points (k, 2) where the segment a -> b meets the grown part's boundary, or None."""
    hit = LineString([a, b]).intersection(grown.boundary)
    if hit.is_empty:
        return None
    return np.array([q.coords[0] for part in getattr(hit, "geoms", [hit]) for q in _points(part)])


def _points(geometry):
    """The points of an intersection part (a Point, or the ends of a collinear LineString)."""
    if isinstance(geometry, Point):
        return [geometry]
    return [Point(c) for c in shapely.get_coordinates(geometry)]
