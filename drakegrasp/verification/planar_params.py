"""The planar check's parameters (pure data, no Drake): how it loads the part and what counts as held.

:class:`PlanarCheckParams` sizes the planar check (:mod:`drakegrasp.sim.planar_check`) from the
part: lengths are fractions of its radius of gyration r_g and times are in T0 = sqrt(r_g / a), so
that one set of thresholds serves a 20 mm square and a 280 mm sheet alike. The friction
coefficients of the fingertips and of the parts' sides are here too: the checks, the command
line and the suites read them from this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Optional

from drakegrasp.errors import InvalidParameterError

#: Friction coefficient of the fingertips' material in the hand's model files, and of the parts'
#: sides in the catalog's SDF files (the part bodies the planar check builds in memory get it too).
FINGERTIP_FRICTION = 0.3
PART_FRICTION = 0.4
#: Largest fingertip friction coefficient of a check (rubber on metal is about 1).
MAX_FINGERTIP_FRICTION = 2.0
#: Largest ``retry_step_divisor`` (a last try at a 16 times smaller step is 16 times the work).
MAX_RETRY_STEP_DIVISOR = 16
#: Drake's discrete contact approximations that SAP solves.
CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap")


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



__all__ = ["FINGERTIP_FRICTION", "PART_FRICTION", "MAX_FINGERTIP_FRICTION", "MAX_RETRY_STEP_DIVISOR",
           "CONTACT_APPROXIMATIONS", "PlanarCheckParams"]
