"""Fingers closed on the true part as the cell closes them: from the believed grasp points, along
the believed approach, until each fingertip meets the part.

A grasp planned from a camera image is believed to be where the image puts it. The hand does not
place its fingertips there: each finger comes in along its approach direction (the believed
inward normal, -n) and stops where its disc of radius R_f first touches the true part. That is the
grasp the part then feels: :func:`close_on_part` returns it, with the true contact (the part's
boundary point nearest the fingertip's centre) and the finger's approach direction as the
direction the finger pushes along (its servo knows only the believed normal).

A finger that would start inside the grown part (the believed point lies too deep) is backed off
along +n first, as the cell's fingers start ``START_DISTANCE`` R_f out; one that passes the part by
within ``TRAVEL`` R_f ends its travel there without a contact (the check then finds the grasp
mobile).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Point
from shapely.ops import nearest_points

from drakegrasp.verification.verdict import GraspGeometry

#: Where each finger starts its approach: this many R_f out from its believed grasp point, along +n.
START_DISTANCE = 4.0
#: How far (in R_f, past the believed grasp point) a finger travels before it stops without a contact.
TRAVEL = 4.0
#: Segments per quarter circle of the grown part's round corners (the touching point's error is
#: R_f (1 - cos(pi / 4 / QUAD_SEGMENTS)), 0.2 micrometres for a 3.3 mm fingertip).
QUAD_SEGMENTS = 64


def close_on_part(material, grasp: GraspGeometry, finger_radius: float) -> tuple[GraspGeometry, tuple[bool, ...]]:
    """``grasp`` (believed, in the true part's frame) closed on ``material`` (a shapely Polygon of
    the true part, same frame): the closed grasp (true contacts, the fingertips' centres where
    they stopped, and the approach normals) and, per finger, whether it touched the part."""
    r = float(finger_radius)
    grown = material.buffer(r, quad_segs=QUAD_SEGMENTS)
    boundary = material.boundary
    contacts, centres, touched = [], [], []
    for g, n in zip(np.asarray(grasp.grasp_points, float), np.asarray(grasp.normals, float)):
        n = n / np.linalg.norm(n)
        start, end = g + START_DISTANCE * r * n, g - TRAVEL * r * n
        centre = _first_touch(grown, start, end)
        touched.append(centre is not None)
        centre = end if centre is None else centre
        contact = np.array(nearest_points(boundary, Point(centre))[0].coords[0])
        centres.append(centre)
        contacts.append(contact)
    return GraspGeometry.of(contacts, centres, grasp.normals, grasp.segments), tuple(touched)


def _first_touch(grown, start: np.ndarray, end: np.ndarray):
    """The first point of the segment start -> end on the grown part's boundary (None if the
    segment misses it; ``start`` itself if it is already inside)."""
    if grown.contains(Point(start)):
        return start
    hit = LineString([start, end]).intersection(grown.boundary)
    if hit.is_empty:
        return None
    points = np.array([q.coords[0] for part in getattr(hit, "geoms", [hit]) for q in _points(part)])
    return points[np.argmin(np.linalg.norm(points - start, axis=1))]


def _points(geometry):
    """The points of an intersection part (a Point, or the ends of a collinear LineString)."""
    if isinstance(geometry, Point):
        return [geometry]
    return [Point(c) for c in shapely.get_coordinates(geometry)]
