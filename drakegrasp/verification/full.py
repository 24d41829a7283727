"""The full check's parameters, measurements and verdict (pure data, no Drake).

The full check (:mod:`drakegrasp.sim.full_check`) executes a grasp in the cell
(:func:`drakegrasp.sim.execute.execute`: probe, grasp, lift), then, with the part held up in
the hand, settles it, loads it in the plane (forces in ``n_force_directions`` directions, a
torque both ways), out of it (a force up and down, tilting moments both ways about x and y)
and shakes it (the palm on a horizontal circle), and measures how the part moves relative to
the palm H. A sheet part is checked with frictionless fingertips (``sheet_fingertip_friction``):
only its grooves hold it out of the plane, and only the grasp's geometry in it. A solid part
is checked with the fingertips' friction (the cell's model, or ``solid_fingertip_friction``): a
frictionless plain fingertip cannot lift it.

Loads are sized as in the planar check, from the part: force m a, torque m a r_g, and out of
the plane m a_z and m a_z r_g. Unlike the planar check's, the thresholds are lengths and angles
of the cell (m, rad), not fractions of r_g: the same hand, servos and fingertips hold every
part, and a millimetre of slip is a millimetre at the fixture whatever the part's size.
:func:`judge_full` turns the measurements into a :class:`FullVerdict`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Optional, Sequence

from drakegrasp.errors import InvalidParameterError
from drakegrasp.verification.verdict import IMMOBILIZED, MOBILE

#: The full check's verdict where the grasp could not be executed (no executable grasp, a probe
#: that found nothing, a blocked path): the check has nothing to judge.
NOT_EXECUTED = "not executed"
#: Where the lifted part is held for the loads (``FullCheckParams.held_model``): a plant of the
#: hand and the part alone, or the whole cell.
HELD_IN_HAND = "hand"
HELD_IN_CELL = "cell"
#: The load families of the margins, with the unit their capacities are given in: g (a force of
#: m g, or a palm acceleration of g) or m g r_g (a moment).
MARGIN_FAMILIES = {"in_plane_force": "g", "torque": "m g r_g", "vertical_force": "g", "tilting_moment": "m g r_g",
                   "shake": "g"}
#: Standard gravity (m/s^2): the unit g of the margins.
GRAVITY = 9.81
#: Longest time step (s) of the hand's plant: the sheet parts' T_n is 9 ms.
MAX_HELD_TIME_STEP = 0.01
#: Range (m) of the full check's lift: at least clear of the table's compliant top, at most the
#: fingers' Z stroke.
MIN_LIFT_HEIGHT = 5e-3
MAX_LIFT_HEIGHT = 0.08
#: Longest hold (s) after the full check's lift.
MAX_LIFT_HOLD = 2.0


@dataclass(frozen=True)
class FullCheckParams:
    """How the full check loads and shakes the lifted part and what counts as held."""

    disturbance_acceleration: float = 2.5
    """a, m/s^2: in-plane forces of m a (N) and torques of m a r_g (N m) about the vertical through
    the centre of mass. A quarter g, the handling load of the cell: about the peak acceleration
    of the execution's own 80 mm lift (2.2 m/s^2, at its start and end) and the shake's. The planar check's 1 g is
    sized against its own preload (ten times the load); here the grip is the execution's, a
    0.8 mm push for a sheet and three times the weight in friction for a solid, and at 1 g part2's
    best grasp, one of whose fingers carries a sixth of the squeeze, loses that finger."""
    out_of_plane_acceleration: float = 2.5
    """a_z, m/s^2: vertical forces of m a_z (N) up and down, on top of gravity, and tilting moments
    of m a_z r_g (N m). A solid part's friction grip holds three times its weight
    (:class:`~drakegrasp.execution.params.ExecutionParams`); with a grip of twice its weight,
    part3 slipped at a_z = 5 by 0.7 mm down and 2 mm under the tilts, at 2.5 by up to 0.7 and
    2.8 mm."""
    n_force_directions: int = 8
    """Directions of the in-plane forces, evenly spaced from the table's +x (>= 4)."""
    settle_time: float = 10.0
    """The part held still before the first load, in T_n (its drift over this time is measured).
    T_n = 2 pi sqrt(m / (n k)) is the period of the part on its n fingers' position servos of
    stiffness k (the station's ``finger_servo.p``): 9 ms for part1 and part2, 25 ms for the
    4.9 kg part3. In T_n, a heavy part's loads are as slow against its own dynamics as a light
    one's; the ``min_*`` durations below keep a light part's loads long enough to show an
    escape that takes its time."""
    load_ramp: float = 3.0
    """Ramp up and ramp down (release) of each load, in T_n (smooth, no step: quasi-static)."""
    load_hold: float = 4.0
    """Each load held at its full value, in T_n."""
    rest_time: float = 4.0
    """Rest after each release, in T_n, before what is left of the motion is read."""
    min_settle_time: float = 0.35
    """s: the least settling time. The cell holds the part only briefly after its lift
    (``lift_hold``), so the rest after the lift is here, in the cheaper plant: grooved part1's
    margins at its shipped pose came out the same to four digits with the cell's 0.3 s hold and
    a 0.1 s settle as with a 0.05 s hold and this settle (tilting moment 18.0 m g r_g), and the
    tilting margin fell to 13.5 with a 0.05 s hold and a 0.1 s settle."""
    min_load_ramp: float = 0.04
    """s: the least ramp. With ramps of 27 ms and holds of 36 ms (3 and 4 T_n of a sheet part)
    part2's best grasp held 1 g in the plane; with 40 and 60 ms it lost a finger and left its
    grooves: an escape takes tens of milliseconds to start."""
    min_load_hold: float = 0.06
    """s: the least hold."""
    min_rest_time: float = 0.06
    """s: the least rest."""
    shake_amplitude: float = 0.01
    """m: radius of the palm's horizontal circle in the shake."""
    shake_frequency: float = 2.5
    """Hz: turns per second of the shake: its peak acceleration is (2 pi f)^2 A (2.5 m/s^2 by
    default, as the loads), reached once the amplitude has ramped up over the first half turn."""
    shake_cycles: int = 2
    """Turns of the shake; over the first half turn the radius ramps up, over the last half down
    (>= 2)."""
    shake_waypoints_per_cycle: int = 16
    """Palm poses per turn, each placed by the closed-form arm IK; the arm's command is a smooth
    spline through them."""
    sample_period: float = 0.005
    """s: how often the part's pose and the finger forces are read."""
    max_settle_displacement: float = 0.3e-3
    """m: largest drift of a contact point or the centre of mass, relative to the palm, while
    settling (the parts' best grasps drift by micrometres)."""
    max_displacement: float = 2e-3
    """m: largest displacement of a contact point or the centre of mass, relative to the palm,
    under a load or the shake, from the settled pose (a groove's half width is 2.5 mm)."""
    max_rotation: float = 0.05
    """rad: largest rotation about the palm's normal under a load or the shake."""
    max_tilt: float = 0.05
    """rad: largest tilt of the part's plane from the palm's under a load or the shake."""
    max_release_displacement: float = 0.5e-3
    """m: how much further the part is from where it was before a load (or the shake) once that
    load is released and rested: a load that moves the part for good (a slide, or a slip of a
    friction grip) leaves it further."""
    max_release_angle: float = 0.01
    """rad: how much further turned or tilted the part is after a load's release and rest than
    before the load."""
    max_residual_displacement: float = 1e-3
    """m: displacement from the settled pose left at the end of the check, every load's slip
    together (a solid part's friction grip creeps a little under each tilt: part3's best grasps
    end 0.3 to 0.6 mm away)."""
    max_residual_angle: float = 0.02
    """rad: rotation or tilt from the settled pose left at the end of the check."""
    min_contact_force: float = 0.02
    """A finger keeps contact while its contact force stays above this fraction of its force at
    the end of settling."""
    escape_displacement: float = 0.02
    """m: displacement relative to the palm at which the simulation stops: the part is lost."""
    held_model: str = HELD_IN_HAND
    """Where the lifted part is held for the loads, the shake and the margins: ``"hand"``, a
    plant of the hand (its palm welded where the arm holds it) and the part alone
    (:mod:`drakegrasp.sim.held_plant`; the shake as the palm's inertial load), or ``"cell"``, the
    whole cell that lifted it (the arm moving the palm for the shake; no margins)."""
    held_time_step: float = 0.004
    """s: the time step of the hand's plant (``held_model: hand``) where the fingertips are
    frictionless (a sheet part in its grooves): the table is out of contact and the arm out of
    the model, so it can be longer than the cell's step. Measured on the held grasp of part1
    at the tests' pose (0.1 s settled, then m g pushed in x for 0.2 s and released), the cell
    (at its former 1 ms step) against the hand's plant at 1, 2 and 4 ms: push 51.2, 51.2, 51.1, 51.3 um, residual 30.8,
    30.8, 30.9, 30.6 um, at 8.2, 8.3, 3.0 and 1.5 s of wall time per simulated second."""
    friction_held_time_step: float = 0.002
    """s: the hand plant's time step where the fingertips have friction (a solid part), whose
    creep under load grows with the step. Measured on part3's held grasp at its shipped
    scenario's pose, the nominal loads from one lifted state: the worst creep (under the tilt
    about -x) 173 um in the cell (at 1 ms), 172, 204 and 545 um in the hand's plant at 1, 2 and 4 ms (the
    last past the verdict's 0.5 mm: the verdict changed), its peak displacement 251, 249, 317
    and 898 um, at 28.5, 19.9, 11.5 and 6.5 s of wall time."""
    lift_height: Optional[float] = 0.01
    """m: how far the cell lifts the part before the check holds it (None: the execution's own
    ``ExecutionParams.lift_height``, 80 mm). Once its underside is clear of the table nothing the
    check measures needs more, and the cell's lift is its dearest phase: a sheet in its grooves
    costs about 7 s of wall time per simulated second there (part1 at its shipped pose: 9.7 s for
    the 80 mm lift and its hold, 1.3 s simulated). See docs/benchmarks.md for the verdicts and
    margins with either lift."""
    lift_hold: Optional[float] = 0.05
    """s: the hold after that lift before the part's rise is read and the check holds it (None:
    the execution's ``ExecutionParams.lift_hold``, 0.3 s); the check's own settling follows."""
    margins: bool = True
    """Whether the margins are measured after the nominal loads: every load family ramped up
    from the settled grasp until it fails or reaches ``margin_ceiling``
    (:mod:`drakegrasp.sim.margins`)."""
    margin_ceiling: float = 25.0
    """The ramps' ceiling, in g for the forces and the shake's palm acceleration and in m g r_g
    for the moments. Grooved part1's vertical capacity was measured between 6 and 20 g (held at
    60 m/s^2, failed at 200 m/s^2), so the ceiling lies above it."""
    margin_doubling: float = 8.0
    """The ramps' rate: the load doubles every this many T_n (after rising smoothly to the nominal
    load over a ``load_ramp``), slow against the part's own dynamics, so that the capacity is
    the quasi-static one within about the load's growth over a T_n (9 % here)."""
    min_margin_doubling: float = 0.05
    """s: the least doubling time of a ramp."""
    sheet_fingertip_friction: Optional[float] = 0.0
    """Fingertip friction coefficient for a sheet part (None: the cell model's)."""
    solid_fingertip_friction: Optional[float] = None
    """Fingertip friction coefficient for a solid part (None: the cell model's, 0.3)."""

    def __post_init__(self):
        positive = ("disturbance_acceleration", "out_of_plane_acceleration", "settle_time", "load_ramp",
                    "load_hold", "rest_time", "min_settle_time", "min_load_ramp", "min_load_hold", "min_rest_time",
                    "shake_amplitude", "shake_frequency", "sample_period",
                    "max_settle_displacement", "max_displacement", "max_rotation", "max_tilt",
                    "max_release_displacement", "max_release_angle", "max_residual_displacement",
                    "max_residual_angle", "escape_displacement", "held_time_step", "friction_held_time_step",
                    "margin_ceiling",
                    "margin_doubling", "min_margin_doubling")
        for name in positive:
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"{name} must be a positive number, got {value!r}")
        value = self.min_contact_force
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 <= value < 1):
            raise InvalidParameterError(f"min_contact_force must be a number from 0 to below 1, got {value!r}")
        for name, low in (("n_force_directions", 4), ("shake_cycles", 2), ("shake_waypoints_per_cycle", 8)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InvalidParameterError(f"{name} must be an integer >= {low}, got {value!r}")
        if self.held_model not in (HELD_IN_HAND, HELD_IN_CELL):
            raise InvalidParameterError(f"held_model must be {HELD_IN_HAND!r} or {HELD_IN_CELL!r}, "
                                        f"got {self.held_model!r}")
        if not isinstance(self.margins, bool):
            raise InvalidParameterError(f"margins must be true or false, got {self.margins!r}")
        if self.lift_height is not None and (isinstance(self.lift_height, bool) or not (
                isinstance(self.lift_height, (int, float)) and MIN_LIFT_HEIGHT <= self.lift_height <= MAX_LIFT_HEIGHT)):
            raise InvalidParameterError(f"lift_height must be None or a number from {MIN_LIFT_HEIGHT} to "
                                        f"{MAX_LIFT_HEIGHT} m, got {self.lift_height!r}")
        if self.lift_hold is not None and (isinstance(self.lift_hold, bool) or not (
                isinstance(self.lift_hold, (int, float)) and 0 <= self.lift_hold <= MAX_LIFT_HOLD)):
            raise InvalidParameterError(f"lift_hold must be None or a number from 0 to {MAX_LIFT_HOLD} s, "
                                        f"got {self.lift_hold!r}")
        for name in ("held_time_step", "friction_held_time_step"):
            if getattr(self, name) > MAX_HELD_TIME_STEP:
                raise InvalidParameterError(f"{name} must be at most {MAX_HELD_TIME_STEP} s, "
                                            f"got {getattr(self, name)!r}")
        nominal = min(self.disturbance_acceleration, self.out_of_plane_acceleration, self.shake_peak) / GRAVITY
        if self.margin_ceiling <= nominal:
            raise InvalidParameterError(f"margin_ceiling must lie above the nominal loads ({nominal:.3g} g), "
                                        f"got {self.margin_ceiling!r}")
        for name in ("sheet_fingertip_friction", "solid_fingertip_friction"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                      or not (math.isfinite(value) and value >= 0)):
                raise InvalidParameterError(f"{name} must be a number >= 0 or None, got {value!r}")

    def durations(self, T_n: float) -> tuple[float, float, float, float]:
        """(settle, ramp, hold, rest) in s for a part of period ``T_n`` (s)."""
        return (max(self.settle_time * T_n, self.min_settle_time), max(self.load_ramp * T_n, self.min_load_ramp),
                max(self.load_hold * T_n, self.min_load_hold), max(self.rest_time * T_n, self.min_rest_time))

    @property
    def shake_peak(self) -> float:
        """m/s^2: the shake's peak palm acceleration, (2 pi f)^2 A."""
        return (2 * math.pi * self.shake_frequency) ** 2 * self.shake_amplitude

    def nominal_levels(self) -> dict:
        """Each margin family's nominal load in its unit (see ``MARGIN_FAMILIES``)."""
        a, a_z = self.disturbance_acceleration / GRAVITY, self.out_of_plane_acceleration / GRAVITY
        return {"in_plane_force": a, "torque": a, "vertical_force": a_z, "tilting_moment": a_z,
                "shake": self.shake_peak / GRAVITY}

    def fingertip_friction(self, kind: str) -> Optional[float]:
        """The fingertip friction the check runs a part of ``kind`` (``"sheet"`` or ``"solid"``) with."""
        return self.sheet_fingertip_friction if kind == "sheet" else self.solid_fingertip_friction

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class PhaseMetrics:
    """One phase with the part held up (a load, or the shake), measured relative to the palm from
    the settled pose: the peak displacement (m, the largest over the contact points and the
    centre of mass), rotation about the palm's normal and tilt of the part's plane (rad), the
    vertical displacement of the centre of mass (m, along the palm's normal), what is left of
    them after the rest, the stiffness along the load at the end of the hold (N/m for a force,
    N m/rad for a torque or a tilt; 0 for the shake or where the part gave way the wrong way),
    each finger's smallest contact force over the phase as a fraction of its settled force."""

    name: str
    kind: str
    direction: float
    magnitude: float
    peak_displacement: float
    peak_rotation: float
    peak_tilt: float
    peak_vertical: float
    residual_displacement: float
    residual_angle: float
    stiffness: float
    min_force_fractions: tuple[float, ...]
    kept_contact: bool
    escaped: bool = False
    slip_displacement: float = 0.0
    slip_angle: float = 0.0

    @property
    def out_of_plane(self) -> bool:
        return self.kind in ("vertical force", "tilt")

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class FullVerdict:
    """The full check of one executed grasp: ``immobilized``, ``mobile`` or ``not executed``,
    why, and what was measured. Lengths m, angles rad, forces N."""

    verdict: str
    reasons: tuple[str, ...]
    fingertip_friction: Optional[float]
    """The fingertips' friction coefficient in the check (None: the model's)."""
    lifted: bool
    lift_height: float
    lift_slip: float
    settle_displacement: float
    settle_forces: tuple[float, ...]
    phases: tuple[PhaseMetrics, ...]
    residual_displacement: Optional[float]
    residual_angle: Optional[float]
    mass: float
    radius_of_gyration: float
    time_unit: float
    """T_n (s), the unit of the phases' durations (see ``FullCheckParams.settle_time``)."""
    force: float
    torque: float
    vertical_force: float
    tilt_moment: float
    shake_peak_acceleration: float
    escaped_during: Optional[str]
    sim_time_s: float
    wall_time_s: float
    grip_basis: str = ""
    """How the grip was planned: ``groove``, ``friction`` (the fingertips' own) or ``nominal
    friction`` (the hardware's: the fingertips' own is too low to plan a grip with)."""
    grip_friction: Optional[float] = None
    """The friction coefficient the grip force was planned with (None: the groove holds)."""
    margins: Optional[dict] = None
    """Per load family (``MARGIN_FAMILIES``): the capacity (None where above the ceiling or not
    measured), its unit, the ceiling, whether the ramp reached it, why it failed, the nominal
    load and each ramp (:mod:`drakegrasp.sim.margins`)."""
    held_model: str = HELD_IN_HAND

    @property
    def held(self) -> bool:
        return self.verdict == IMMOBILIZED

    def _worst(self, key: str, out_of_plane: Optional[bool] = None) -> float:
        values = [getattr(p, key) for p in self.phases if out_of_plane is None or p.out_of_plane == out_of_plane]
        return max(values, default=0.0)

    @property
    def fingers_kept_contact(self) -> bool:
        return bool(self.phases) and all(p.kept_contact for p in self.phases)

    def to_dict(self) -> dict:
        return {"verdict": self.verdict, "reasons": list(self.reasons),
                "fingertip_friction": self.fingertip_friction,
                "lift": {"lifted": self.lifted, "height": self.lift_height, "slip": self.lift_slip},
                "settle": {"displacement": self.settle_displacement, "finger_forces": list(self.settle_forces)},
                "phases": [p.to_dict() for p in self.phases],
                "in_plane": {"peak_displacement": self._worst("peak_displacement", False),
                             "peak_rotation": self._worst("peak_rotation", False)},
                "out_of_plane": {"peak_displacement": self._worst("peak_displacement", True),
                                 "peak_vertical": self._worst("peak_vertical", True),
                                 "peak_tilt": self._worst("peak_tilt", True)},
                "fingers_kept_contact": self.fingers_kept_contact,
                "residual_displacement": self.residual_displacement, "residual_angle": self.residual_angle,
                "escaped_during": self.escaped_during,
                "grip": {"basis": self.grip_basis, "friction": self.grip_friction},
                "margins": self.margins, "held_model": self.held_model,
                "scales": {"mass": self.mass, "radius_of_gyration": self.radius_of_gyration,
                           "time_unit": self.time_unit, "force": self.force,
                           "torque": self.torque, "vertical_force": self.vertical_force,
                           "tilt_moment": self.tilt_moment, "shake_peak_acceleration": self.shake_peak_acceleration},
                "sim_time_s": self.sim_time_s, "wall_time_s": self.wall_time_s}


def judge_full(settle_displacement: float, phases: Sequence[PhaseMetrics], params: FullCheckParams,
               n_expected: int, residual: Optional[tuple[float, float]]) -> tuple[str, tuple[str, ...]]:
    """(verdict, reasons) of a lifted part: immobilized when the settling drift, every one of the
    ``n_expected`` phases and the final ``residual`` (m, rad) keep within ``params``' limits."""
    p = params
    mm = lambda x: f"{x * 1e3:.3g} mm"  # noqa: E731
    reasons = []
    if settle_displacement > p.max_settle_displacement:
        reasons.append(f"settling: the part drifted {mm(settle_displacement)} (> {mm(p.max_settle_displacement)})")
    for m in phases:
        if m.escaped:
            reasons.append(f"{m.name}: the part was lost (moved more than {mm(p.escape_displacement)})")
            continue
        if m.peak_displacement > p.max_displacement:
            reasons.append(f"{m.name}: displacement {mm(m.peak_displacement)} (> {mm(p.max_displacement)})")
        if m.peak_rotation > p.max_rotation:
            reasons.append(f"{m.name}: rotation {m.peak_rotation:.3g} rad (> {p.max_rotation:g})")
        if m.peak_tilt > p.max_tilt:
            reasons.append(f"{m.name}: tilt {m.peak_tilt:.3g} rad (> {p.max_tilt:g})")
        if m.slip_displacement > p.max_release_displacement:
            reasons.append(f"{m.name}: left the part {mm(m.slip_displacement)} further away after the release "
                           f"(> {mm(p.max_release_displacement)})")
        if m.slip_angle > p.max_release_angle:
            reasons.append(f"{m.name}: left the part turned by {m.slip_angle:.3g} rad more after the release "
                           f"(> {p.max_release_angle:g})")
        if not m.kept_contact:
            reasons.append(f"{m.name}: a finger lost contact")
    if residual is not None:
        if residual[0] > p.max_residual_displacement:
            reasons.append(f"at the end the part stayed {mm(residual[0])} away (> {mm(p.max_residual_displacement)})")
        if residual[1] > p.max_residual_angle:
            reasons.append(f"at the end the part stayed turned by {residual[1]:.3g} rad (> {p.max_residual_angle:g})")
    if len(phases) < n_expected and not reasons:
        reasons.append("the loads did not all run")
    return (MOBILE if reasons else IMMOBILIZED), tuple(reasons)


def not_lifted_reason(message: str, record: Optional[dict], grip_basis: str, fingertip_friction: Optional[float],
                      params: FullCheckParams) -> str:
    """Why a part was not lifted, from the lift's record (``ExecutionResult.lift_record``: how the
    part had moved relative to the palm when it had moved a groove's half width, and how hard each
    finger still pressed on it then): it slid down out of fingers that all still pressed on it
    (nothing holds it out of the plane), a finger let go first, or it slid in the plane."""
    mm = lambda x: f"{x * 1e3:.3g} mm"  # noqa: E731
    if record is None:
        return f"not lifted: {message}"
    fractions = record["force_fractions"]
    lost = [i + 1 for i, f in enumerate(fractions) if not f > params.min_contact_force]
    moved = f"{mm(record['down'])} down and {mm(record['in_plane'])} in the plane of the palm"
    if lost:
        return (f"not lifted: finger {', '.join(map(str, lost))} lost contact by the time the part had moved {moved}: "
                f"the grasp let go; {message}")
    least = min(fractions) if fractions else 0.0
    if record["down"] >= record["in_plane"]:
        if grip_basis == "groove":
            holder = "the grooves did not keep the edges"
        elif fingertip_friction == 0:
            holder = "frictionless fingertips and no groove"
        else:
            holder = "the fingertips' friction was too low for the grip"
        return (f"not lifted: the part slid {moved} while every finger still pressed on it (the least at "
                f"{least:.0%} of its force as the lift began): nothing holds it out of the plane ({holder}); {message}")
    return (f"not lifted: the part slid {moved} while every finger still pressed on it: it gave way in the "
            f"plane; {message}")
