"""The choices of execution planning (method.md section 6), one named field each; and the part's facts.

Every length in metres, every force in newtons, every speed in m/s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from drakegrasp.errors import InvalidParameterError


#: The execution parameters that are switches (true or false); every other one is a number.
SWITCHES = ("probe_together", "localise_by_touch")


@dataclass(frozen=True)
class ExecutionParams:
    """How the six finger positions, the palm placement and the guarded moves are chosen."""

    probe_margin: float = 1.0e-3
    """Clearance (m) of the fingertip's disc from every edge of the material at the Probe point
    (the disc of radius R + probe_margin lies on material)."""
    probe_inset: float = 1.0e-3
    """Extra inset (m) of the first Probe point tried, beyond R + probe_margin from the contact,
    along the inward normal."""
    probe_search_distance: float = 15e-3
    """Farthest (m) from the contact that a Probe point is searched for."""
    safe_clearance: float = 15e-3
    """Height (m) of the fingertip's bottom above the part's top at Probe, Retract and Drop."""
    drop_clearance: float = 3e-3
    """Largest gap (m) between the fingertip and the part's edge at Drop and Approach."""
    drop_gap_min: float = 0.5e-3
    """Least room (m) around the fingertip at Drop: in a hole barely wider than the tip the Drop
    point is where the room is largest."""
    push_sheet: float = 0.8e-3
    """Push (m) past the contact of the Grasp command for a sheet part held by the groove."""
    push_solid_min: float = 0.5e-3
    """Smallest push (m) for a solid part held by friction."""
    grip_safety: float = 3.0
    """Safety factor on the friction grip that holds a solid part's weight: the fingers push so that
    friction could hold this many times the weight. At 2, part3's best grasps held the lift but
    slipped by 0.7 mm under the full check's quarter-g push down and by up to 2.8 mm under its
    tilting moments; at 3, by 0.2 mm at most."""
    min_grip_friction: float = 0.05
    """The least Coulomb coefficient a friction grip is planned with. The grip divides the weight
    by the friction, so a nearly frictionless fingertip (a negative control of the full check)
    would ask for a push of metres; below this coefficient the grip is planned at the
    fingertips' nominal friction (the hardware's, ``PartFacts.nominal_friction``) instead, so the
    control runs with the push of the real grasp and only the friction differs."""
    servo_stiffness: float = 1.0e5
    """Stiffness (N/m) of a finger axis' position servo: force = stiffness x push."""
    solid_grip_height_fraction: float = 0.5
    """A solid part is gripped at this fraction of its height (the middle of the fingertip there)."""
    table_clearance: float = 2e-3
    """Least height (m) of a fingertip's bottom above the table."""
    joint_margin: float = 5e-3
    """Margin (m) kept from the ends of every finger axis' range."""
    palm_clearance: float = 10e-3
    """Gap (m) between the lowest point of the palm and its carriages and the part's top."""
    fingertip_clearance: float = 2e-3
    """Least gap (m) between two fingertips' discs; closer probe points are probed one at a time."""
    yaw_steps: int = 72
    """Palm yaws tried, evenly spread over a turn."""
    probe_start_gap: float = 5e-3
    """Height (m) above the estimated top at which the guarded move starts; the finger gets there
    from the safe height at its free speed."""
    first_probe_start_gap: float = 12e-3
    """Height (m) above the estimated top at which the first guarded moves start, before any
    probe has measured how far the depth image's heights are off. Once one has, a move starts
    ``probe_start_gap`` above the estimate corrected by the median offset the probes found. With
    the camera believed 9.4 mm too low (a 2-sigma height error of the camera suite's high
    level) every estimate lay 9.4 mm under the part's top, and fingers coming down quickly to
    5 mm above it struck the part at up to 420 N."""
    probe_speed: float = 0.01
    """Speed (m/s) of the guarded move down."""
    probe_force: float = 1.0
    """Force (N) of the servo's estimate that ends a guarded move."""
    probe_blanking: float = 0.05
    """Time (s) at the start of a guarded move during which the force estimate is not read: the
    servo's force while the finger speeds up to probe_speed is not a contact."""
    probe_depth: float = 20e-3
    """How far (m) below the estimated top a guarded move goes before it gives up."""
    lift_height: float = 0.08
    """Lift (m) of the palm after the grasp."""
    lift_hold: float = 0.3
    """Hold (s) after the lift before the part's rise is read."""
    probe_together: bool = True
    """Whether the fingers probe at once where none of their moves can bring two fingertips within
    ``fingertip_clearance`` of each other (:mod:`drakegrasp.sim.probing`); else one at a time."""

    localise_by_touch: bool = True
    """Whether the part's pose is measured by touching its outer edge before the grasp, and the
    camera plan's grasp carried by the correction found (:mod:`drakegrasp.execution.touch`)."""
    touch_standoff: float = 6e-3
    """Gap (m) between a touching fingertip, where it is lowered, and the believed edge: three
    standard deviations of a 2 mm error in the camera's pose, so that the fingertip is lowered
    clear of the true part. The touch gives up at twice this travel."""
    touch_edge_margin: float = 4e-3
    """Length (m) of straight edge needed on either side of a touch site, so that a pose error of
    up to this much slides the touch along one line."""
    touch_flatness: float = 0.3e-3
    """Largest spread (m) of the believed outline's points about a straight line over a site's
    edge (``touch_edge_margin`` either side)."""
    touch_count: int = 4
    """Touches made (3 or more): four fix the shift, turn and scale of the camera's outline; with
    three the scale is kept as the camera has it."""
    touch_lowering_speed: float = 0.05
    """Speed (m/s) of a touching finger's guarded move down beside the edge, from
    ``probe_start_gap`` above the edge's probed height: a finger that meets the part there was
    lowered onto it (its touch has failed) and stops at ``probe_force``."""
    touch_speed: float = 0.01
    """Top speed (m/s) of a touching finger's guarded move across, onto the edge (a lighter
    touch goes slower: ``touch_overshoot``)."""
    touch_force: float = 0.3
    """Largest force (N) of the servo's estimate that ends a touch's move across: a light push,
    so that the part resting on the table is not pushed away by the touch. A part lighter than
    ``touch_force / (touch_weight_share g)`` (153 g) is touched at ``touch_weight_share`` of its
    weight."""
    touch_weight_share: float = 0.2
    """Largest share of the part's weight that a touch pushes with: half what a table friction of
    0.4 (the cell's) holds, so that a touch does not push the part away. At 0.3 N, 4.5 g square-2
    slid 6.6 mm and turned 0.08 rad before the servo felt the touch."""
    touch_least_force: float = 2e-3
    """Least touch force (N): a part whose ``touch_weight_share`` of its weight is less (1 g) is
    not touched. The servo's force estimate, with the axes' damping fed forward, stays within
    0.1 mN of nil in a free move across."""
    touch_overshoot: float = 10.0
    """How far (N per m/s of the touch's speed) the force on the edge may pass the touch's
    threshold before the finger stops: a touch goes no faster than its force over this. Measured
    in the cell at its 2 ms step on square-2 (4.5 g) touched at 8.8 mN: at 3 mm/s the touches slid
    it 37 um and turned it 0.47 mrad, at 1.5 mm/s 23 um and 0.13 mrad, at 0.9 mm/s (this value)
    17 um and 0.03 mrad (with SAP's near-rigid threshold at 0.1; at the cell's own, six square-2
    runs under camera error were moved 6 to 9 um). A part of 153 g or more is touched at
    ``touch_speed``."""
    touch_site_spacing: float = 2e-3
    """Spacing (m) of the candidate touch sites along the outer edge."""
    touch_min_singular: float = 0.3
    """Least singular value of the touches' Jacobian (shifts in m, the turn as its arc at the
    outline's radius of gyration) for a direction to be corrected; directions the touches see
    less well (a disc's turn) are left as the camera has them."""

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if name in SWITCHES:
                if not isinstance(value, bool):
                    raise InvalidParameterError(f"execution parameter {name} must be true or false, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value == value \
                    or value in (float("inf"), float("-inf")):
                raise InvalidParameterError(f"execution parameter {name} must be a finite number, got {value!r}")
            if value < 0 or (value == 0 and name in ("servo_stiffness", "probe_speed", "yaw_steps",
                                                      "probe_force", "grip_safety", "min_grip_friction",
                                                      "touch_standoff", "touch_site_spacing",
                                                      "touch_lowering_speed", "touch_speed", "touch_force",
                                                      "touch_least_force", "touch_overshoot")):
                raise InvalidParameterError(f"execution parameter {name} must be positive, got {value!r}")
        if not isinstance(self.touch_count, int) or self.touch_count < 3:
            raise InvalidParameterError(f"execution parameter touch_count must be a whole number of at least 3, "
                                        f"got {self.touch_count!r}")


@dataclass(frozen=True)
class PartFacts:
    """What execution needs to know of the part: its kind, sheet thickness, mass, friction, top height.

    ``kind``: ``"sheet"`` (held by the fingertip's groove) or ``"solid"`` (held by friction);
    ``thickness`` (m) of a sheet; ``mass`` (kg); ``friction`` the Coulomb coefficient at the
    fingertips; ``top`` (m) the highest top surface above the table (an estimate: the probes
    measure the true heights); ``nominal_friction`` the coefficient of the hardware's fingertips
    (None: ``friction`` is the hardware's).
    """

    kind: str
    thickness: float
    mass: float
    friction: float
    top: float
    nominal_friction: Optional[float] = None

    def __post_init__(self):
        if self.kind not in ("sheet", "solid"):
            raise InvalidParameterError(f"part kind must be 'sheet' or 'solid', got {self.kind!r}")


@dataclass(frozen=True)
class Fingertip:
    """The fingertip's geometry (m): radius, length, and for a grooved tip the groove's
    centre height above the tip's bottom and depth (0 for a plain tip)."""

    name: str
    radius: float
    length: float
    groove_center: float = 0.0
    groove_depth: float = 0.0

    def contact_radius(self, part: PartFacts) -> float:
        """Distance (m) from the tip's axis to the part's edge at contact.

        A sheet of thickness t centred in a 90-degree V-groove touches its flanks at the root
        radius plus t/2 (3.05 mm for a 1.5 mm sheet in the 3.3 mm tip with a 1 mm groove),
        not at the tip's radius.
        """
        from drakegrasp.hardware.fingertips import groove_contact_radius

        return groove_contact_radius(self.radius, self.groove_depth, part.kind, part.thickness)
