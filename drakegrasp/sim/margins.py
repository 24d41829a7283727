"""Holding margins: each load family ramped up from the settled grasp until it fails or its ceiling.

The full check's nominal loads say whether the grasp holds the cell's handling loads; the margins
say how far it is from failing. For each family of ``MARGIN_FAMILIES`` (in-plane forces in
``n_force_directions`` directions, the torque both ways, the vertical force up and down, tilting
moments about x, -x, y and -y, and the shake) a :class:`RampLoad` starts from the settled grasp
(the state saved after settling, restored before each ramp), rises smoothly to the family's
nominal load over a ``load_ramp`` and then doubles every ``margin_doubling`` T_n (at least
``min_margin_doubling`` s) until the grasp fails or the load reaches ``margin_ceiling``, where it
is held for a ``load_hold``. Forces are in g (m g), moments in m g r_g; the shake is the palm's
acceleration on its circle at ``shake_frequency``, in g (in the hand's plant, its inertial load
on every body), growing as the other ramps do.

A ramp fails at the first sample where the part has moved past one of the nominal check's limits
under load (``max_displacement``, ``max_rotation``, ``max_tilt``), a finger's contact force has
fallen below ``min_contact_force`` of its settled force, or the part is lost; its capacity is the
load of the last sample that held. A family's capacity is its least ramp's; once one ramp has
failed, the family's later ramps stop at that capacity (they can only lower it), and the ramps
run from the direction the nominal loads found softest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from drakegrasp.verification.full import GRAVITY, MARGIN_FAMILIES, FullCheckParams


@dataclass(frozen=True)
class RampLoad:
    """One margin ramp: the wrench of one unit of load (``force`` fx, fy and ``force_z`` in N,
    ``torque`` about z and ``moment_xy`` in N m, in W: m g or m g r_g along the ramp's
    direction) times :meth:`level`, from ``start`` (s)."""

    name: str
    kind: str
    direction: float
    force: tuple[float, float]
    torque: float
    force_z: float
    moment_xy: tuple[float, float]
    start: float
    rise: float
    initial: float
    doubling: float
    ceiling: float
    hold: float

    @property
    def at_ceiling(self) -> float:
        """Time (s) the load reaches the ceiling."""
        grow = math.log2(self.ceiling / self.initial) * self.doubling if self.ceiling > self.initial else 0.0
        return self.start + self.rise + grow

    @property
    def end(self) -> float:
        """Time (s) the ramp ends: the ceiling held for ``hold``."""
        return self.at_ceiling + self.hold

    def level(self, t: float) -> float:
        """The load at time ``t`` (s) in units: a smooth rise to ``initial`` over ``rise``, then
        doubling every ``doubling`` up to ``ceiling``."""
        if t <= self.start:
            return 0.0
        if t < self.start + self.rise:
            s = (t - self.start) / self.rise
            return min(self.initial, self.ceiling) * s * s * (3.0 - 2.0 * s)
        return min(self.ceiling, self.initial * 2.0 ** ((t - self.start - self.rise) / self.doubling))


def family_ramps(p: FullCheckParams, mass: float, r_g: float) -> dict:
    """Per family, its ramps' (name, kind, direction, unit wrench as RampLoad fields)."""
    w, m = mass * GRAVITY, mass * GRAVITY * r_g
    clean = lambda x: 0.0 if abs(x) < 1e-12 else x  # noqa: E731
    forces = []
    for k in range(p.n_force_directions):
        a = 2 * math.pi * k / p.n_force_directions
        forces.append((f"force {math.degrees(a):.0f} deg", "force", a,
                       dict(force=(clean(w * math.cos(a)), clean(w * math.sin(a))), torque=0.0, force_z=0.0,
                            moment_xy=(0.0, 0.0))))
    none = dict(force=(0.0, 0.0), torque=0.0, force_z=0.0, moment_xy=(0.0, 0.0))
    torques = [(f"torque {'+' if s > 0 else '-'}", "torque", s, {**none, "torque": s * m}) for s in (1.0, -1.0)]
    vertical = [(f"force {'up' if s > 0 else 'down'}", "vertical force", s, {**none, "force_z": s * w})
                for s in (1.0, -1.0)]
    tilts = [(f"tilt about {label}", "tilt", a, {**none, "moment_xy": (clean(m * math.cos(a)), clean(m * math.sin(a)))})
             for a, label in ((0.0, "x"), (math.pi, "-x"), (0.5 * math.pi, "y"), (1.5 * math.pi, "-y"))]
    shake = [("shake", "shake", 0.0, none)]
    return {"in_plane_force": forces, "torque": torques, "vertical_force": vertical, "tilting_moment": tilts,
            "shake": shake}


def unmeasured(p: FullCheckParams, why: str) -> dict:
    """The margins dict of a check that did not measure them, saying why."""
    levels = p.nominal_levels()
    return {family: {"capacity": None, "unit": unit, "ceiling": p.margin_ceiling, "above_ceiling": False,
                     "failed_because": None, "nominal": levels[family], "not_measured": why, "ramps": []}
            for family, unit in MARGIN_FAMILIES.items()}


def _softest_first(ramps: list, phases) -> list:
    """The ramps ordered by the stiffness the nominal load of the same name measured (softest
    first; a ramp without a nominal load, or where the part gave way the wrong way, last)."""
    stiffness = {ph.name: ph.stiffness for ph in phases if ph.stiffness > 0}
    return sorted(ramps, key=lambda r: stiffness.get(r[0], math.inf))


def measure_margins(holding, start: tuple, phases=()) -> tuple[dict, float]:
    """(margins dict as ``FullVerdict.margins``, simulated seconds) of the held part in
    ``holding`` (a :class:`~drakegrasp.sim.full_check._Holding` on the hand's plant), from
    ``start`` = (the context saved after settling, the settled X_HP, the settled finger forces);
    ``phases`` are the nominal loads' metrics (their stiffness orders the ramps)."""
    p = holding.p
    saved, X_ref, settled = start
    mass, r_g, T_n = holding.scales[:3]
    _, ramp_time, hold, _ = p.durations(T_n)
    doubling = max(p.margin_doubling * T_n, p.min_margin_doubling)
    levels = p.nominal_levels()
    out, simulated = {}, 0.0
    for family, ramps in family_ramps(p, mass, r_g).items():
        least: Optional[float] = None
        why: Optional[str] = None
        records = []
        for name, kind, direction, unit_wrench in _softest_first(ramps, phases):
            ceiling = p.margin_ceiling if least is None else least
            t0 = holding.context.get_time()
            _restore(holding, saved)
            load = RampLoad(name, kind, direction, start=holding.context.get_time(), rise=ramp_time,
                            initial=levels[family], doubling=doubling, ceiling=ceiling, hold=hold, **unit_wrench)
            capacity, failure = _run_ramp(holding, load, X_ref, settled)
            simulated += holding.context.get_time() - t0
            records.append({"name": name, "capacity": capacity, "held_to": ceiling if failure is None else None,
                            "failed_because": failure})
            if failure is not None and (least is None or capacity < least):
                least, why = capacity, f"{name} at {capacity:.3g} {MARGIN_FAMILIES[family]}: {failure}"
        out[family] = {"capacity": least, "unit": MARGIN_FAMILIES[family], "ceiling": p.margin_ceiling,
                       "above_ceiling": least is None, "failed_because": why, "nominal": levels[family],
                       "ramps": records}
    return out, simulated


def _restore(holding, saved) -> None:
    """The settled grasp again (its state, not its time: time runs on), with no load on."""
    view = holding.view
    now = holding.context.get_time()
    holding.context.SetTimeStateAndParametersFrom(saved)
    holding.context.SetTime(now)
    view.loads.set_schedule(())
    view.loads.set_palm_acceleration(None)
    holding.simulator.Initialize()


def _run_ramp(holding, load: RampLoad, X_ref, settled) -> tuple[float, Optional[str]]:
    """(capacity in the family's unit, why it failed or None if it held to the ramp's ceiling)."""
    p, view = holding.p, holding.view
    if load.kind == "shake":
        omega = 2 * math.pi * p.shake_frequency

        def palm_acceleration(t: float) -> np.ndarray:
            theta = omega * (t - load.start)
            return GRAVITY * load.level(t) * np.array([-math.cos(theta), -math.sin(theta), 0.0])

        view.loads.set_palm_acceleration(palm_acceleration)
    else:
        view.loads.set_schedule((load,))
    reference = np.where(settled > 0, settled, np.inf)
    held = [0.0]
    failure: list[Optional[str]] = [None]
    mm = lambda x: f"{x * 1e3:.3g} mm"  # noqa: E731

    def sample(m) -> bool:
        t = holding.context.get_time()
        fractions = holding.forces() / reference
        if m["displacement"] > p.escape_displacement:
            failure[0] = f"the part was lost (moved more than {mm(p.escape_displacement)})"
        elif m["displacement"] > p.max_displacement:
            failure[0] = f"displacement {mm(m['displacement'])} (> {mm(p.max_displacement)})"
        elif m["rotation"] > p.max_rotation:
            failure[0] = f"rotation {m['rotation']:.3g} rad (> {p.max_rotation:g})"
        elif m["tilt"] > p.max_tilt:
            failure[0] = f"tilt {m['tilt']:.3g} rad (> {p.max_tilt:g})"
        elif not np.all(fractions > p.min_contact_force):
            lost = [str(i + 1) for i, f in enumerate(fractions) if not f > p.min_contact_force]
            failure[0] = f"finger {', '.join(lost)} lost contact"
        else:
            held[0] = load.level(t)
            return False
        return True

    holding.advance(load.end, X_ref, sample)
    view.loads.set_schedule(())
    view.loads.set_palm_acceleration(None)
    return held[0], failure[0]
