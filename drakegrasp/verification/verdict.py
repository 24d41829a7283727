"""Verdicts of the planar check and of the planner, and how far they agree (pure data, no Drake).

The planar check (:mod:`drakegrasp.sim.planar_check`) holds a part between frictionless
position-servoed fingertips, lets it settle, disturbs it and measures how it moves; the
measurements are the metric types here (:class:`SettleMetrics`, :class:`DisturbanceMetrics`),
and :func:`judge` turns them into a :class:`PlanarVerdict` with the thresholds of
:class:`PlanarCheckParams`. Lengths are judged against the part's radius of gyration r_g, the
length the disturbances are sized with, so that one set of thresholds serves a 20 mm square
and a 280 mm sheet alike. :class:`Agreement` compares planner and simulation over many grasps.
Every type has a ``to_dict()``: the JSON of ``drakegrasp verify``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Optional, Sequence

import numpy as np

from drakegrasp.errors import DrakeGraspError, InvalidParameterError

IMMOBILIZED = "immobilized"
MOBILE = "mobile"
#: The verdict of a grasp that no try of a check's contact solver could simulate.
NOT_SIMULATED = "not simulated"
#: Friction coefficient of the fingertips' material in the hand's model files, and of the parts'
#: sides in the catalog's SDF files (the part bodies the planar check builds in memory get it too).
FINGERTIP_FRICTION = 0.3
PART_FRICTION = 0.4
#: Largest fingertip friction coefficient of a check (rubber on metal is about 1).
MAX_FINGERTIP_FRICTION = 2.0
#: Largest ``retry_step_divisor`` (a last try at a 16 times smaller step is 16 times the work).
MAX_RETRY_STEP_DIVISOR = 16
#: The planner's verdicts on one grasp.
PLANNER_IMMOBILIZING = "immobilizing"
PLANNER_REJECTED = "rejected"
PLANNER_NOT_A_CANDIDATE = "not a candidate"
#: Drake's discrete contact approximations that SAP solves.
CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap")


class NotSimulated(DrakeGraspError):
    """No contact model or step of a check's tries converged on a grasp: the grasp has no verdict
    (its reason is the message), which is a result of the check, not bad input."""


@dataclass(frozen=True)
class PlanarCheckParams:
    """How the planar check loads the part and what counts as held. T0 = sqrt(r_g / a) is the
    time unit (a the disturbance acceleration): it makes the check of a scaled part the scaled
    check."""

    disturbance_acceleration: float = 10.0
    """a, m/s^2: forces of m a (N, m the part's mass) and torques of m a r_g (N m), about the
    inertial load of a 1 g move of the arm (the force that gives the part a; the torque that
    gives it the angular acceleration a / r_g)."""
    grip_ratio: float = 10.0
    """Mean fingertip preload over the disturbance force m a (dimensionless): the hand squeezes
    with ten times the load it must resist. The finger forces are the frictionless equilibrium
    of the grasp's normals (least squares where they do not balance), scaled to this mean."""
    n_force_directions: int = 8
    """Directions of the in-plane forces, evenly spaced from +x (>= 4)."""
    density: Optional[float] = None
    """kg/m^3, of the part's body (:func:`drakegrasp.sim.planar_check.part_body`). None: the
    catalog's (aluminium 2700 for the examples, each part its own), 2700 for other shapes."""
    part_height: float = 5e-3
    """m: extrusion height of a shape with no 3D body in the catalog (an image's outline)."""
    finger_mass_ratio: float = 1.0
    """Mass of each servoed finger axis over the part's mass (dimensionless)."""
    hydroelastic_modulus: Optional[float] = None
    """Pa, of the compliant fingertips. None: sized so that a fingertip pushing on a flat side of
    the part with the mean preload penetrates ``preload_penetration`` R_f (a fixed modulus would
    let a 600 g part sink millimetres into the tips that hold a 5 g one by micrometres)."""
    preload_penetration: float = 0.06
    """Penetration at the mean preload, as a fraction of R_f (sizes the modulus when None):
    twelve times the sag of the tips' tessellation at the default resolution."""
    contact_approximation: str = "lagged"
    """The discrete contact model SAP solves: ``"lagged"`` (Hunt & Crossley, dissipation from
    ``hunt_crossley_dissipation``; Drake's default), ``"similar"``, or ``"sap"`` (linear
    Kelvin-Voigt, dissipation from ``contact_relaxation_time``). ``"sap"`` damps the grasp's soft
    rotation as if the tips had some friction (a soft grasp's rotation under a torque is half
    the lagged model's and creeps back over several T0), so it is the fallback only."""
    fallback_approximation: Optional[str] = "sap"
    """Contact model a grasp is simulated again with when SAP fails to converge with the first
    (the lagged model does on the sheet parts part1 and part2 at rest under preload); None: no
    second try with another contact model."""
    fingertip_friction: float = 0.0
    """Coulomb friction coefficient (static and dynamic) of the fingertips. 0, the default, is the
    theory's frictionless fingers: a grasp held then is held by geometry. The fingertips' own
    friction (the hand model's 0.3, :data:`FINGERTIP_FRICTION`) gives the "held with friction"
    verdict reported beside it; Drake combines it with the part's :data:`PART_FRICTION` as
    2 mu_a mu_b / (mu_a + mu_b)."""
    retry_step_divisor: int = 4
    """Last try where both contact models fail to converge: the first model again at the time step
    divided by this (measured: the sliding grasp of part1 that diverges at 0.125 T0 with both
    models runs at 0.03 T0 and comes out mobile); 1: no such try. Where that fails too the grasp
    is not simulated (:class:`~drakegrasp.sim.planar_check.NotSimulated`), which is a verdict of
    its own, not an error of the input."""
    contact_relaxation_time: float = 0.1
    """Relaxation time of the ``"sap"`` contact, in T0 (about one time step): the contact's
    damping over its stiffness (Drake's default, 0.1 s, would be 4 T0 for the examples)."""
    near_rigid_threshold: float = 1.0
    """SAP's near-rigid threshold (dimensionless; Drake's default). It softens contacts stiffer
    than the time step resolves, which keeps SAP converging (with 0, tips as stiff as sized, it
    failed on a rejected candidate of plate-holes); the servo's deflection, larger than the
    tips' penetration, keeps the preloads close to their design all the same."""
    hunt_crossley_dissipation: float = 10.0
    """s/m, Hunt & Crossley dissipation of the fingertips' contact (``"lagged"``, ``"similar"``)."""
    fingertip_resolution: float = 0.2
    """Resolution hint of the fingertip cylinders' volume meshes, as a fraction of R_f (about
    2 pi / 0.2 = 31 facets around, whose sag is 0.005 R_f): the hydroelastic contact's cost grows
    with the faces of its contact surfaces, about 25 to 100 per finger here."""
    servo_stiffness: Optional[float] = None
    """N/m, the proportional gain of each finger axis's in-plant PD servo. None: the mean
    preload over ``servo_deflection`` R_f."""
    servo_deflection: float = 0.15
    """Servo deflection at the mean preload, as a fraction of R_f (sizes the gain when None)."""
    servo_damping_ratio: float = 1.0
    """Damping ratio of each finger axis on its servo (dimensionless)."""
    part_damping: float = 4.0
    """Viscous damping of the part's planar joint, in units of mass / T0 (and r_g^2 mass / T0
    for its rotation, both at the centre of mass). The frictionless part has no other loss in
    the grasp's soft direction (a rotation about the normals' meeting point stretches no
    contact); with it the part settles within a few T0, while a free part still drifts about a
    third of r_g under one load (the plain square's sliding grasp: 2.9 mm)."""
    time_step: float = 0.125
    """Discrete time step of the plant, in T0 (3.5 ms for the 20 mm squares, 12 ms for the real
    parts): 8 steps per T0, 276 per check."""
    settle_time: float = 2.5
    """Length of the settling phase without load, in T0 (the preload ramps up over its first third)."""
    load_ramp: float = 0.375
    """Ramp up and ramp down (release) of each disturbance, in T0."""
    load_hold: float = 0.75
    """Time each disturbance is held at full load, in T0."""
    rest_time: float = 1.5
    """Rest after each release, in T0, before what is left of the motion is read
    (``max_release_*``). A soft grasp returns with the time constant of the part's damping over
    its stiffness, up to about 0.4 T0 for a grasp that passes ``max_rotation``: after 0.75 T0,
    grasps of random outlines still stood 0.02 to 0.03 rad off and were judged mobile, after
    1.5 T0 they had returned, and 3 T0 changed no verdict of those tried."""
    final_rest_time: float = 2.0
    """Rest after the last disturbance, in T0, before the residual from the settled pose is judged
    (longer than ``rest_time``: the residual's threshold is tighter)."""
    max_settle_displacement: float = 0.03
    """Largest displacement (fraction of r_g) of the part, at its contacts and its centre of mass,
    from the planned pose at the end of settling: the grasp holds the part where it was planned
    (the examples' immobilizing grasps settle within 0.019 r_g and 0.017 rad)."""
    max_settle_rotation: float = 0.02
    """rad: largest rotation from the planned pose at the end of settling (about a degree, the
    order of the normals' angular error that Ceva's tolerance 0.2 admits)."""
    max_displacement: float = 0.25
    """Largest displacement (fraction of r_g) under a disturbance, from the settled pose (the
    examples' immobilizing grasps: at most 0.17 r_g; a free part drifts further)."""
    max_rotation: float = 0.1
    """rad: largest rotation under a disturbance, from the settled pose (immobilizing grasps of the
    examples: at most 0.06)."""
    max_release_displacement: float = 0.05
    """Displacement (fraction of r_g) from the settled pose left at the end of each disturbance's
    rest: a part that slides freely stays where the load pushed it."""
    max_release_rotation: float = 0.02
    """rad: rotation from the settled pose left at the end of each disturbance's rest."""
    max_residual_displacement: float = 0.01
    """Displacement (fraction of r_g) from the settled pose left after the final rest."""
    max_residual_rotation: float = 0.01
    """rad: rotation from the settled pose left after the final rest."""
    min_contact_force: float = 0.02
    """A finger keeps contact while its contact force stays above this fraction of its preload."""
    require_contact: bool = True
    """Whether a finger losing contact (under a load or at the end of settling) makes the part mobile."""
    escape_displacement: float = 0.5
    """Displacement (fraction of r_g) at which the simulation stops: the part has escaped."""
    escape_rotation: float = 0.5
    """rad: rotation at which the simulation stops: the part has escaped."""

    def __post_init__(self):
        positive = ("disturbance_acceleration", "grip_ratio", "part_height", "finger_mass_ratio",
                    "preload_penetration", "fingertip_resolution", "servo_deflection", "servo_damping_ratio",
                    "time_step", "settle_time", "load_ramp", "load_hold", "rest_time", "final_rest_time",
                    "max_settle_displacement", "max_settle_rotation", "max_displacement", "max_rotation",
                    "max_release_displacement", "max_release_rotation", "max_residual_displacement",
                    "max_residual_rotation", "escape_displacement", "escape_rotation")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"{name} must be a positive number, got {value!r}")
        for name in ("density", "hydroelastic_modulus", "servo_stiffness"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"{name} must be a positive number or None, got {value!r}")
        for name in ("hunt_crossley_dissipation", "contact_relaxation_time", "near_rigid_threshold", "part_damping",
                     "min_contact_force"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InvalidParameterError(f"{name} must be a number >= 0, got {value!r}")
        for name in ("contact_approximation", "fallback_approximation"):
            value = getattr(self, name)
            if value not in CONTACT_APPROXIMATIONS and not (name == "fallback_approximation" and value is None):
                raise InvalidParameterError(f"{name} must be one of {CONTACT_APPROXIMATIONS}, got {value!r}")
        mu = self.fingertip_friction
        if not (isinstance(mu, (int, float)) and math.isfinite(mu) and 0 <= mu <= MAX_FINGERTIP_FRICTION):
            raise InvalidParameterError(f"fingertip_friction must be from 0 to {MAX_FINGERTIP_FRICTION}, got {mu!r}")
        if not isinstance(self.retry_step_divisor, int) or not 1 <= self.retry_step_divisor <= MAX_RETRY_STEP_DIVISOR:
            raise InvalidParameterError(f"retry_step_divisor must be an integer from 1 to {MAX_RETRY_STEP_DIVISOR}, "
                                        f"got {self.retry_step_divisor!r}")
        if not isinstance(self.n_force_directions, int) or self.n_force_directions < 4:
            raise InvalidParameterError(f"n_force_directions must be an integer >= 4, got {self.n_force_directions!r}")
        if self.time_step > min(self.load_ramp, self.settle_time / 3):
            raise InvalidParameterError(f"time_step {self.time_step!r} T0 must not exceed the load ramp "
                                        f"({self.load_ramp!r} T0) or a third of the settling time")

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class GraspGeometry:
    """A grasp as the simulation needs it: per finger its contact c, grasp point g = c + R_f n
    and outward normal n (m, unit; in the model's frame), and the model segment it lies on."""

    contacts: tuple[tuple[float, float], ...]
    grasp_points: tuple[tuple[float, float], ...]
    normals: tuple[tuple[float, float], ...]
    segments: tuple[int, ...] = ()

    @staticmethod
    def of(contacts, grasp_points, normals, segments=()) -> "GraspGeometry":
        as_pairs = lambda a: tuple((float(x), float(y)) for x, y in np.asarray(a, float).reshape(-1, 2))
        return GraspGeometry(as_pairs(contacts), as_pairs(grasp_points), as_pairs(normals),
                             tuple(int(s) for s in segments))

    def to_dict(self) -> dict:
        return {"contacts": [list(c) for c in self.contacts], "grasp_points": [list(g) for g in self.grasp_points],
                "normals": [list(n) for n in self.normals], "segments": list(self.segments)}


@dataclass(frozen=True)
class LoadScales:
    """What the check was sized with: mass (kg), I_zz about the centre of mass (kg m^2), r_g (m),
    disturbance force (N) and torque (N m), time unit T0 and time step (s), the fingers' preloads
    (N), fingertip modulus (Pa) and servo gain (N/m)."""

    mass: float
    inertia_zz: float
    radius_of_gyration: float
    force: float
    torque: float
    time_unit: float
    time_step: float
    preloads: tuple[float, ...]
    modulus: float
    servo_stiffness: float
    equilibrium_residual: float
    """|sum of preload wrenches| / (sum of preloads): 0 where the normals balance exactly."""

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class SettleMetrics:
    """The end of the settling phase: displacement (m, largest at the contacts and the centre of
    mass) and rotation (rad) from the planned pose, each finger's contact force (N)."""

    displacement: float
    rotation: float
    finger_forces: tuple[float, ...]
    fingers_in_contact: bool

    def to_dict(self) -> dict:
        return {"displacement": self.displacement, "rotation": self.rotation,
                "finger_forces": list(self.finger_forces), "fingers_in_contact": self.fingers_in_contact}


@dataclass(frozen=True)
class DisturbanceMetrics:
    """One disturbance: peak displacement (m) and rotation (rad) from the settled pose, what is
    left of them (from the settled pose) after the rest, the stiffness along it (N/m for a force, from the centre of
    mass's displacement along it; N m/rad for a torque) at the end of the hold, the smallest
    contact force of each finger over the load as a fraction of its preload."""

    name: str
    kind: str
    direction: float
    magnitude: float
    peak_displacement: float
    peak_rotation: float
    residual_displacement: float
    residual_rotation: float
    stiffness: float
    min_force_fractions: tuple[float, ...]
    kept_contact: bool
    escaped: bool = False
    """The simulation stopped during this load: the part went past the escape limits."""

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class PlanarVerdict:
    """The planar check of one grasp: ``immobilized`` or ``mobile``, why, and what was measured."""

    verdict: str
    reasons: tuple[str, ...]
    settle: SettleMetrics
    disturbances: tuple[DisturbanceMetrics, ...]
    scales: LoadScales
    residual_displacement: Optional[float]
    """m: largest displacement from the settled pose after the final rest (None if it escaped)."""
    residual_rotation: Optional[float]
    """rad: rotation from the settled pose after the final rest (None if it escaped)."""
    escaped_during: Optional[str]
    """The phase in which the simulation stopped on an escape (``"settling"`` or a load), or None."""
    sim_time_s: float
    wall_time_s: float
    contact_model: str = "lagged"
    """The contact approximation the verdict was simulated with (the fallback's, where the first failed)."""
    cpu_time_s: float = 0.0
    """Processor time of the check (s): the wall time less what other processes took of the machine."""

    @property
    def held(self) -> bool:
        return self.verdict == IMMOBILIZED

    @property
    def fingers_kept_contact(self) -> bool:
        return self.settle.fingers_in_contact and all(d.kept_contact for d in self.disturbances)

    @property
    def translational_stiffness(self) -> Optional[float]:
        """Geometric mean (N/m) of the stiffness under the forces, None unless all are positive."""
        return _geometric_mean([d.stiffness for d in self.disturbances if d.kind == "force"],
                               len([d for d in self.disturbances if d.kind == "force"]))

    @property
    def rotational_stiffness(self) -> Optional[float]:
        """Geometric mean (N m/rad) of the stiffness under the two torques, None unless both are positive."""
        return _geometric_mean([d.stiffness for d in self.disturbances if d.kind == "torque"], 2)

    @property
    def stiffness(self) -> Optional[float]:
        """One number for the grasp's measured stiffness (N/m): the geometric mean over every
        disturbance, a torque's as the linear stiffness at r_g (k_theta / r_g^2)."""
        r2 = self.scales.radius_of_gyration ** 2
        values = [d.stiffness if d.kind == "force" else d.stiffness / r2 for d in self.disturbances]
        return _geometric_mean(values, len(values))

    def to_dict(self) -> dict:
        return {"verdict": self.verdict, "reasons": list(self.reasons), "settle": self.settle.to_dict(),
                "disturbances": [d.to_dict() for d in self.disturbances],
                "fingers_kept_contact": self.fingers_kept_contact, "escaped_during": self.escaped_during,
                "stiffness": self.stiffness, "translational_stiffness": self.translational_stiffness,
                "rotational_stiffness": self.rotational_stiffness,
                "residual_displacement": self.residual_displacement, "residual_rotation": self.residual_rotation,
                "scales": self.scales.to_dict(),
                "contact_model": self.contact_model, "sim_time_s": self.sim_time_s, "wall_time_s": self.wall_time_s,
                "cpu_time_s": self.cpu_time_s}


def _geometric_mean(values: Sequence[float], expected: int) -> Optional[float]:
    if expected == 0 or len(values) != expected or not all(v > 0 and math.isfinite(v) for v in values):
        return None
    return float(math.exp(sum(math.log(v) for v in values) / len(values)))


def judge(settle: SettleMetrics, disturbances: Sequence[DisturbanceMetrics], scales: LoadScales,
          params: PlanarCheckParams, n_expected: Optional[int] = None, escaped_settling: bool = False,
          residual: Optional[tuple[float, float]] = None) -> tuple[str, tuple[str, ...]]:
    """(verdict, reasons) from the measurements: immobilized when every threshold of ``params``
    holds for the settling, for every one of the ``n_expected`` disturbances and for the
    ``residual`` (displacement m, rotation rad) from the settled pose after the final rest."""
    r_g = scales.radius_of_gyration
    reasons = []
    if escaped_settling:
        reasons.append(f"escaped while settling (displacement {settle.displacement * 1e3:.3g} mm, "
                       f"rotation {settle.rotation:.3g} rad)")
    else:
        if settle.displacement > params.max_settle_displacement * r_g:
            limit = params.max_settle_displacement
            reasons.append(f"settling moved the part {settle.displacement * 1e3:.3g} mm "
                           f"(> {limit:g} r_g = {limit * r_g * 1e3:.3g} mm)")
        if settle.rotation > params.max_settle_rotation:
            reasons.append(f"settling turned the part {settle.rotation:.3g} rad (> {params.max_settle_rotation:g})")
        if params.require_contact and not settle.fingers_in_contact:
            reasons.append("a finger had no contact after settling")
    for d in disturbances:
        if d.escaped:
            reasons.append(f"escaped under {d.name}")
            continue
        if d.peak_displacement > params.max_displacement * r_g:
            reasons.append(f"{d.name}: displacement {d.peak_displacement * 1e3:.3g} mm "
                           f"(> {params.max_displacement:g} r_g = {params.max_displacement * r_g * 1e3:.3g} mm)")
        if d.peak_rotation > params.max_rotation:
            reasons.append(f"{d.name}: rotation {d.peak_rotation:.3g} rad (> {params.max_rotation:g})")
        if d.residual_displacement > params.max_release_displacement * r_g:
            reasons.append(f"{d.name}: stayed {d.residual_displacement * 1e3:.3g} mm away after the release "
                           f"(> {params.max_release_displacement:g} r_g)")
        if d.residual_rotation > params.max_release_rotation:
            reasons.append(f"{d.name}: stayed turned by {d.residual_rotation:.3g} rad after the release "
                           f"(> {params.max_release_rotation:g})")
        if params.require_contact and not d.kept_contact:
            reasons.append(f"{d.name}: a finger lost contact")
    if residual is not None:
        if residual[0] > params.max_residual_displacement * r_g:
            reasons.append(f"after the last release the part stayed {residual[0] * 1e3:.3g} mm away "
                           f"(> {params.max_residual_displacement:g} r_g)")
        if residual[1] > params.max_residual_rotation:
            reasons.append(f"after the last release the part stayed turned by {residual[1]:.3g} rad "
                           f"(> {params.max_residual_rotation:g})")
    if n_expected is not None and len(disturbances) < n_expected and not reasons:
        reasons.append("the disturbances did not all run")
    return (MOBILE if reasons else IMMOBILIZED), tuple(reasons)


@dataclass(frozen=True)
class PlannerVerdict:
    """What the planner says of one grasp: ``immobilizing`` (with its type), ``rejected`` (by
    ``failed_step``) or ``not a candidate`` (``reason`` says why), with its metrics."""

    verdict: str
    failed_step: Optional[str] = None
    type: Optional[str] = None
    reason: str = ""
    lambda_mean: Optional[float] = None
    area: Optional[float] = None
    ceva_residual: Optional[float] = None
    quality: Optional[float] = None
    contact_offsets: tuple[float, ...] = ()
    """Distance (m) from each given contact to the edge point it was carried to (``--contacts``)."""

    @property
    def immobilizing(self) -> bool:
        return self.verdict == PLANNER_IMMOBILIZING

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("verdict", "failed_step", "type", "reason", "lambda_mean", "area",
                                            "ceva_residual", "quality")}
        out["contact_offsets"] = list(self.contact_offsets)
        return out


@dataclass(frozen=True)
class VerifiedGrasp:
    """One grasp, the planner's verdict on it and the simulation's."""

    label: str
    grasp: GraspGeometry
    planner: PlannerVerdict
    simulation: Optional[PlanarVerdict]
    #: The same check with the fingertips' friction (None where it was not run).
    with_friction: Optional[PlanarVerdict] = None

    @property
    def held_by(self) -> Optional[str]:
        """"geometry" (held frictionless), "friction" (held only with the fingertips' friction),
        "nothing", or None where the frictionless check was not run."""
        if self.simulation is None:
            return None
        if self.simulation.held:
            return "geometry"
        if self.with_friction is not None and self.with_friction.held:
            return "friction"
        return "nothing" if self.with_friction is not None else None

    @property
    def agrees(self) -> Optional[bool]:
        """Planner immobilizing and part held, or planner not immobilizing and part mobile."""
        return None if self.simulation is None else self.planner.immobilizing == self.simulation.held

    def to_dict(self) -> dict:
        return {"label": self.label, "grasp": self.grasp.to_dict(), "planner": self.planner.to_dict(),
                "simulation": None if self.simulation is None else self.simulation.to_dict(),
                "with_friction": None if self.with_friction is None else self.with_friction.to_dict(),
                "held_by": self.held_by, "agrees": self.agrees}


@dataclass(frozen=True)
class Agreement:
    """Planner against simulation over a sample: the 2 x 2 counts, the disagreements (each with
    a reason read from its metrics), and Spearman's rank correlation between lambda_mean and
    the measured stiffness over the immobilizing grasps that were held."""

    immobilizing_held: int
    immobilizing_escaped: int
    rejected_held: int
    rejected_escaped: int
    disagreements: tuple[dict, ...] = ()
    stiffness_rank_correlation: Optional[float] = None
    stiffness_rank_p_value: Optional[float] = None
    n_correlated: int = 0

    @property
    def total(self) -> int:
        return self.immobilizing_held + self.immobilizing_escaped + self.rejected_held + self.rejected_escaped

    @property
    def rate(self) -> Optional[float]:
        """Fraction of grasps on which planner and simulation agree (None for an empty sample)."""
        return None if self.total == 0 else (self.immobilizing_held + self.rejected_escaped) / self.total

    def confusion_matrix(self) -> np.ndarray:
        """Rows: planner immobilizing, planner not; columns: held, escaped."""
        return np.array([[self.immobilizing_held, self.immobilizing_escaped],
                         [self.rejected_held, self.rejected_escaped]], dtype=int)

    @staticmethod
    def of(verified: Sequence[VerifiedGrasp], params: Optional[PlanarCheckParams] = None,
           ceva_tolerance: Optional[float] = None) -> "Agreement":
        counts = {"immobilizing_held": 0, "immobilizing_escaped": 0, "rejected_held": 0, "rejected_escaped": 0}
        disagreements, lam, stiff = [], [], []
        for v in verified:
            if v.simulation is None:
                continue
            key = ("immobilizing" if v.planner.immobilizing else "rejected") + \
                  ("_held" if v.simulation.held else "_escaped")
            counts[key] += 1
            if not v.agrees:
                disagreements.append({"label": v.label, "planner": v.planner.to_dict(),
                                      "simulation": _summary(v.simulation),
                                      "reason": explain(v, params, ceva_tolerance)})
            if v.planner.immobilizing and v.simulation.held and v.simulation.stiffness is not None \
                    and v.planner.lambda_mean is not None:
                lam.append(v.planner.lambda_mean)
                stiff.append(v.simulation.stiffness)
        rho = p = None
        if len(lam) >= 3 and len(set(lam)) > 1 and len(set(stiff)) > 1:
            from scipy.stats import spearmanr

            result = spearmanr(lam, stiff)
            rho, p = float(result.statistic), float(result.pvalue)
        return Agreement(**counts, disagreements=tuple(disagreements), stiffness_rank_correlation=rho,
                         stiffness_rank_p_value=p, n_correlated=len(lam))

    def to_dict(self) -> dict:
        return {"immobilizing_held": self.immobilizing_held, "immobilizing_escaped": self.immobilizing_escaped,
                "rejected_held": self.rejected_held, "rejected_escaped": self.rejected_escaped,
                "rate": self.rate, "n": self.total, "confusion_matrix": self.confusion_matrix().tolist(),
                "disagreements": list(self.disagreements),
                "stiffness_rank_correlation": self.stiffness_rank_correlation,
                "stiffness_rank_p_value": self.stiffness_rank_p_value, "n_correlated": self.n_correlated}


def _summary(v: PlanarVerdict) -> dict:
    """The metrics a reader of a disagreement needs first."""
    worst_d = max(v.disturbances, key=lambda d: d.peak_displacement, default=None)
    worst_r = max(v.disturbances, key=lambda d: d.peak_rotation, default=None)
    return {"verdict": v.verdict, "reasons": list(v.reasons), "settle": v.settle.to_dict(),
            "largest_displacement": None if worst_d is None else [worst_d.name, worst_d.peak_displacement],
            "largest_rotation": None if worst_r is None else [worst_r.name, worst_r.peak_rotation],
            "fingers_kept_contact": v.fingers_kept_contact, "stiffness": v.stiffness,
            "radius_of_gyration": v.scales.radius_of_gyration, "equilibrium_residual": v.scales.equilibrium_residual}


def normals_miss_distance(grasp: GraspGeometry) -> Optional[float]:
    """How far (m) the lines of action of three fingers' normals are from meeting in one point:
    the largest distance from where two of them cross to the third (inf if two are parallel;
    None unless there are three fingers). Ceva's relative residual measures the same defect,
    but badly conditioned where a side of the grasp runs nearly along a normal."""
    if len(grasp.contacts) != 3:
        return None
    c, n = np.asarray(grasp.contacts, float), np.asarray(grasp.normals, float)
    worst = 0.0
    for a, b, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        A = np.column_stack([n[a], -n[b]])
        if abs(np.linalg.det(A)) < 1e-12:
            return math.inf
        s = np.linalg.solve(A, c[b] - c[a])
        d = c[a] + s[0] * n[a] - c[k]
        worst = max(worst, abs(d[0] * n[k][1] - d[1] * n[k][0]))
    return float(worst)


def explain(v: VerifiedGrasp, params: Optional[PlanarCheckParams] = None,
            ceva_tolerance: Optional[float] = None) -> str:
    """A first reading of why planner and simulation disagree on ``v``, from its metrics."""
    s, pv = v.simulation, v.planner
    params = params or PlanarCheckParams()
    notes = []
    tau = ceva_tolerance
    if pv.ceva_residual is not None and tau is not None and abs(pv.ceva_residual - tau) < 0.25 * tau:
        notes.append(f"Ceva residual {pv.ceva_residual:.3f} is near the tolerance {tau:g}")
    if pv.immobilizing and not s.held:
        margins = []
        r_g = s.scales.radius_of_gyration
        for d in s.disturbances:
            if d.peak_rotation > params.max_rotation:
                margins.append(d.peak_rotation / params.max_rotation)
            if d.peak_displacement > params.max_displacement * r_g:
                margins.append(d.peak_displacement / (params.max_displacement * r_g))
        stuck = [d for d in s.disturbances if d.residual_displacement > params.max_release_displacement * r_g]
        lost = [d for d in s.disturbances if not d.kept_contact]
        if stuck:
            d = stuck[0]
            notes.append(f"{d.name} pushed the part into another pose ({d.residual_displacement * 1e3:.3g} mm, "
                         f"{d.residual_rotation:.3g} rad away after the release): second-order immobility is "
                         f"local, and this grasp's well is shallower than the load")
        elif lost:
            share = min(s.scales.preloads) / (sum(s.scales.preloads) / len(s.scales.preloads))
            notes.append(f"a finger lifted off under {lost[0].name}: the normals balance with one finger "
                         f"carrying {share:.0%} of the mean preload, which a 1 g load in the wrong direction "
                         f"undoes (the planner ranks geometry, not the force distribution)")
        elif margins and max(margins) < 2.0:
            notes.append(f"within {max(margins):.2f} times a threshold: a soft second-order grasp, not an escape")
        elif any(d.escaped for d in s.disturbances):
            notes.append("the part escaped: the planner's verdict does not hold in contact")
        if s.scales.equilibrium_residual > 0.05:
            notes.append(f"the normals balance only to {s.scales.equilibrium_residual:.2f} (settling must turn "
                         f"the part to where they meet)")
        notes.append("simulation: " + "; ".join(s.reasons[:3]))
    elif not pv.immobilizing and s.held:
        if pv.failed_step in ("step1", "step2"):
            notes.append(f"{pv.failed_step} found a motion within dg that keeps the sides' lengths, but the "
                         f"contact model resists it (a second-order tie the discrete test decides by rounding)")
        elif pv.failed_step == "step3":
            notes.append("step 3 (false local minimum) is a finite-motion test; the disturbances are small")
        elif pv.failed_step == "step4":
            miss = normals_miss_distance(v.grasp)
            where = "" if miss is None else f" (its normals miss meeting by {miss * 1e3:.2f} mm)"
            notes.append(f"step 4 rejected it{where}, yet settling found an equilibrium "
                         f"{s.settle.displacement * 1e3:.2f} mm and {s.settle.rotation:.3f} rad from the planned "
                         f"pose, within the settling thresholds: a near-tie of Ceva's tolerance")
        elif pv.verdict == PLANNER_NOT_A_CANDIDATE:
            notes.append(f"the planner never tries it ({pv.reason})")
        if pv.failed_step != "step4":
            notes.append(f"simulation held it: settle {s.settle.displacement * 1e3:.3g} mm, "
                         f"{s.settle.rotation:.3g} rad")
    return "; ".join(notes)


__all__ = ["IMMOBILIZED", "MOBILE", "PLANNER_IMMOBILIZING", "PLANNER_REJECTED", "PLANNER_NOT_A_CANDIDATE",
           "PlanarCheckParams", "GraspGeometry", "LoadScales", "SettleMetrics", "DisturbanceMetrics",
           "PlanarVerdict", "judge", "PlannerVerdict", "VerifiedGrasp", "Agreement", "explain",
           "normals_miss_distance"]
