"""The touch localisation in the cell: the fingers touch the part's edge before the grasp.

:func:`touch_part` makes the touches an execution plan holds (:mod:`drakegrasp.execution.touch_plan`),
round by round: the round's fingers probe the edge's height next to their sites (as the grasp's
fingers probe theirs, :func:`drakegrasp.sim.probing.probe_fingers`), go to their touches' starts,
are lowered beside the edge in a guarded move (one that meets the part there was lowered onto it,
and stops), and then move across, along the edge's inward normal, in one guarded move that stops
each finger when its servo's force estimate against the move passes the touches' force (a light
part's is a share of its weight, and its touches slower: ``TouchPlan.force``, ``speed``). The travel of
each fingertip's centre from its start to where it stopped is the touch's measurement. Then the
fingers back off, rise, and go back to their parked corners, and the correction is estimated from
the travels (:func:`drakegrasp.execution.touch.localisation_of`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from drakegrasp.execution.touch import Localisation, localisation_of
from drakegrasp.sim.commands import linear_move, smooth_move
from drakegrasp.sim.monitor import DOWN
from drakegrasp.sim.probing import FINGER_SPEED, depth_offset, duration, hand_target, probe_fingers, run_guarded

#: How far (m) a finger backs off along the edge's normal after its touch, before it rises.
BACK_OFF = 2e-3


@dataclass
class TouchRecord:
    """What the touches did: the localisation, the probes of the edge's heights, the simulated
    time (s) they took, and how far they moved the part (from the simulated part's pose, which
    the cell does not know: m, its origin's largest shift in the table's plane, and rad, its turn)."""

    localisation: Optional[Localisation] = None
    probes: list = field(default_factory=list)
    seconds: float = 0.0
    part_shift: float = 0.0
    part_turn: float = 0.0
    depth_offset: Optional[float] = None
    """How far (m) the first touches' probes found the depth image's heights off (None: not measured)."""

    def to_dict(self) -> dict:
        return {"localisation": None if self.localisation is None else self.localisation.to_dict(),
                "probes": [p.to_dict() for p in self.probes], "seconds": self.seconds,
                "part_shift": self.part_shift, "part_turn": self.part_turn, "depth_offset": self.depth_offset}


def touch_part(sim, part: str, plan, seen, params, X_PT: np.ndarray, material_T) -> TouchRecord:
    """Make ``plan.touches`` (see the module docstring) on the believed ``material_T``; the hand
    ends at its parked joint positions."""
    touches = plan.touches
    X_TH = plan.palm.X_TH
    start_time = sim.now()
    record = TouchRecord()
    travels: list[Optional[float]] = [None] * len(touches.sites)
    why = ""
    q_hand = sim.cell.q_hand.copy()
    X_WP_before = _part_pose(sim)
    for round_ in touches.rounds:
        fingers = [touches.fingers[k] for k in round_]
        probes, probed, q_hand, _ = probe_fingers(sim, part, plan, seen, params, X_PT, fingers, q_hand,
                                                  record.depth_offset)
        record.probes += probes
        if record.depth_offset is None:
            record.depth_offset = depth_offset(probes, fingers)
        if len(probed) < len(fingers):
            unprobed = round_[len(probed)]
            why = f"touch {unprobed + 1}'s probe found no surface within {params.probe_depth * 1e3:.0f} mm"
            q_hand = _straight_up(sim, fingers, X_TH)
            break
        lowered = _lowered_beside(sim, probed, q_hand, X_TH, params)
        across = [f for f in probed if f.finger not in lowered]
        stops = _guarded_across(sim, across, q_hand, touches, X_TH, params) if across else {}
        for k, f in zip(round_, probed):
            if f.finger in lowered:
                travels[k] = 0.0
            elif f.finger in stops:
                start = np.asarray(touches.sites[k].start)
                travels[k] = float(np.dot(start - stops[f.finger], touches.sites[k].normal))
        q_hand = _back_up(sim, probed, q_hand, X_TH, params, lowered)
    _to_parked(sim, q_hand, touches.return_order)
    X_WP_after = _part_pose(sim)
    record.part_shift = float(np.linalg.norm(X_WP_after[:2, 3] - X_WP_before[:2, 3]))
    record.part_turn = float(abs(np.arctan2(X_WP_after[1, 0], X_WP_after[0, 0]) -
                                 np.arctan2(X_WP_before[1, 0], X_WP_before[0, 0])))
    radius = seen.tip.contact_radius(seen.facts)
    record.localisation = localisation_of(material_T, radius, touches.sites, touches.singular, touches.model,
                                          travels, params)
    if why:  # a touch never made is not one that met nothing
        record.localisation.reason = "; ".join(r for r in (why, record.localisation.reason) if r)
    record.seconds = sim.now() - start_time
    return record


def _lowered_beside(sim, fingers, q_hand: np.ndarray, X_TH, params) -> set[int]:
    """The fingers down from their starts at the safe height to their touch heights: quickly to
    ``probe_start_gap`` above the edge's probed height, then in a guarded move at
    ``touch_lowering_speed`` to as far below it (where a fingertip lowered onto the part would
    have met it), then quickly on. Returns the fingers that met the part on the way (held where
    they stopped, and not lowered further); ``q_hand`` is updated in place."""
    watch = sim.watch
    above, below, low = q_hand.copy(), q_hand.copy(), q_hand.copy()
    for f in fingers:
        z = 3 * (f.finger - 1) + 2
        target = hand_target(f, "approach", X_TH)
        low[3 * (f.finger - 1):3 * f.finger] = target
        to_top = f.probed_height - f.approach[2]  # joint z of the edge's top, from the approach
        above[z] = min(q_hand[z], target[2] + to_top + params.probe_start_gap)
        below[z] = max(target[2], target[2] + to_top - params.probe_start_gap)
    if np.any(above != q_hand):
        sim.move_hand(smooth_move(sim.now(), duration(above - q_hand, FINGER_SPEED), q_hand.copy(), above))
    start = sim.now()
    end = start + max(float(np.max(np.abs(below - above))) / params.touch_lowering_speed, 1e-3)
    sim.source.set_hand(linear_move(start, end - start, above, below))
    watch.start_guarded({f.finger for f in fingers}, start + params.probe_blanking,
                        {f.finger: DOWN for f in fingers})
    stopped = set(run_guarded(sim, start, end, above, below, {f.finger: None for f in fingers}))
    watch.stop_guarded()
    here = sim.source.hand_at(sim.now())
    for f in stopped:
        low[3 * (f - 1):3 * f] = here[3 * (f - 1):3 * f]
    if np.any(low != here):
        sim.move_hand(smooth_move(sim.now(), duration(low - here, FINGER_SPEED), here, low))
    q_hand[:] = sim.source.hand_at(sim.now())
    return stopped


def _guarded_across(sim, fingers, q_hand: np.ndarray, touches, X_TH, params) -> dict[int, np.ndarray]:
    """One guarded move of ``fingers`` from their touch starts along their sites' inward normals
    at the touches' speed, each stopping when its force estimate against the move passes the
    touches' force (``TouchPlan.speed``, ``force``): per finger that stopped, its fingertip's xy (m, in T) there. ``q_hand`` is
    updated in place."""
    watch = sim.watch
    ends = q_hand.copy()
    directions, lengths = {}, []
    for f in fingers:
        rows = slice(3 * (f.finger - 1), 3 * f.finger)
        ends[rows] = hand_target(f, "grasp", X_TH)
        d = ends[rows] - q_hand[rows]
        lengths.append(float(np.linalg.norm(d)))
        directions[f.finger] = d / lengths[-1]
    start = sim.now()
    end = start + max(lengths) / touches.speed
    sim.source.set_hand(linear_move(start, end - start, q_hand.copy(), ends))
    watch.start_guarded({f.finger for f in fingers}, start + params.probe_blanking, directions, touches.force)
    stops = run_guarded(sim, start, end, q_hand.copy(), ends, {f.finger: _fingertip_xy for f in fingers})
    watch.stop_guarded()
    q_hand[:] = sim.source.hand_at(sim.now())
    return stops


def _part_pose(sim) -> np.ndarray:
    cell = sim.cell
    return cell.plant.EvalBodyPoseInWorld(cell.plant.GetMyContextFromRoot(sim.context), cell.part_body).GetAsMatrix4()


def _fingertip_xy(sim, finger: int) -> np.ndarray:
    cell = sim.cell
    plant_context = cell.plant.GetMyContextFromRoot(sim.context)
    tip_frame = cell.plant.GetFrameByName(f"finger{finger}", cell.hand)
    return np.asarray(cell.plant.CalcRelativeTransform(plant_context, cell.table_frame, tip_frame).translation()[:2])


def _back_up(sim, fingers, q_hand: np.ndarray, X_TH, params, lowered: set) -> np.ndarray:
    """The touching fingers back off ``BACK_OFF`` along their normals, then up to the safe height
    over their starts, each move at rest at its ends (a spline through both would dip the
    fingertips while the edge still sits in their grooves); a finger that was lowered onto the
    part (``lowered``) or stands where it was probed goes straight up first. The hand's joint
    positions at the end."""
    off, up = q_hand.copy(), q_hand.copy()
    for f in fingers:
        rows = slice(3 * (f.finger - 1), 3 * f.finger)
        start = hand_target(f, "drop", X_TH)
        here = q_hand[rows]
        towards = start[:2] - here[:2]
        gap = np.linalg.norm(towards)
        if f.finger in lowered:
            off[rows] = [here[0], here[1], start[2]]
        else:
            off[rows] = [*(here[:2] + (towards * min(1.0, BACK_OFF / gap) if gap > 0 else 0.0)), here[2]]
        up[rows] = start
    sim.watch.allowed_touch = {f.finger for f in fingers}
    sim.move_hand(smooth_move(sim.now(), duration(off - q_hand, FINGER_SPEED), q_hand.copy(), off))
    sim.watch.allowed_touch = set()
    sim.move_hand(smooth_move(sim.now(), duration(up - off, FINGER_SPEED), off, up))
    return up


def _straight_up(sim, fingers, X_TH) -> np.ndarray:
    """The fingers straight up, where they are, to the safe height: the hand's joint positions there."""
    here = sim.source.hand_at(sim.now())
    up = here.copy()
    for f in fingers:
        z = 3 * (f.finger - 1) + 2
        up[z] = max(here[z], hand_target(f, "probe", X_TH)[2])
    sim.move_hand(smooth_move(sim.now(), duration(up - here, FINGER_SPEED), here, up))
    return up


def _to_parked(sim, q_hand: np.ndarray, order: list[list[int]]) -> None:
    """The fingers back to their parked joint positions, group by group of ``order``
    (``TouchPlan.return_order``): across at their height, then up."""
    parked = sim.cell.q_hand
    for group in order:
        across, up = q_hand.copy(), q_hand.copy()
        for f in group:
            rows = slice(3 * (f - 1), 3 * f)
            across[3 * (f - 1):3 * (f - 1) + 2] = parked[3 * (f - 1):3 * (f - 1) + 2]
            up[rows] = parked[rows]
        sim.move_hand(smooth_move(sim.now(), duration(across - q_hand, FINGER_SPEED), q_hand.copy(), across))
        sim.move_hand(smooth_move(sim.now(), duration(up - across, FINGER_SPEED), across, up))
        q_hand = up
