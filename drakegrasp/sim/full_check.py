"""The full check: the executed grasp, lifted, loaded in the plane and out of it, and shaken.

:func:`full_check` runs :func:`drakegrasp.sim.execute.execute` on the scenario (first image,
plan, probing, grasp, lift) with the fingertips' friction of
:class:`~drakegrasp.verification.full.FullCheckParams` (none for a sheet part: its grooves alone
must hold it out of the plane), and once the part is held up hands it over to a plant of the
hand and the part alone (:class:`~drakegrasp.sim.held_plant.HandPlant`; ``held_model: cell``
keeps it in the cell), where it:

1. settles it and measures its drift relative to the palm H (every phase's duration is in
   T_n, the period of the part on the fingers' servos; see
   :class:`~drakegrasp.verification.full.FullCheckParams`);
2. applies, each ramped, held, released and followed by a rest, in-plane forces m a in
   ``n_force_directions`` directions and torques m a r_g both ways about the vertical through
   the centre of mass, then a vertical force m a_z up and down and tilting moments m a_z r_g
   both ways about x and y (the table's axes, through the centre of mass;
   :mod:`drakegrasp.sim.disturbance`), and measures each (:class:`PhaseMetrics`);
3. shakes it: the palm runs ``shake_cycles`` turns of a horizontal circle of radius
   ``shake_amplitude`` at ``shake_frequency`` (the radius ramping up over the first half turn
   and down over the last);
4. reads what is left after a last rest, and judges (:func:`~drakegrasp.verification.full.judge_full`);
5. with ``margins``, ramps every load family up from the settled grasp until it fails or its
   ceiling (:mod:`drakegrasp.sim.margins`).

Every pose is the part's relative to the palm; a displacement is the largest over the grasp's
contact points (taken at the height of the centre of mass) and the centre of mass; angles are the
rotation about the vertical and the tilt of the part's plane, both in the world frame. A part
that is not lifted is ``mobile``, and the verdict says from the lift's record why it fell.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from drakegrasp.catalog import PARTS
from drakegrasp.execution.palm import arm_posture
from drakegrasp.hardware import hand
from drakegrasp.sim.commands import through
from drakegrasp.sim.disturbance import disturbance_schedule, out_of_plane_schedule
from drakegrasp.verification.full import (HELD_IN_CELL, HELD_IN_HAND, NOT_EXECUTED, FullCheckParams, FullVerdict,
                                          PhaseMetrics, judge_full, not_lifted_reason)
from drakegrasp.verification.verdict import MOBILE


@dataclass
class FullCheckResult:
    """The execution (:class:`~drakegrasp.sim.execute.ExecutionResult`) and the full check's verdict."""

    execution: object
    verdict: FullVerdict
    params: FullCheckParams
    timings_s: dict = field(default_factory=dict)
    """Wall times (s): the execution until the hand-off (``execution``), the nominal loads and
    shake (``held``) and the margins (``margins``), and simulated times (``*_simulated``)."""

    def to_dict(self) -> dict:
        return {"execution": self.execution.to_dict(), "simulation": self.verdict.to_dict(),
                "check_params": self.params.to_dict()}


def part_kind(part: str) -> str:
    """``"sheet"`` or ``"solid"``: a real part's kind; a built-in example is a solid plate."""
    spec = PARTS.get(part)
    return spec.kind if spec is not None else "solid"


def full_check(scenario, params: Optional[FullCheckParams] = None, execution_params=None, planner_params=None,
               meshcat=None, rank: Optional[int] = None, perceive=None,
               arm_transit: Optional[bool] = None) -> FullCheckResult:
    """Execute ``scenario``'s best executable grasp (or the camera plan's grasp of ``rank``, 1 the
    best; ``perceive`` and ``arm_transit`` as in :func:`~drakegrasp.sim.execute.execute`) and
    check it held up (see the module docstring)."""
    from drakegrasp.sim.execute import execute

    p = params or FullCheckParams()
    mu = p.fingertip_friction(part_kind(scenario.part))
    if mu is not None:
        scenario = replace(scenario, fingertip_friction=mu)
    t0 = time.perf_counter()
    measured = {}

    timings = {}

    def after_lift(held) -> None:
        t = time.perf_counter()
        timings.update(execution=t - t0, execution_simulated=held.simulator.get_context().get_time())
        view = _cell_view(held) if p.held_model == HELD_IN_CELL else \
            _hand_view(held, p, frictionless=scenario.fingertip_friction == 0)
        holding = _Holding(view, held.plan, held.station.cell, p)
        measured.update(holding.run())
        timings.update(held=time.perf_counter() - t,
                       held_simulated=view.context.get_time() - timings["execution_simulated"])
        if p.margins and p.held_model == HELD_IN_HAND and "margins_from" in measured:
            from drakegrasp.sim.margins import measure_margins

            t = time.perf_counter()
            measured["margins"], timings["margins_simulated"] = measure_margins(holding, measured["margins_from"],
                                                                                measured["phases"])
            timings["margins"] = time.perf_counter() - t
        measured["end_time"] = view.context.get_time()

    lift = {k: v for k, v in (("lift_height", p.lift_height), ("lift_hold", p.lift_hold)) if v is not None}
    if lift:  # the check's own lift, clear of the table (FullCheckParams.lift_height)
        from drakegrasp.execution.params import ExecutionParams

        execution_params = replace(execution_params or ExecutionParams(), **lift)
    execution = execute(scenario, execution_params, planner_params, meshcat, after_lift=after_lift, rank=rank,
                        perceive=perceive, arm_transit=arm_transit)
    wall = time.perf_counter() - t0
    sim_time = max(execution.timings_s.get("simulated_s", 0.0), measured.get("end_time", 0.0))
    plan = execution.plan
    grip = {"grip_basis": plan.grip_basis, "grip_friction": plan.grip_friction}
    if "phases" not in measured:
        lifted = execution.lifted
        verdict_name = MOBILE if execution.probes and len(execution.probes) == len(plan.fingers) \
            and plan.executable and not lifted else NOT_EXECUTED
        reason = not_lifted_reason(execution.message, execution.lift_record, grip["grip_basis"],
                                   scenario.fingertip_friction, p) if verdict_name == MOBILE else execution.message
        verdict = FullVerdict(verdict_name, (reason,), scenario.fingertip_friction, lifted,
                              execution.lift_height_m, execution.slip_m, 0.0, (), (), None, None,
                              *_scales(None, p, 0, 0.0), None, sim_time, wall, **grip,
                              margins=_unmeasured_margins(p, "the part was not held up"
                                                          if verdict_name == MOBILE else "the grasp was not executed"))
        return FullCheckResult(execution, verdict, p, timings)
    m = measured
    verdict_name, reasons = judge_full(m["settle_displacement"], m["phases"], p, m["n_expected"], m["residual"])
    margins = m.get("margins") or _unmeasured_margins(
        p, "margins are off (FullCheckParams.margins)" if not p.margins else
        "margins are measured in the hand's plant (held_model: hand)" if p.held_model != HELD_IN_HAND else
        "the part was lost while settling")
    verdict = FullVerdict(verdict_name, reasons, scenario.fingertip_friction, execution.lifted,
                          execution.lift_height_m, execution.slip_m, m["settle_displacement"], m["settle_forces"],
                          tuple(m["phases"]), None if m["residual"] is None else m["residual"][0],
                          None if m["residual"] is None else m["residual"][1], *m["scales"], m["escaped_during"],
                          sim_time, wall, **grip, margins=margins, held_model=p.held_model)
    return FullCheckResult(execution, verdict, p, timings)


def _unmeasured_margins(p: FullCheckParams, why: str) -> dict:
    from drakegrasp.sim.margins import unmeasured

    return unmeasured(p, why)


def _scales(body, p: FullCheckParams, n_fingers: int, servo_stiffness: float) -> tuple:
    """(mass kg, r_g m, T_n s, force N, torque N m, vertical force N, tilt moment N m, shake's
    peak acceleration m/s^2) of the part ``body`` held by ``n_fingers`` servos of
    ``servo_stiffness`` (N/m) (zeros without a body)."""
    shake = (2 * math.pi * p.shake_frequency) ** 2 * p.shake_amplitude
    if body is None:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, shake
    M = body.default_spatial_inertia()
    mass = float(M.get_mass())
    I_cm = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    r_g = math.sqrt(float(I_cm[2, 2]) / mass)
    period = 2 * math.pi * math.sqrt(mass / (n_fingers * servo_stiffness))
    force, vertical = mass * p.disturbance_acceleration, mass * p.out_of_plane_acceleration
    return mass, r_g, period, force, force * r_g, vertical, vertical * r_g, shake


class _CellView:
    """The held part in the cell itself (``held_model: cell``): the arm moves the palm for the shake."""

    def __init__(self, held):
        self.held = held
        cell = held.station.cell
        self.plant, self.simulator = cell.plant, held.simulator
        self.context = held.simulator.get_mutable_context()
        self.palm = self.plant.GetBodyByName(hand.PALM_BODY, cell.hand)
        self.part_body = cell.part_body
        self.tips, self.part, self.loads = held.watch.tips, held.watch.part, held.loads

    def contact_results(self):
        station = self.held.station
        return station.GetOutputPort("contact_results").Eval(station.GetMyContextFromRoot(self.context))

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        plant_context = self.plant.GetMyContextFromRoot(self.context)
        X_WH = self.plant.EvalBodyPoseInWorld(plant_context, self.palm)
        X_WP = self.plant.EvalBodyPoseInWorld(plant_context, self.part_body)
        return (X_WH.inverse() @ X_WP).GetAsMatrix4(), X_WH.rotation().matrix()

    def start_shake(self, p: FullCheckParams) -> float:
        """Command the arm through the shake's palm path (closed-form IK at each waypoint); its end time."""
        held = self.held
        q = [held.commands.arm_at(self.context.get_time())]
        from drakegrasp.sim.held_plant import shake_offsets

        for offset in shake_offsets(p)[1:-1]:
            X_k = held.X_TH.copy()
            X_k[:2, 3] += offset
            q.append(arm_posture(X_k, q[-1]))
        q.append(q[0])
        n = p.shake_waypoints_per_cycle
        held.commands.set_arm(through(self.context.get_time(), [1.0 / (p.shake_frequency * n)] * (len(q) - 1), q))
        return held.commands.arm.end_time()

    def stop_shake(self) -> None:
        pass


def _cell_view(held) -> _CellView:
    return _CellView(held)


def _hand_view(held, p: FullCheckParams, frictionless: bool):
    """The hand's plant at ``held_time_step`` for frictionless fingertips, else at
    ``friction_held_time_step`` (a friction grip's creep grows with the step)."""
    from drakegrasp.sim.held_plant import HandPlant

    return HandPlant(held, p.held_time_step if frictionless else p.friction_held_time_step)


class _Holding:
    """Drives a held part's simulation (the cell's, or a :class:`HandPlant`'s) through the full check."""

    def __init__(self, view, plan, cell, params: FullCheckParams):
        self.view, self.p = view, params
        self.simulator, self.context = view.simulator, view.context
        X_PT = np.linalg.inv(cell.X_TP.GetAsMatrix4())
        com = np.asarray(cell.part_body.default_com(), float).reshape(3)
        contacts_P = [X_PT[:2, :2] @ np.asarray(f.contact_T) + X_PT[:2, 3] for f in plan.fingers]
        #: Tracked points of the part, in P: its planned contacts (at the height of the centre of
        #: mass) and its centre of mass.
        self.points_P = np.array([[c[0], c[1], com[2]] for c in contacts_P] + [list(com)], float)
        self.scales = _scales(cell.part_body, params, len(plan.fingers), cell.scenario.finger_servo.p)

    # -- measurements --------------------------------------------------------------------------

    def moved(self, X_ref: np.ndarray) -> dict:
        """How the part moved relative to the palm from X_ref (its X_HP): the largest displacement
        of the tracked points, the displacement of the centre of mass and the rotation vector (in
        W), the rotation about the vertical and the tilt."""
        X_now, R_WH = self.view.poses()
        p = np.column_stack([self.points_P, np.ones(len(self.points_P))]).T
        d_H = (X_now @ p - X_ref @ p)[:3]
        R_W = R_WH @ (X_now[:3, :3] @ X_ref[:3, :3].T) @ R_WH.T
        w = 0.5 * np.array([R_W[2, 1] - R_W[1, 2], R_W[0, 2] - R_W[2, 0], R_W[1, 0] - R_W[0, 1]])
        return {"displacement": float(np.max(np.linalg.norm(d_H, axis=0))), "com_W": R_WH @ d_H[:, -1],
                "w_W": w, "rotation": abs(math.atan2(R_W[1, 0], R_W[0, 0])),
                "tilt": math.acos(min(1.0, max(-1.0, float(R_W[2, 2]))))}

    def forces(self) -> np.ndarray:
        """Each finger's contact force magnitude (N) on the part."""
        from drakegrasp.sim.monitor import finger_forces

        return finger_forces(self.view.contact_results(), self.view.tips, self.view.part)

    def advance(self, t_end: float, X_ref: np.ndarray, on_sample=None) -> bool:
        """Advance to ``t_end`` (s) sampling every ``sample_period``; True (and stop) once the part
        moved past ``escape_displacement``, or once ``on_sample`` returns True."""
        t = self.context.get_time()
        steps = max(1, int(math.ceil((t_end - t) / self.p.sample_period - 1e-9)))
        for k in range(1, steps + 1):
            self.simulator.AdvanceTo(t + (t_end - t) * k / steps)
            moved = self.moved(X_ref)
            if on_sample is not None and on_sample(moved):
                return True
            if moved["displacement"] > self.p.escape_displacement:
                return True
        return False

    # -- the check -----------------------------------------------------------------------------

    def run(self) -> dict:
        p = self.p
        mass, r_g, T_n, force, torque, vertical, tilt, shake = self.scales
        X_start, _ = self.view.poses()
        drift = [0.0]
        now = self.context.get_time()
        settle, ramp, hold, rest = p.durations(T_n)
        escaped = self.advance(now + settle, X_start,
                               lambda m: drift.__setitem__(0, max(drift[0], m["displacement"])))
        X_ref, _ = self.view.poses()
        settled = self.forces()
        out = {"settle_displacement": drift[0], "settle_forces": tuple(float(f) for f in settled), "phases": [],
               "residual": None, "escaped_during": "settling" if escaped else None, "scales": self.scales}
        start = self.context.get_time()
        timing = (ramp, hold, rest)
        schedule = disturbance_schedule(start, force, torque, p.n_force_directions, *timing)
        schedule += out_of_plane_schedule(schedule[-1].end, vertical, tilt, *timing)
        out["n_expected"] = len(schedule) + 1
        if escaped:
            return out
        out["margins_from"] = (self.context.Clone(), X_ref, settled)
        self.view.loads.set_schedule(schedule)
        for d in schedule:
            metrics = self._load(d, X_ref, settled)
            out["phases"].append(metrics)
            if metrics.escaped:
                out["escaped_during"] = d.name
                return out
        self.view.loads.set_schedule(())
        metrics = self._shake(X_ref, settled, mass * shake, rest)
        out["phases"].append(metrics)
        if metrics.escaped:
            out["escaped_during"] = "shake"
            return out
        end = self.moved(X_ref)
        out["residual"] = (end["displacement"], max(end["rotation"], end["tilt"]))
        return out

    def sampler(self, X_ref, settled):
        """(peaks dict, least force fractions, ``sample(moved)``): the peaks from X_ref and each
        finger's least contact force as a fraction of ``settled``, updated by every sample."""
        peak = {"displacement": 0.0, "rotation": 0.0, "tilt": 0.0, "vertical": 0.0}
        least = np.full(len(settled), np.inf)
        reference = np.where(settled > 0, settled, np.inf)

        def sample(m):
            for key in ("displacement", "rotation", "tilt"):
                peak[key] = max(peak[key], m[key])
            peak["vertical"] = max(peak["vertical"], abs(float(m["com_W"][2])))
            np.minimum(least, self.forces() / reference, out=least)

        return peak, least, sample

    def _phase(self, t_held: float, t_end: float, X_ref, settled) -> tuple:
        """Run a phase to ``t_end``: (peaks dict, least force fractions, escaped, motion at t_held
        from the pose at the start, motion at the end from the settled pose X_ref and from the
        pose at the start). Peaks are from X_ref."""
        X_before, _ = self.view.poses()
        peak, least, sample = self.sampler(X_ref, settled)
        escaped = self.advance(t_held, X_ref, sample)
        at_held = self.moved(X_before)  # the load's own effect: a friction grip may have crept before it
        if not escaped:
            escaped = self.advance(t_end, X_ref, sample)
        return (peak, np.where(np.isfinite(least), least, 0.0), escaped, at_held, self.moved(X_ref),
                self.moved(X_before))

    def _metrics(self, name, kind, direction, magnitude, peak, least, escaped, end, slip, stiffness) -> PhaseMetrics:
        return PhaseMetrics(name, kind, float(direction), float(magnitude), peak["displacement"], peak["rotation"],
                            peak["tilt"], peak["vertical"], end["displacement"], max(end["rotation"], end["tilt"]),
                            stiffness, tuple(float(x) for x in least),
                            bool(np.all(least > self.p.min_contact_force)), bool(escaped), slip["displacement"],
                            max(slip["rotation"], slip["tilt"]))

    def _load(self, d, X_ref, settled) -> PhaseMetrics:
        peak, least, escaped, held, end, slip = self._phase(d.released_at, d.end, X_ref, settled)
        if d.kind == "force":
            along = float(np.array([math.cos(d.direction), math.sin(d.direction)]) @ held["com_W"][:2])
        elif d.kind == "vertical force":
            along = float(d.direction * held["com_W"][2])
        elif d.kind == "torque":
            along = float(d.direction * held["w_W"][2])
        else:  # a tilt about the in-plane axis at angle `direction`
            along = float(np.array([math.cos(d.direction), math.sin(d.direction)]) @ held["w_W"][:2])
        stiffness = d.magnitude / along if along > 0 and not escaped else 0.0
        return self._metrics(d.name, d.kind, d.direction, d.magnitude, peak, least, escaped, end, slip, stiffness)

    def _shake(self, X_ref, settled, peak_force: float, rest: float) -> PhaseMetrics:
        end_of_shake = self.view.start_shake(self.p)
        peak, least, escaped, _, end, slip = self._phase(end_of_shake, end_of_shake + 2 * rest, X_ref, settled)
        self.view.stop_shake()
        return self._metrics("shake", "shake", 0.0, peak_force, peak, least, escaped, end, slip, 0.0)
