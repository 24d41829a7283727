"""Disturbance loads on the part: a schedule of ramped, held and released wrenches, and the
LeafSystem that applies it as an ``ExternallyAppliedSpatialForce``.

A :class:`Disturbance` is one load on the part, a force (N) through the part's centre of mass
or a torque (N m) about an axis through it, with its phases: ramp up, hold, ramp down
(release), rest. The planar check's loads lie in the plane (a force in x, y; a torque about z);
the full check adds the out-of-plane ones (a force along z, a tilting moment about x or y).
Ramps are smooth (``3 s^2 - 2 s^3``), so the load has no step. A schedule is a tuple of
disturbances that follow each other in time; :func:`disturbance_schedule` lays out the planar
check's (forces in ``n`` directions, then torques both ways), :func:`out_of_plane_schedule`
the full check's additions (a force up and down, tilting moments both ways about x and y).
:class:`DisturbanceSource` outputs the load of a schedule at the context's time on the
plant's ``applied_spatial_force`` input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem


@dataclass(frozen=True)
class Disturbance:
    """One load: ``force`` (fx, fy) in N through the centre of mass and ``torque`` (N m) about
    z, ramped up from ``start`` (s) over ``ramp`` (s), held ``hold`` (s), ramped down over
    ``ramp`` and followed by ``rest`` (s) without load; out of the plane, ``force_z`` (N) and
    the tilting moment ``moment_xy`` (N m about x and y). All in the world frame W."""

    name: str
    kind: str
    """``"force"`` or ``"torque"`` (in the plane), ``"vertical force"`` or ``"tilt"`` (out of it)."""
    direction: float
    """Force: its direction (rad from +x); torque and vertical force: its sign (+1 counter-clockwise
    or up, -1); tilt: the direction of its axis in the plane (rad from +x)."""
    force: tuple[float, float]
    torque: float
    start: float
    ramp: float
    hold: float
    rest: float
    force_z: float = 0.0
    moment_xy: tuple[float, float] = (0.0, 0.0)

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
        return float(np.linalg.norm([*self.force, self.force_z]) if "force" in self.kind else
                     np.linalg.norm([*self.moment_xy, self.torque]))

    def shifted(self, dt: float) -> "Disturbance":
        """The same load ``dt`` (s) later."""
        return replace(self, start=self.start + dt)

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


def out_of_plane_schedule(start: float, force: float, moment: float, ramp: float, hold: float,
                          rest: float) -> tuple[Disturbance, ...]:
    """The full check's out-of-plane loads from ``start`` (s): a force ``force`` (N) up, then
    down, then tilting moments ``moment`` (N m) about +x, -x, +y and -y, each with the given
    ramp, hold and rest (s)."""
    out, t = [], start
    for sign in (1.0, -1.0):
        name = "force " + ("up" if sign > 0 else "down")
        out.append(Disturbance(name, "vertical force", sign, (0.0, 0.0), 0.0, t, ramp, hold, rest, sign * force))
        t = out[-1].end
    for axis, label in ((0.0, "x"), (math.pi, "-x"), (0.5 * math.pi, "y"), (1.5 * math.pi, "-y")):
        m = (_clean(moment * math.cos(axis)), _clean(moment * math.sin(axis)))
        out.append(Disturbance(f"tilt about {label}", "tilt", axis, (0.0, 0.0), 0.0, t, ramp, hold, rest, 0.0, m))
        t = out[-1].end
    return tuple(out)


def _clean(x: float) -> float:
    """cos/sin of multiples of 45 degrees without their 1e-17 remainders."""
    return 0.0 if abs(x) < 1e-12 * (1.0 + abs(x)) else x


def wrench_at(schedule: tuple[Disturbance, ...], t: float) -> tuple[float, float, float]:
    """The in-plane load (fx N, fy N, tau_z N m) of ``schedule`` at time ``t`` (s): the planar part
    of :func:`spatial_wrench_at`."""
    w = spatial_wrench_at(schedule, t)
    return float(w[3]), float(w[4]), float(w[2])


def spatial_wrench_at(schedule: tuple[Disturbance, ...], t: float) -> np.ndarray:
    """The load [tau_x, tau_y, tau_z (N m), f_x, f_y, f_z (N)] of ``schedule`` at time ``t`` (s)."""
    out = np.zeros(6)
    for d in schedule:
        s = d.level(t)
        if s:
            out += s * np.array([*d.moment_xy, d.torque, *d.force, d.force_z])
    return out


class DisturbanceSource(LeafSystem):
    """Applies a disturbance schedule to one body as an ``ExternallyAppliedSpatialForce``.

    Output ``spatial_forces``: a one-element list for the plant's
    ``get_applied_spatial_force_input_port()``: the load of :func:`spatial_wrench_at` at the
    context's time, applied at the point ``p_BoBq_B`` of the body (its centre of mass),
    expressed in the world frame W. :meth:`set_schedule` replaces the schedule between phases
    of a simulation (like :class:`~drakegrasp.sim.commands.CommandSource`'s trajectories, it is
    not part of the context: one source serves one simulation at a time).
    """

    def __init__(self, body_index, p_BoBq_B, schedule: tuple[Disturbance, ...]):
        super().__init__()
        self._body_index = body_index
        self._p_BoBq_B = np.asarray(p_BoBq_B, float).reshape(3)
        self.schedule = tuple(schedule)
        self.DeclareAbstractOutputPort("spatial_forces", lambda: Value([ExternallyAppliedSpatialForce()]),
                                       self._calc)

    def _calc(self, context, output) -> None:
        w = spatial_wrench_at(self.schedule, context.get_time())
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body_index
        applied.p_BoBq_B = self._p_BoBq_B
        applied.F_Bq_W = SpatialForce(tau=w[:3], f=w[3:])
        output.set_value([applied])

    def set_schedule(self, schedule: tuple[Disturbance, ...]) -> None:
        self.schedule = tuple(schedule)

    @property
    def end(self) -> float:
        """Time (s) the schedule's last rest ends."""
        return self.schedule[-1].end if self.schedule else 0.0
