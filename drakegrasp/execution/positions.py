"""The six finger positions of one grasp contact (method.md section 6), in the table frame T.

A position is the fingertip frame F's origin (the centre of the tip's bottom face) in T:
1. Probe: above material next to the contact, the tip's disc clear of every edge;
2. Contact made: the same point at the top's height, found by the guarded move (probing);
3. Retract: back up to the safe height;
4. Drop: beside the contact, outside the material by a clearance, at the safe height;
5. Approach: the Drop point lowered to the grasp height;
6. Grasp: along the normal onto the contact, pushed past it so that the servo presses.
Heights: a sheet part's edge sits in the groove at its probed level; a solid part is gripped at
a fraction (half) of its height. Plain numbers and shapely: no pydrake.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np
import shapely

from drakegrasp.execution.params import ExecutionParams, Fingertip, PartFacts

#: The positions of a finger, in the order the finger takes them.
POSITION_NAMES = ("probe", "contact", "retract", "drop", "approach", "grasp")
#: Directions tried for a Probe point, as turns (rad) of the inward normal, nearest first.
PROBE_TURNS = (0.0, 0.3, -0.3, 0.6, -0.6, 0.9, -0.9, 1.2, -1.2)
#: Distance steps (m) of the Probe point search along each direction.
PROBE_SEARCH_STEP = 0.5e-3
#: The approach check ends this far (m) short of touching: the last bit is the contact itself.
APPROACH_END_GAP = 0.1e-3
#: Where (m, inwards from the contact) the edge's height is read, the median taken: a camera's
#: depth pixel at the very edge may see the wall or the floor below it.
EDGE_HEIGHT_INSETS = (1.5e-3, 2.5e-3, 3.5e-3)
#: Angles (rad) of the points around a Probe disc whose heights must all be the contact's level.
LEVEL_RING_ANGLES = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
#: Drop points tried along the contact's normal, from ``drop_clearance`` down to the edge.
DROP_SEARCH_STEPS = 13


@dataclass(frozen=True)
class FingerPlan:
    """One finger's contact, its six positions (x, y, z in T, m) and its grasp force.

    ``contact_T`` and ``normal_T`` are the planned contact point and outward normal (2D, T);
    ``height_estimate`` (m) is the top's height at the probe point before probing and
    ``probed_height`` its height measured by probing (None until then); ``push`` (m) is how far
    the Grasp command lies past the contact, ``grasp_force`` (N) the servo force it gives.
    """

    finger: int
    contact_T: tuple[float, float]
    normal_T: tuple[float, float]
    probe: tuple[float, float, float]
    contact: tuple[float, float, float]
    retract: tuple[float, float, float]
    drop: tuple[float, float, float]
    approach: tuple[float, float, float]
    grasp: tuple[float, float, float]
    height_estimate: float
    push: float
    grasp_force: float
    probed_height: Optional[float] = None

    def positions(self) -> dict[str, tuple[float, float, float]]:
        return {name: getattr(self, name) for name in POSITION_NAMES}

    def to_dict(self) -> dict:
        return {"finger": self.finger, "contact_T": list(self.contact_T), "normal_T": list(self.normal_T),
                "positions": {k: list(v) for k, v in self.positions().items()},
                "height_estimate": self.height_estimate, "probed_height": self.probed_height,
                "push": self.push, "grasp_force": self.grasp_force}


def grasp_height(top: float, part: PartFacts, tip: Fingertip, params: ExecutionParams) -> float:
    """Height (m) of the fingertip's bottom at Approach and Grasp, from the top's height there."""
    if held_by_groove(part, tip):
        z = top - 0.5 * part.thickness - tip.groove_center
    else:
        z = params.solid_grip_height_fraction * top - 0.5 * tip.length
    return max(z, params.table_clearance)


#: Standard gravity (m/s^2), for the weight a friction grip holds.
GRAVITY = 9.81
#: How a grasp's grip is planned (:func:`grip_friction`): by the groove, by friction at the
#: fingertips' own coefficient, or at the hardware's nominal one (the fingertips' own being
#: below ``ExecutionParams.min_grip_friction``).
GRIP_GROOVE = "groove"
GRIP_FRICTION = "friction"
GRIP_NOMINAL_FRICTION = "nominal friction"


def held_by_groove(part: PartFacts, tip: Fingertip) -> bool:
    """A sheet part in a grooved fingertip: the groove holds it, not friction."""
    return part.kind == "sheet" and tip.groove_depth > 0


def grip_friction(part: PartFacts, tip: Fingertip, params: ExecutionParams) -> tuple[Optional[float], str]:
    """(Coulomb coefficient, basis) the grip is planned with: (None, ``GRIP_GROOVE``) for a sheet
    in a groove; the fingertips' own friction (``GRIP_FRICTION``); or, where that is below
    ``min_grip_friction``, the hardware's nominal friction (``GRIP_NOMINAL_FRICTION``; the
    minimum itself if the nominal one is lower too). Never zero: the grip divides by it."""
    if held_by_groove(part, tip):
        return None, GRIP_GROOVE
    if part.friction >= params.min_grip_friction:
        return part.friction, GRIP_FRICTION
    nominal = part.nominal_friction if part.nominal_friction is not None else part.friction
    return max(nominal, params.min_grip_friction), GRIP_NOMINAL_FRICTION


def push_and_force(part: PartFacts, tip: Fingertip, n_fingers: int, params: ExecutionParams) -> tuple[float, float]:
    """Push (m) past the contact and the servo force (N) it gives: the groove holds a sheet part;
    a solid part needs a friction grip of ``grip_safety`` times its weight, at the friction of
    :func:`grip_friction`."""
    mu, _ = grip_friction(part, tip, params)
    if mu is None:
        push = params.push_sheet
    else:
        needed = params.grip_safety * part.mass * GRAVITY / (n_fingers * mu)
        push = max(params.push_solid_min, needed / params.servo_stiffness)
    return push, push * params.servo_stiffness


class MaterialQueries:
    """The part's material (a shapely geometry in T) with what the position search asks of it, built
    once per plan: the region where a Probe disc of radius ``keep_out`` (m) fits, prepared for fast
    point tests, and distances of many points at once."""

    def __init__(self, material, keep_out: float):
        self.material = material
        self.inside = material.buffer(-keep_out)
        shapely.prepare(self.material)
        shapely.prepare(self.inside)

    def fits_probe(self, points: np.ndarray) -> np.ndarray:
        return np.zeros(len(points), bool) if self.inside.is_empty else \
            shapely.contains_xy(self.inside, points[:, 0], points[:, 1])

    def distance(self, points: np.ndarray) -> np.ndarray:
        return shapely.distance(self.material, shapely.points(points))


def probe_point(queries: MaterialQueries, contact: np.ndarray, normal: np.ndarray, tip: Fingertip,
                params: ExecutionParams, same_level: Optional[Callable[[np.ndarray], bool]] = None
                ) -> Optional[np.ndarray]:
    """A point on the material near the contact where the tip's disc (grown by the margin) lies
    on material, nearest first along the inward normal and turns of it; ``same_level(p)`` may also
    require the contact's level there. None if none within ``probe_search_distance``."""
    start = tip.radius + params.probe_margin + params.probe_inset
    distances = np.arange(start, params.probe_search_distance + 1e-12, PROBE_SEARCH_STEP)
    turns = np.asarray(PROBE_TURNS)
    c, s = np.cos(turns), np.sin(turns)
    directions = -np.column_stack([c * normal[0] - s * normal[1], s * normal[0] + c * normal[1]])
    candidates = (contact + distances[:, None, None] * directions[None, :, :]).reshape(-1, 2)
    for p in candidates[queries.fits_probe(candidates)]:
        if same_level is None or same_level(p):
            return p
    return None


def drop_point(queries: MaterialQueries, contact: np.ndarray, normal: np.ndarray, tip: Fingertip,
               params: ExecutionParams) -> Optional[np.ndarray]:
    """The point on the contact's normal, outside the material, where the tip's disc has the most
    room (up to ``drop_clearance`` from the edge); None where the room is under ``drop_gap_min``
    (a hole barely wider than the tip)."""
    d = np.linspace(params.drop_clearance, 0.0, DROP_SEARCH_STEPS)
    points = contact + (tip.radius + d)[:, None] * normal
    gaps = queries.distance(points) - tip.radius
    best = int(np.argmax(gaps))  # the first (largest clearance) of equal gaps
    return points[best] if gaps[best] >= params.drop_gap_min else None


def finger_plan(finger: int, contact: np.ndarray, normal: np.ndarray, queries: MaterialQueries, part: PartFacts,
                tip: Fingertip, n_fingers: int, params: ExecutionParams,
                height_at: Callable[[np.ndarray], float]) -> tuple[Optional[FingerPlan], str]:
    """The six positions of ``finger`` at ``contact`` (2D, T) with outward ``normal``, or (None, why)."""
    contact, normal = np.asarray(contact, float), np.asarray(normal, float)
    edge_height = float(np.median([height_at(contact - d * normal) for d in EDGE_HEIGHT_INSETS]))
    same_level = None
    if part.kind == "sheet":
        ring = (tip.radius + params.probe_margin) * np.column_stack([np.cos(LEVEL_RING_ANGLES),
                                                                    np.sin(LEVEL_RING_ANGLES)])

        def same_level(p):  # the tip's whole disc lands on the contact's level, not on a step
            return all(abs(height_at(q) - edge_height) <= 0.5 * part.thickness for q in np.vstack([p, p + ring]))
    q = probe_point(queries, contact, normal, tip, params, same_level)
    if q is None:
        return None, (f"finger {finger}: no room for a probe on the material within "
                      f"{params.probe_search_distance * 1e3:.0f} mm of its contact")
    drop_xy = drop_point(queries, contact, normal, tip, params)
    if drop_xy is None:
        return None, f"finger {finger}: no room to drop the fingertip beside its contact"
    contact_radius = tip.contact_radius(part)
    touch_xy = contact + contact_radius * normal
    path = shapely.LineString([drop_xy, touch_xy + APPROACH_END_GAP * normal])
    if not np.allclose(drop_xy, touch_xy) and queries.material.distance(path) < contact_radius - 1e-9:
        return None, f"finger {finger}: the approach to its contact crosses the part"
    top = height_at(q)
    safe = part.top + params.safe_clearance
    z_grasp = grasp_height(top, part, tip, params)
    push, force = push_and_force(part, tip, n_fingers, params)
    grasp_xy = touch_xy - push * normal
    return FingerPlan(finger, tuple(map(float, contact)), tuple(map(float, normal)),
                      (*map(float, q), safe), (*map(float, q), float(top)), (*map(float, q), safe),
                      (*map(float, drop_xy), safe), (*map(float, drop_xy), z_grasp), (*map(float, grasp_xy), z_grasp),
                      float(top), float(push), float(force)), ""


def with_probed_height(plan: FingerPlan, probed: float, part: PartFacts, tip: Fingertip,
                       params: ExecutionParams) -> FingerPlan:
    """The finger's plan once its probe measured the top's height ``probed`` (m): Contact made at
    that height, Approach and Grasp at the grasp height derived from it."""
    z = grasp_height(probed, part, tip, params)
    return replace(plan, probed_height=float(probed), contact=(*plan.contact[:2], float(probed)),
                   approach=(*plan.approach[:2], z), grasp=(*plan.grasp[:2], z))
