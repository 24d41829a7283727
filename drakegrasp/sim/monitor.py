"""The monitor of an execution in the station: guarded moves, touches before the grasp, slip in the lift.

:class:`ExecutionMonitor` is the simulator's monitor during :func:`drakegrasp.sim.execute.execute`:
it stops the simulation when a finger in a guarded move makes contact (its servo force estimate
passes the probe force; the probing code then holds that finger and lets the others go on),
records a fingertip touching the part or another fingertip before the grasp (but the probing
fingers on the part's top), and during the lift the part's largest displacement relative to the
palm, with a record of how it moved once it moved ``LIFT_RECORD_DISPLACEMENT``.
:func:`finger_forces` reads each finger's contact force on the part from the contact results.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from pydrake.systems.framework import EventStatus

from drakegrasp.hardware import hand
from drakegrasp.sim.commands import CommandSource

#: Force (N) of a fingertip's contact that counts as a touch in the checks.
TOUCH_FORCE = 0.05
#: How far (m) the part moves relative to the palm during the lift before the monitor records
#: how it moved (down out of the fingers, or in the plane) and how hard each finger still presses
#: on it (:attr:`~drakegrasp.sim.execute.ExecutionResult.lift_record`): a groove's half width,
#: and the full check's largest displacement under a load.
LIFT_RECORD_DISPLACEMENT = 2e-3
#: A guarded move's direction unless told otherwise: down the finger's z axis (a probe).
DOWN = np.array([0.0, 0.0, -1.0])


class ExecutionMonitor:
    """The per-step monitor: guarded-move stops, touches before Grasp, slip during the lift. A
    finger's guarded move stops when its servo's force estimate passes ``probe_force`` (N)."""

    def __init__(self, station, diagram, source: CommandSource, cell, probe_force: float):
        self.station, self.diagram, self.source, self.cell = station, diagram, source, cell
        plant = cell.plant
        self.tips = {i: set(plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", cell.hand)))
                     for i in range(1, 4)}
        self.part = set(plant.GetCollisionGeometriesForBody(cell.part_body))
        self.guarded: set[int] = set()
        """Fingers in a guarded move that have not made contact yet."""
        self.guarded_from = 0.0
        self.max_forces: dict[int, float] = {}
        self._stopped: list[int] = []
        self.allowed_touch: set[int] = set()
        """Fingers allowed to touch the part's top (the probing ones)."""
        self.check_touches = True
        self.touches: list[str] = []
        self.slip_from = None
        self.slip = 0.0
        self.lift_forces: Optional[np.ndarray] = None
        self.lift_record: Optional[dict] = None
        servo = cell.scenario.finger_servo
        self.gains = (servo.p, servo.d)
        self.damping = np.array([plant.GetJointByName(f"finger{i}_{axis}", cell.hand).default_damping()
                                 for i in range(1, 4) for axis in "xyz"])
        """Each finger axis's viscous damping (N s/m, the model's), which the servo feeds forward."""
        self.time_step = plant.time_step()
        self.probe_force = probe_force
        self.stop_force = probe_force
        self.directions: dict[int, np.ndarray] = {}

    def guard_force(self, context, finger: int) -> float:
        """The servo's force estimate (N) against finger's guarded move, positive when the move is
        resisted: its PD law on the following error along the move's direction (down, unless
        :meth:`start_guarded` was given another), less the axes' own damping at the commanded
        velocity (which the servo knows; uncompensated it reads 10 mN at 10 mm/s, and a touch light
        enough for a 4.5 g part would stop at once). With the commanded velocity fed forward and
        gravity compensated it is nil in a free move at constant speed; a touch stops the finger,
        and the damping term rises at once (the paper's "the finger stops moving", as a force).
        The state at t answers the command the plant's last discrete step read, at t minus one
        time step."""
        x = self.station.GetOutputPort("hand.state_estimated").Eval(self.station.GetMyContextFromRoot(context))
        rows = slice(3 * (finger - 1), 3 * finger)
        t = context.get_time() - self.time_step
        q_cmd, v_cmd = self.source.hand_at(t)[rows], self.source.hand_at(t, 1)[rows]
        push = self.gains[0] * (q_cmd - x[rows]) + self.gains[1] * (v_cmd - x[9:][rows]) - self.damping[rows] * v_cmd
        return float(np.dot(push, self.directions.get(finger, DOWN)))

    def __call__(self, context):
        if self.check_touches:
            self._touches(context)
        if self.slip_from is not None:
            d_H = self.X_HP(context)[:3, 3] - self.slip_from[:3, 3]
            self.slip = max(self.slip, float(np.linalg.norm(d_H)))
            if self.lift_record is None and self.slip > LIFT_RECORD_DISPLACEMENT:
                self._record_lift(context, d_H)
        if self.guarded and context.get_time() >= self.guarded_from:
            for finger in sorted(self.guarded):
                force = self.guard_force(context, finger)
                self.max_forces[finger] = max(self.max_forces[finger], force)
                if force > self.stop_force:
                    self.guarded.discard(finger)
                    self._stopped.append(finger)
            if self._stopped:
                return EventStatus.ReachedTermination(self.diagram, "contact made")
        return EventStatus.DidNothing()

    def start_guarded(self, fingers: set[int], from_time: float, directions: Optional[dict] = None,
                      force: Optional[float] = None) -> None:
        """A guarded move of ``fingers`` begins; their force estimates are read from ``from_time``
        (s) on, and each that passes ``force`` (the probe force by default) stops the simulation
        once (:meth:`take_stopped`). ``directions`` (per finger, a unit vector along its three
        axes, in the palm's frame) are the moves' directions; down by default."""
        self.guarded, self.guarded_from = set(fingers), from_time
        self.directions = {f: np.asarray(d, float) for f, d in (directions or {}).items()}
        self.stop_force = self.probe_force if force is None else float(force)
        self.allowed_touch = set(fingers)
        self.max_forces = {f: 0.0 for f in fingers}
        self._stopped = []

    def take_stopped(self) -> list[int]:
        """The fingers that made contact since the last call."""
        stopped, self._stopped = self._stopped, []
        return stopped

    def stop_guarded(self) -> dict[int, float]:
        """End the guarded move: each of its fingers' largest force estimate (N)."""
        self.guarded = set()
        return dict(self.max_forces)

    def finger_forces(self, context) -> np.ndarray:
        """Each finger's contact force magnitude (N) on the part, in finger order."""
        results = self.station.GetOutputPort("contact_results").Eval(self.station.GetMyContextFromRoot(context))
        return finger_forces(results, self.tips, self.part)

    def _record_lift(self, context, d_H: np.ndarray) -> None:
        forces = self.finger_forces(context)
        start = np.where(self.lift_forces > 0, self.lift_forces, np.inf)
        self.lift_record = {"time": context.get_time(), "down": float(-d_H[2]),
                            "in_plane": float(np.linalg.norm(d_H[:2])),
                            "force_fractions": [float(f) for f in forces / start]}

    def X_HP(self, context) -> np.ndarray:
        """The part's pose in the palm frame H (4 x 4)."""
        plant, cell = self.cell.plant, self.cell
        plant_context = plant.GetMyContextFromRoot(context)
        palm = plant.GetBodyByName(hand.PALM_BODY, cell.hand)
        return (plant.EvalBodyPoseInWorld(plant_context, palm).inverse()
                @ plant.EvalBodyPoseInWorld(plant_context, cell.part_body)).GetAsMatrix4()

    def _touches(self, context) -> None:
        results = self.station.GetOutputPort("contact_results").Eval(self.station.GetMyContextFromRoot(context))
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            if np.linalg.norm(info.F_Ac_W().translational()) < TOUCH_FORCE:
                continue
            pair = {info.contact_surface().id_M(), info.contact_surface().id_N()}
            fingers = [i for i, ids in self.tips.items() if pair & ids]
            if len(fingers) == 2:
                self._note(f"fingertips {fingers[0]} and {fingers[1]} touched at t = {context.get_time():.3f} s")
            elif fingers and pair & self.part and fingers[0] not in self.allowed_touch:
                self._note(f"fingertip {fingers[0]} touched the part at t = {context.get_time():.3f} s")

    def _note(self, text: str) -> None:
        kind = text.split(" at t")[0]
        if not any(t.startswith(kind) for t in self.touches):
            self.touches.append(text)


def finger_forces(results, tips: dict, part: set) -> np.ndarray:
    """Each finger's contact force magnitude (N) on the part from a ``ContactResults``, in the order
    of ``tips`` (finger -> its collision geometry ids; ``part``: the part's)."""
    fingers = sorted(tips)
    out = np.zeros(len(fingers))
    for k in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(k)
        pair = {info.contact_surface().id_M(), info.contact_surface().id_N()}
        if pair & part:
            for j, i in enumerate(fingers):
                if pair & tips[i]:
                    out[j] += float(np.linalg.norm(info.F_Ac_W().translational()))
    for k in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(k)
        pair = {info.point_pair().id_A, info.point_pair().id_B}
        if pair & part:
            for j, i in enumerate(fingers):
                if pair & tips[i]:
                    out[j] += float(np.linalg.norm(info.contact_force()))
    return out
