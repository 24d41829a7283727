"""Verdicts of the planar check and of the planner on one grasp (pure data, no Drake).

The planar check (:mod:`drakegrasp.sim.planar_check`) holds a part between frictionless
position-servoed fingertips, lets it settle, disturbs it and measures how it moves; the
measurements are the metric types here (:class:`SettleMetrics`, :class:`DisturbanceMetrics`),
and :func:`judge` turns them into a :class:`PlanarVerdict` with the thresholds of
:class:`~drakegrasp.verification.planar_params.PlanarCheckParams`. Lengths are judged against the
part's radius of gyration r_g, the length the disturbances are sized with. A
:class:`VerifiedGrasp` holds a grasp with the planner's verdict and the simulation's; how far they
agree over many grasps is :mod:`drakegrasp.verification.agreement`. Every type has a
``to_dict()``: the JSON of ``drakegrasp verify``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Optional, Sequence

import numpy as np

from drakegrasp.errors import DrakeGraspError
from drakegrasp.verification.planar_params import PlanarCheckParams

IMMOBILIZED = "immobilized"
MOBILE = "mobile"
#: The verdict of a grasp that no try of a check's contact solver could simulate.
NOT_SIMULATED = "not simulated"
#: The planner's verdicts on one grasp.
PLANNER_IMMOBILIZING = "immobilizing"
PLANNER_REJECTED = "rejected"
PLANNER_NOT_A_CANDIDATE = "not a candidate"


class NotSimulated(DrakeGraspError):
    """No contact model or step of a check's tries converged on a grasp: the grasp has no verdict
    (its reason is the message), which is a result of the check, not bad input."""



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



__all__ = ["IMMOBILIZED", "MOBILE", "NOT_SIMULATED", "PLANNER_IMMOBILIZING", "PLANNER_REJECTED",
           "PLANNER_NOT_A_CANDIDATE", "NotSimulated", "GraspGeometry", "LoadScales", "SettleMetrics",
           "DisturbanceMetrics", "PlanarVerdict", "judge", "PlannerVerdict", "VerifiedGrasp"]
