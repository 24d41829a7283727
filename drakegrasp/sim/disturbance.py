"""Disturbance loads on the part: a schedule of ramped, held and released wrenches, and the
LeafSystem that applies it as an ``ExternallyAppliedSpatialForce``.

A :class:`Disturbance` is one in-plane load on the part, a force (N) through the part's centre
of mass or a torque (N m) about the vertical through it, with its phases: ramp up, hold, ramp
down (release), rest. Ramps are smooth (``3 s^2 - 2 s^3``), so the load has no step. A
schedule is a tuple of disturbances that follow each other in time; :func:`disturbance_schedule`
lays out the planar check's (forces in ``n`` directions, then torques both ways).
:class:`DisturbanceSource` outputs the load of a schedule at the context's time on the
plant's ``applied_spatial_force`` input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem


@dataclass(frozen=True)
class Disturbance:
    """One load: ``force`` (fx, fy) in N through the centre of mass and ``torque`` (N m) about
    z, ramped up from ``start`` (s) over ``ramp`` (s), held ``hold`` (s), ramped down over
    ``ramp`` and followed by ``rest`` (s) without load."""

    name: str
    kind: str
    """``"force"`` or ``"torque"``."""
    direction: float
    """Force: its direction (rad from +x); torque: its sign (+1 counter-clockwise, -1)."""
    force: tuple[float, float]
    torque: float
    start: float
    ramp: float
    hold: float
    rest: float

    @property
    def held_from(self) -> float:
        """Time (s) the full load is reached."""
        return self.start + self.ramp

    @property
    def released_at(self) -> float:
        """Time (s) the release (ramp down) begins."""
        return self.start + self.ramp + self.hold

    @property
    def unloaded_at(self) -> float:
        """Time (s) the load is back to zero."""
        return self.released_at + self.ramp

    @property
    def end(self) -> float:
        """Time (s) the rest after the release ends."""
        return self.unloaded_at + self.rest

    @property
    def magnitude(self) -> float:
        """|force| (N) or |torque| (N m)."""
        return math.hypot(*self.force) if self.kind == "force" else abs(self.torque)

    def level(self, t: float) -> float:
        """Fraction (0..1) of the full load at time ``t`` (s)."""
        if t <= self.start or t >= self.unloaded_at:
            return 0.0
        if t < self.held_from:
            return _smoothstep((t - self.start) / self.ramp)
        if t <= self.released_at:
            return 1.0
        return 1.0 - _smoothstep((t - self.released_at) / self.ramp)


def _smoothstep(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def disturbance_schedule(start: float, force: float, torque: float, n_directions: int, ramp: float, hold: float,
                         rest: float) -> tuple[Disturbance, ...]:
    """Forces of magnitude ``force`` (N) in ``n_directions`` directions evenly spaced from +x,
    then the torque ``torque`` (N m) counter-clockwise and clockwise, one after the other from
    ``start`` (s), each with the given ramp, hold and rest (s)."""
    out, t = [], start
    loads = [("force", 2 * math.pi * k / n_directions) for k in range(n_directions)] + [("torque", 1.0),
                                                                                           ("torque", -1.0)]
    for kind, direction in loads:
        if kind == "force":
            f = (force * math.cos(direction), force * math.sin(direction))
            name = f"force {math.degrees(direction):.0f} deg"
            d = Disturbance(name, kind, direction, (_clean(f[0]), _clean(f[1])), 0.0, t, ramp, hold, rest)
        else:
            name = "torque " + ("+" if direction > 0 else "-")
            d = Disturbance(name, kind, direction, (0.0, 0.0), direction * torque, t, ramp, hold, rest)
        out.append(d)
        t = d.end
    return tuple(out)


def _clean(x: float) -> float:
    """cos/sin of multiples of 45 degrees without their 1e-17 remainders."""
    return 0.0 if abs(x) < 1e-12 * (1.0 + abs(x)) else x


def wrench_at(schedule: tuple[Disturbance, ...], t: float) -> tuple[float, float, float]:
    """The load (fx N, fy N, tau_z N m) of ``schedule`` at time ``t`` (s)."""
    fx = fy = tau = 0.0
    for d in schedule:
        s = d.level(t)
        if s:
            fx += s * d.force[0]
            fy += s * d.force[1]
            tau += s * d.torque
    return fx, fy, tau


class DisturbanceSource(LeafSystem):
    """Applies a disturbance schedule to one body as an ``ExternallyAppliedSpatialForce``.

    Output ``spatial_forces``: a one-element list for the plant's
    ``get_applied_spatial_force_input_port()``: the force of :func:`wrench_at` at the
    context's time, applied at the point ``p_BoBq_B`` of the body (its centre of mass), the
    torque about z; both expressed in the world frame W.
    """

    def __init__(self, body_index, p_BoBq_B, schedule: tuple[Disturbance, ...]):
        super().__init__()
        self._body_index = body_index
        self._p_BoBq_B = np.asarray(p_BoBq_B, float).reshape(3)
        self.schedule = tuple(schedule)
        self.DeclareAbstractOutputPort("spatial_forces", lambda: Value([ExternallyAppliedSpatialForce()]),
                                       self._calc)

    def _calc(self, context, output) -> None:
        fx, fy, tau = wrench_at(self.schedule, context.get_time())
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body_index
        applied.p_BoBq_B = self._p_BoBq_B
        applied.F_Bq_W = SpatialForce(tau=[0.0, 0.0, tau], f=[fx, fy, 0.0])
        output.set_value([applied])

    @property
    def end(self) -> float:
        """Time (s) the schedule's last rest ends."""
        return self.schedule[-1].end if self.schedule else 0.0
