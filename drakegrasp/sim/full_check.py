"""The full check: the executed grasp, lifted, loaded in the plane and out of it, and shaken.

:func:`full_check` runs :func:`drakegrasp.sim.execute.execute` on the scenario (first image,
plan, probing, grasp, lift) with the fingertips' friction of
:class:`~drakegrasp.verification.full.FullCheckParams` (none for a sheet part: its grooves alone
must hold it out of the plane), and once the part is held up:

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
   and down over the last), each waypoint placed by the closed-form arm IK;
4. reads what is left after a last rest, and judges (:func:`~drakegrasp.verification.full.judge_full`).

Every pose is the part's relative to the palm; a displacement is the largest over the grasp's
contact points (taken at the height of the centre of mass) and the centre of mass; angles are the rotation about the vertical and the tilt
of the part's plane, both in the world frame.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from drakegrasp.catalog import PARTS
from drakegrasp.execution.palm import arm_posture
from drakegrasp.hardware import hand
from drakegrasp.sim.commands import through
from drakegrasp.sim.disturbance import disturbance_schedule, out_of_plane_schedule
from drakegrasp.verification.full import NOT_EXECUTED, FullCheckParams, FullVerdict, PhaseMetrics, judge_full
from drakegrasp.verification.verdict import MOBILE


@dataclass
class FullCheckResult:
    """The execution (:class:`~drakegrasp.sim.execute.ExecutionResult`) and the full check's verdict."""

    execution: object
    verdict: FullVerdict
    params: FullCheckParams

    def to_dict(self) -> dict:
        return {"execution": self.execution.to_dict(), "simulation": self.verdict.to_dict(),
                "check_params": self.params.to_dict()}


def part_kind(part: str) -> str:
    """``"sheet"`` or ``"solid"``: a real part's kind; a built-in example is a solid plate."""
    spec = PARTS.get(part)
    return spec.kind if spec is not None else "solid"


def full_check(scenario, params: Optional[FullCheckParams] = None, execution_params=None, planner_params=None,
               meshcat=None, rank: Optional[int] = None, perceive=None) -> FullCheckResult:
    """Execute ``scenario``'s best executable grasp (or the camera plan's grasp of ``rank``, 1 the
    best; ``perceive`` as in :func:`~drakegrasp.sim.execute.execute`) and check it held up (see
    the module docstring)."""
    from drakegrasp.sim.execute import execute

    p = params or FullCheckParams()
    mu = p.fingertip_friction(part_kind(scenario.part))
    if mu is not None:
        scenario = replace(scenario, fingertip_friction=mu)
    t0 = time.perf_counter()
    measured = {}
    execution = execute(scenario, execution_params, planner_params, meshcat,
                        after_lift=lambda held: measured.update(_Holding(held, p).run()), rank=rank,
                        perceive=perceive)
    wall = time.perf_counter() - t0
    sim_time = execution.timings_s.get("simulated_s", 0.0)
    if "phases" not in measured:
        lifted = execution.lifted
        verdict_name = MOBILE if execution.probes and len(execution.probes) == len(execution.plan.fingers) \
            and execution.plan.executable and not lifted else NOT_EXECUTED
        reason = f"not lifted: {execution.message}" if verdict_name == MOBILE else execution.message
        verdict = FullVerdict(verdict_name, (reason,), scenario.fingertip_friction, lifted,
                              execution.lift_height_m, execution.slip_m, 0.0, (), (), None, None,
                              *_scales(None, p, 0, 0.0), None, sim_time, wall)
        return FullCheckResult(execution, verdict, p)
    m = measured
    verdict_name, reasons = judge_full(m["settle_displacement"], m["phases"], p, m["n_expected"], m["residual"])
    verdict = FullVerdict(verdict_name, reasons, scenario.fingertip_friction, execution.lifted,
                          execution.lift_height_m, execution.slip_m, m["settle_displacement"], m["settle_forces"],
                          tuple(m["phases"]), None if m["residual"] is None else m["residual"][0],
                          None if m["residual"] is None else m["residual"][1], *m["scales"], m["escaped_during"],
                          sim_time, wall)
    return FullCheckResult(execution, verdict, p)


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


class _Holding:
    """Drives the simulation of a :class:`~drakegrasp.sim.execute.HeldPart` through the full check."""

    def __init__(self, held, params: FullCheckParams):
        self.held, self.p = held, params
        cell = held.station.cell
        self.cell, self.plant = cell, cell.plant
        self.simulator = held.simulator
        self.context = held.simulator.get_mutable_context()
        self.palm = self.plant.GetBodyByName(hand.PALM_BODY, cell.hand)
        X_PT = np.linalg.inv(cell.X_TP.GetAsMatrix4())
        com = np.asarray(cell.part_body.default_com(), float).reshape(3)
        contacts_P = [X_PT[:2, :2] @ np.asarray(f.contact_T) + X_PT[:2, 3] for f in held.plan.fingers]
        #: Tracked points of the part, in P: its planned contacts (at the height of the centre of
        #: mass) and its centre of mass.
        self.points_P = np.array([[c[0], c[1], com[2]] for c in contacts_P] + [list(com)], float)
        self.tips, self.part = held.watch.tips, held.watch.part
        self.scales = _scales(cell.part_body, params, len(held.plan.fingers), cell.scenario.finger_servo.p)

    # -- measurements --------------------------------------------------------------------------

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        """(X_HP, R_WH) now, as 4x4 and 3x3 arrays."""
        plant_context = self.plant.GetMyContextFromRoot(self.context)
        X_WH = self.plant.EvalBodyPoseInWorld(plant_context, self.palm)
        X_WP = self.plant.EvalBodyPoseInWorld(plant_context, self.cell.part_body)
        return (X_WH.inverse() @ X_WP).GetAsMatrix4(), X_WH.rotation().matrix()

    def moved(self, X_ref: np.ndarray) -> dict:
        """How the part moved relative to the palm from X_ref (its X_HP): the largest displacement
        of the tracked points, the displacement of the centre of mass and the rotation vector (in
        W), the rotation about the vertical and the tilt."""
        X_now, R_WH = self.poses()
        p = np.column_stack([self.points_P, np.ones(len(self.points_P))]).T
        d_H = (X_now @ p - X_ref @ p)[:3]
        R_W = R_WH @ (X_now[:3, :3] @ X_ref[:3, :3].T) @ R_WH.T
        w = 0.5 * np.array([R_W[2, 1] - R_W[1, 2], R_W[0, 2] - R_W[2, 0], R_W[1, 0] - R_W[0, 1]])
        return {"displacement": float(np.max(np.linalg.norm(d_H, axis=0))), "com_W": R_WH @ d_H[:, -1],
                "w_W": w, "rotation": abs(math.atan2(R_W[1, 0], R_W[0, 0])),
                "tilt": math.acos(min(1.0, max(-1.0, float(R_W[2, 2]))))}

    def forces(self) -> np.ndarray:
        """Each finger's contact force magnitude (N) on the part."""
        station = self.held.station
        results = station.GetOutputPort("contact_results").Eval(station.GetMyContextFromRoot(self.context))
        out = np.zeros(len(self.tips))
        fingers = sorted(self.tips)
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            pair = {info.contact_surface().id_M(), info.contact_surface().id_N()}
            if pair & self.part:
                for j, i in enumerate(fingers):
                    if pair & self.tips[i]:
                        out[j] += float(np.linalg.norm(info.F_Ac_W().translational()))
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = {info.point_pair().id_A, info.point_pair().id_B}
            if pair & self.part:
                for j, i in enumerate(fingers):
                    if pair & self.tips[i]:
                        out[j] += float(np.linalg.norm(info.contact_force()))
        return out

    def advance(self, t_end: float, X_ref: np.ndarray, on_sample=None) -> bool:
        """Advance to ``t_end`` (s) sampling every ``sample_period``; True (and stop) once the part
        moved past ``escape_displacement``."""
        t = self.context.get_time()
        steps = max(1, int(math.ceil((t_end - t) / self.p.sample_period - 1e-9)))
        for k in range(1, steps + 1):
            self.simulator.AdvanceTo(t + (t_end - t) * k / steps)
            moved = self.moved(X_ref)
            if on_sample is not None:
                on_sample(moved)
            if moved["displacement"] > self.p.escape_displacement:
                return True
        return False

    # -- the check -----------------------------------------------------------------------------

    def run(self) -> dict:
        p = self.p
        mass, r_g, T_n, force, torque, vertical, tilt, shake = self.scales
        X_start, _ = self.poses()
        drift = [0.0]
        now = self.context.get_time()
        settle, ramp, hold, rest = p.durations(T_n)
        escaped = self.advance(now + settle, X_start,
                               lambda m: drift.__setitem__(0, max(drift[0], m["displacement"])))
        X_ref, _ = self.poses()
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
        self.held.loads.set_schedule(schedule)
        for d in schedule:
            metrics = self._load(d, X_ref, settled)
            out["phases"].append(metrics)
            if metrics.escaped:
                out["escaped_during"] = d.name
                return out
        self.held.loads.set_schedule(())
        metrics = self._shake(X_ref, settled, mass * shake, rest)
        out["phases"].append(metrics)
        if metrics.escaped:
            out["escaped_during"] = "shake"
            return out
        end = self.moved(X_ref)
        out["residual"] = (end["displacement"], max(end["rotation"], end["tilt"]))
        return out

    def _phase(self, t_held: float, t_end: float, X_ref, settled) -> tuple:
        """Run a phase to ``t_end``: (peaks dict, least force fractions, escaped, motion at t_held
        from the pose at the start, motion at the end from the settled pose X_ref and from the
        pose at the start). Peaks are from X_ref."""
        X_before, _ = self.poses()
        peak = {"displacement": 0.0, "rotation": 0.0, "tilt": 0.0, "vertical": 0.0}
        least = np.full(len(settled), np.inf)
        reference = np.where(settled > 0, settled, np.inf)

        def sample(m):
            for key in ("displacement", "rotation", "tilt"):
                peak[key] = max(peak[key], m[key])
            peak["vertical"] = max(peak["vertical"], abs(float(m["com_W"][2])))
            np.minimum(least, self.forces() / reference, out=least)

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
        p, held = self.p, self.held
        n = p.shake_waypoints_per_cycle
        total = n * p.shake_cycles
        q, X = [held.commands.arm_at(self.context.get_time())], held.X_TH
        for k in range(1, total + 1):
            s = k / n  # turns done
            envelope = min(1.0, 2.0 * s, 2.0 * (p.shake_cycles - s))
            theta = 2 * math.pi * s
            X_k = X.copy()
            X_k[:2, 3] += p.shake_amplitude * envelope * np.array([math.cos(theta), math.sin(theta)])
            q.append(arm_posture(X_k, q[-1]))
        q[-1] = q[0]
        start = self.context.get_time()
        held.commands.set_arm(through(start, [1.0 / (p.shake_frequency * n)] * total, q))
        end_of_shake = held.commands.arm.end_time()
        peak, least, escaped, _, end, slip = self._phase(end_of_shake, end_of_shake + 2 * rest, X_ref, settled)
        return self._metrics("shake", "shake", 0.0, peak_force, peak, least, escaped, end, slip, 0.0)


def time_full_check(names=("part1", "part2", "part3"), params: Optional[FullCheckParams] = None) -> dict:
    """Wall time of the full check of each part at its named scenario's pose (``models/scenarios.yaml``
    where there is one, else the default scenario): per name, the wall time (s) of the whole
    check and of its parts (the first image and plans, the simulation), the simulated time (s),
    the wall time per simulated second, and the verdict; the median wall time over the names.
    One run each (a check takes about a minute); for a person at a terminal, not a timed test."""
    from drakegrasp.cell.scenario import Scenario, load_scenario, named_scenarios

    out = {}
    for name in names:
        scenario = load_scenario(scenario_name=name) if name in named_scenarios() else Scenario(part=name)
        checked = full_check(scenario, params)
        v, t = checked.verdict, checked.execution.timings_s
        out[name] = {"wall_s": v.wall_time_s, "first_image_and_plans_s": t.get("first_image_and_plans"),
                     "simulation_s": t.get("simulation"), "simulated_s": v.sim_time_s,
                     "wall_per_simulated_s": (t.get("simulation") or 0.0) / v.sim_time_s if v.sim_time_s else None,
                     "verdict": v.verdict, "reasons": list(v.reasons)}
    walls = [r["wall_s"] for r in out.values()]
    return {"parts": out, "median_wall_s": statistics.median(walls) if walls else None}
