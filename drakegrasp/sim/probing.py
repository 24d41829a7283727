"""Probing in the cell: Probe -> Contact made -> Retract -> Drop for every finger (method.md 6).

Each finger goes over its probe point at the safe height, quickly down to ``probe_start_gap``
above the top the depth image reads there, then in a guarded move at ``probe_speed`` until its
servo's force estimate passes ``probe_force`` (Contact made: the fingertip's height is the probed
height) or it has gone ``probe_depth`` below the estimate; then back up and across to its Drop
point beside the contact.

The fingers probe together (``ExecutionParams.probe_together``) when their moves cannot bring two
fingertips within ``2 R + fingertip_clearance`` of each other, whatever their timing: every
finger's path from where it waits to its probe point, and from there to its Drop point, kept that
far from every other finger's paths (:func:`can_probe_together`). Then one guarded move lowers
all of them, and each finger stops where it makes contact while the others go on. Otherwise
they probe one at a time, the others waiting where the execution plan has them wait
(:func:`drakegrasp.execution.conflicts.fingertip_conflicts`). Together, part1's fingers at its shipped
pose have probed 2.15 s into the simulation instead of 4.85 s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import shapely
from pydrake.trajectories import PiecewisePolynomial

from drakegrasp.execution.palm import to_palm
from drakegrasp.execution.positions import with_probed_height
from drakegrasp.hardware import hand
from drakegrasp.sim.commands import linear_move, smooth_move, through

#: Speed of the fingers' free moves (m/s).
FINGER_SPEED = 0.3
#: Shortest duration (s) of a move.
MIN_MOVE_TIME = 0.15
#: How the fingers probed (``ExecutionResult.probing``).
TOGETHER, ONE_AT_A_TIME = "together", "one at a time"


@dataclass
class ProbeRecord:
    """One finger's guarded move: the height found (m, fingertip bottom in T), the part's true top
    there (from its model at the pose it was put down in), the largest servo force (N), how long it
    took (s), and the height of the part's top surface under the probe at that moment (m, from
    the simulated part's pose: a part pressed at an overhang tilts a little under the probe)."""

    finger: int
    probed_height: Optional[float]
    true_height: float
    max_force: float
    seconds: float
    surface_height: Optional[float] = None

    def to_dict(self) -> dict:
        return {"finger": self.finger, "probed_height": self.probed_height, "true_height": self.true_height,
                "surface_height": self.surface_height,
                "error": None if self.probed_height is None else self.probed_height - self.true_height,
                "max_force": self.max_force, "seconds": self.seconds}


def duration(delta, speed: float) -> float:
    """Time (s) of a move by ``delta`` (joint positions) at ``speed``, at least ``MIN_MOVE_TIME``."""
    return max(MIN_MOVE_TIME, float(np.max(np.abs(delta))) / speed)


def hand_target(finger_plan, name: str, X_TH) -> np.ndarray:
    """The finger's three joint positions (m) that bring its fingertip to the plan's point ``name``."""
    return to_palm(getattr(finger_plan, name), X_TH)[0] - np.asarray(hand.FINGER_HOMES[finger_plan.finger - 1])


def can_probe_together(fingers, start_T: dict, tip_radius: float, clearance: float) -> bool:
    """Whether the fingers (FingerPlans) may probe at once: each one's path from ``start_T[finger]``
    (its xy in T before probing) to its probe point and on to its Drop point stays at least
    2 R + ``clearance`` from every other finger's, in the table's plane (the fingers move at the
    safe height but for the guarded moves, which go straight down)."""
    gap = 2.0 * tip_radius + clearance
    paths = {f.finger: shapely.LineString([np.asarray(start_T[f.finger])[:2], np.asarray(f.probe[:2]),
                                           np.asarray(f.drop[:2])]) for f in fingers}
    keys = sorted(paths)
    return all(paths[a].distance(paths[b]) >= gap for i, a in enumerate(keys) for b in keys[i + 1:])


def probe_fingers(sim, part: str, plan, seen, params, X_PT: np.ndarray, fingers=None,
                  q_hand: Optional[np.ndarray] = None,
                  depth_offset: Optional[float] = None) -> tuple[list, list, np.ndarray, str]:
    """Probe every finger of ``plan`` (or the FingerPlans ``fingers``, at the plan's palm;
    together where :func:`can_probe_together`, else one at a time), the hand starting at
    ``q_hand`` (its parked joint positions by default). ``depth_offset`` (m) is how far the
    depth image's heights are off, as earlier probes measured it (:func:`depth_offset`; None:
    not yet measured, and the moves start ``first_probe_start_gap`` above the estimates).
    Returns the probe records, the finger plans with their probed heights (fewer than the
    plan's where a probe found nothing), the hand's joint positions at the end, and how they
    probed (``TOGETHER`` or ``ONE_AT_A_TIME``)."""
    q_hand = (sim.cell.q_hand if q_hand is None else q_hand).copy()
    X_TH = plan.palm.X_TH
    fingers = plan.fingers if fingers is None else fingers
    start_T = {f.finger: _fingertip_T(q_hand, f.finger, X_TH) for f in fingers}
    with_height = lambda f, r: with_probed_height(f, r.probed_height, seen.facts, seen.tip, params)  # noqa: E731
    records, probed = [], []
    if params.probe_together and can_probe_together(fingers, start_T, seen.tip.radius, params.fingertip_clearance):
        _over_probe_points(sim, fingers, q_hand, X_TH)
        records = _guarded(sim, fingers, q_hand, X_PT, part, params, depth_offset)
        for f, r in zip(fingers, records):
            if r.probed_height is None:
                break
            probed.append(with_height(f, r))
        if len(probed) == len(fingers):
            q_hand = _retract_and_drop(sim, probed, X_TH)
        return records, probed, q_hand, TOGETHER
    for f in fingers:
        _over_probe_points(sim, [f], q_hand, X_TH)
        records += _guarded(sim, [f], q_hand, X_PT, part, params, depth_offset)
        if records[-1].probed_height is None:
            break
        probed.append(with_height(f, records[-1]))
        q_hand = _retract_and_drop(sim, [probed[-1]], X_TH)
    return records, probed, q_hand, ONE_AT_A_TIME


def _fingertip_T(q_hand: np.ndarray, finger: int, X_TH) -> np.ndarray:
    """The fingertip's xy in T at the hand's joint positions ``q_hand``."""
    p_H = np.asarray(hand.FINGER_HOMES[finger - 1]) + q_hand[3 * (finger - 1):3 * finger]
    return (np.asarray(X_TH) @ np.array([*p_H, 1.0]))[:2]


def _over_probe_points(sim, fingers, q_hand: np.ndarray, X_TH) -> None:
    """The fingers up (or down) to their probe heights, then across over their probe points, all
    in one move; ``q_hand`` (the hand's joint positions) is updated in place."""
    up, above = q_hand.copy(), q_hand.copy()
    for f in fingers:
        rows = slice(3 * (f.finger - 1), 3 * f.finger)
        target = hand_target(f, "probe", X_TH)
        up[rows] = [q_hand[rows][0], q_hand[rows][1], target[2]]
        above[rows] = target
    waypoints = [q_hand.copy(), up, above]
    moves = [duration(b - a, FINGER_SPEED) for a, b in zip(waypoints[:-1], waypoints[1:])]
    sim.move_hand(through(sim.now(), moves, waypoints))
    q_hand[:] = above


def depth_offset(records, fingers) -> Optional[float]:
    """How far (m) the probed heights lie above the depth image's estimates: the median over the
    probes that found the top (None if none did)."""
    found = [r.probed_height - f.height_estimate for r, f in zip(records, fingers) if r.probed_height is not None]
    return float(np.median(found)) if found else None


def _guarded(sim, fingers, q_hand: np.ndarray, X_PT: np.ndarray, part: str, params,
             offset: Optional[float] = None) -> list:
    """Quickly down to ``probe_start_gap`` above each finger's estimated top corrected by the
    depth image's measured ``offset`` (``first_probe_start_gap`` above the estimate while it is
    not known), then one guarded move of all ``fingers`` at ``probe_speed``: each stops when its
    servo's force estimate passes ``probe_force``, the others go on, until every finger has
    stopped or gone ``probe_depth`` below its estimate. ``q_hand`` is updated in place to the
    hand's command at the end."""
    watch = sim.watch
    rows = {f.finger: 3 * (f.finger - 1) + 2 for f in fingers}
    gap = params.first_probe_start_gap if offset is None else params.probe_start_gap
    lower, bottom = q_hand.copy(), q_hand.copy()
    for f in fingers:
        z = rows[f.finger]
        start_z = q_hand[z] - (f.probe[2] - f.height_estimate - (offset or 0.0) - gap)
        lower[z] = min(q_hand[z], start_z)
        bottom[z] = start_z - gap - params.probe_depth
    if np.any(lower != q_hand):
        sim.move_hand(smooth_move(sim.now(), duration(lower - q_hand, FINGER_SPEED), q_hand, lower))
    start = sim.now()
    end = start + float(np.max(lower - bottom)) / params.probe_speed
    sim.source.set_hand(linear_move(start, end - start, lower, bottom))
    watch.start_guarded({f.finger for f in fingers}, start + params.probe_blanking)
    under = {f.finger: _top_under_probe(f, X_PT, part) for f in fingers}  # (p_P, true top z)

    def read(sim, finger):
        return sim.now() - start, _fingertip_height(sim, finger), _surface_height(sim, *under[finger])

    found = run_guarded(sim, start, end, lower, bottom, {f.finger: read for f in fingers})
    forces = watch.stop_guarded()
    q_hand[:] = sim.source.hand_at(sim.now())
    records = []
    for f in fingers:  # a finger that found nothing: its time and the surface under it at the end
        seconds, z, surface = found.get(f.finger) or (sim.now() - start, None, _surface_height(sim, *under[f.finger]))
        records.append(ProbeRecord(f.finger, z, under[f.finger][1], forces.get(f.finger, 0.0), seconds, surface))
    return records


def run_guarded(sim, start: float, end: float, q_start: np.ndarray, q_end: np.ndarray, reads: dict) -> dict:
    """Simulate a guarded move (already commanded from ``q_start`` at ``start`` to ``q_end`` at
    ``end``, the monitor watching it) until every finger has stopped or the move has ended, each
    stopped finger's three axes held where they were commanded. Per stopped finger,
    ``reads[finger](sim, finger)`` at its stop (True where its read is None)."""
    watch = sim.watch
    found = {}
    times, knots = [start], [q_start]
    while watch.guarded and sim.now() < end:
        sim.simulator.AdvanceTo(end)
        for finger in watch.take_stopped():
            read = reads[finger]
            found[finger] = True if read is None else read(sim, finger)
        if watch.guarded and sim.now() < end:
            rows = [3 * (f - 1) + i for f in found for i in range(3)]
            sim.source.set_hand(held_where_stopped(sim, times, knots, end, q_end, rows))
    return found


def held_where_stopped(sim, times: list, knots: list, end: float, bottom: np.ndarray, held_rows: list):
    """The guarded move's command from its start, with the stopped fingers' axes (``held_rows``)
    held from now where they were commanded; the others go on at the same speed to ``bottom`` at
    ``end``. One trajectory from the start, so that the command the monitor reads a step back
    keeps its speed (a new move starting now would read as a sudden stop of every finger).
    ``times`` and ``knots`` are the move's breaks so far, extended here."""
    now = sim.now()
    here = sim.source.hand_at(now)
    if now > times[-1]:
        times.append(now)
        knots.append(here)
    last = bottom.copy()
    last[held_rows] = here[held_rows]
    return PiecewisePolynomial.FirstOrderHold(times + [end], np.column_stack(knots + [last]))


def _fingertip_height(sim, finger: int) -> float:
    cell = sim.cell
    plant_context = cell.plant.GetMyContextFromRoot(sim.context)
    tip_frame = cell.plant.GetFrameByName(f"finger{finger}", cell.hand)
    return float(cell.plant.CalcRelativeTransform(plant_context, cell.table_frame, tip_frame).translation()[2])


def _top_under_probe(finger_plan, X_PT: np.ndarray, part: str) -> tuple[np.ndarray, float]:
    """``finger_plan``'s probe point in the part's frame P (as the part was put down) and the
    height of the part's top there (its model's)."""
    from drakegrasp.catalog.bodies import top_height_at

    p_P = X_PT[:2, :2] @ np.asarray(finger_plan.probe[:2]) + X_PT[:2, 3]
    return p_P, top_height_at(part, p_P)


def _surface_height(sim, p_P: np.ndarray, top: float) -> float:
    """The height (m) in the world now of the part's top point ``(p_P, top)`` (P's coordinates)."""
    cell = sim.cell
    plant_context = cell.plant.GetMyContextFromRoot(sim.context)
    X_WP_now = cell.plant.EvalBodyPoseInWorld(plant_context, cell.part_body).GetAsMatrix4()
    return float((X_WP_now @ np.array([*p_P, top, 1.0]))[2])


def _retract_and_drop(sim, fingers, X_TH) -> np.ndarray:
    """The probed fingers back up, then down beside their contacts, all in one move: the hand's
    joint positions there."""
    here = sim.source.hand_at(sim.now())
    retract, drop = here.copy(), here.copy()
    for f in fingers:
        rows = slice(3 * (f.finger - 1), 3 * f.finger)
        retract[rows] = hand_target(f, "retract", X_TH)
        drop[rows] = hand_target(f, "drop", X_TH)
    sim.watch.allowed_touch = {f.finger for f in fingers}
    sim.move_hand(through(sim.now(), [duration(retract - here, FINGER_SPEED), duration(drop - retract, FINGER_SPEED)],
                          [here, retract, drop]))
    sim.watch.allowed_touch = set()
    return drop
