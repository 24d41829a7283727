"""Parameters of the vision and planning stages (frozen dataclasses, SI units).

Every "choice:" of docs/method.md is one field here, with its default.
``load_params(path)`` reads either dataclass from a YAML mapping of field names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Optional, Type, TypeVar

from drakegrasp.errors import InvalidParameterError

#: Segment selection modes (method.md section 3).
SEGMENT_MODES = ("concave-first", "all")
#: Equilibrium tests of step 4 (method.md section 4): "settled" (the default: the part settles into a
#: stable equilibrium within tolerance, :mod:`drakegrasp.planning.settling`), "ceva" (the paper's
#: relative residual at the planned pose), "friction" (Coulomb cones) or "none".
EQUILIBRIUM_TESTS = ("settled", "ceva", "friction", "none")
#: Planner implementations, all with the same results: "fast" runs the compiled kernel where it
#: was built (drakegrasp.planning.kernel), "fast-numpy" the same algorithm in numpy only.
PLANNER_NAMES = ("fast", "fast-numpy", "vectorized", "reference")
#: Rules that place the edge points on an analytic side or arc (method.md 1; both put
#: n = floor(L / s) - 1 points, spacing s, on a primitive of length L): "paper" lays them from the
#: primitive's first end (s, 2 s, ..., n s, the paper's rule and the default); "centred" lays them
#: symmetrically about its middle, so that they do not depend on which end it starts from, and a
#: full circle's symmetrically about its lowest point (angle -pi/2 in the part frame), so that they
#: do not depend on where it starts.
SAMPLING_RULES = ("paper", "centred")

# --- bounds on the work one planning run may ask for, and on its lengths ------------------------

#: Default limit on the potential grasps (candidates) a run may imply, counted before planning as
#: the planner counts them (the product of the segments' point counts, summed over the segment
#: combinations). At the limit the fast planner with three fingers takes a second or two (bench-1m
#: at s = 0.15 mm: 2.3e8 in about 1.3 s); the vectorized planner (other finger counts) and the
#: reference planner take 100 to 1000 times longer per candidate. ``--max-candidates N`` raises it.
MAX_CANDIDATES = 200_000_000
#: Default limit on the edge points a run may imply (before vision: the image's border length in
#: metres over the spacing; for a shape: its sides' point counts). ``--max-edge-points N``.
MAX_EDGE_POINTS = 100_000
#: Candidates one segment combination is counted as, at least, against MAX_CANDIDATES: each costs
#: some bookkeeping (a Python tuple, a row of tables) however few points its segments hold.
COMBINATION_WEIGHT = 20
#: Shortest and longest length (m) a length setting may take (spacing, dg, R_f, pixel size,
#: camera height): beyond them the arithmetic of the stages loses every digit or overflows.
MIN_LENGTH = 1e-9
MAX_LENGTH = 1e3
#: Range of an example's scale factor (dimensionless).
MIN_SCALE = 1e-6
MAX_SCALE = 1e6
#: Largest friction coefficient mu of the friction equilibrium test (dimensionless).
MAX_FRICTION_COEFFICIENT = 100.0
#: Most fingers a grasp may have (the enumeration allocates per finger; the hand has three).
MAX_FINGERS = 100
#: Most perturbed copies per grasp, grasps evaluated and seed of the robust choice.
MAX_ROBUST_COUNT = 1_000_000
#: Largest finger gap (in R_f) and segment end margin (in dg) of the feasibility steps.
MAX_FEASIBILITY_RATIO = 1e3
#: Largest focal length and principal point offset of image intrinsics (pixels, absolute value).
MAX_INTRINSICS_PX = 1e7


@dataclass(frozen=True)
class VisionParams:
    """How an image becomes an edge model (method.md section 1)."""

    spacing: float = 1e-3
    """Edge point spacing s, metres (paper: 1 mm in the numerical examples, 0.8 mm on real parts)."""
    threshold_level: Optional[float] = None
    """Grey level in [0, 255] separating part from table; None = Otsu's threshold."""
    depth_threshold: float = 0.5e-3
    """Depth input: a pixel is part when nearer than the table by more than this, metres."""
    morphology_radius_px: int = 1
    """Radius (pixels) of the opening then closing that removes speckle; 0 = none."""
    min_region_area_px: int = 25
    """Parts and holes smaller than this many pixels are ignored as specks."""
    subpixel_edges: bool = True
    """Trace edges at half coverage of the grey levels (a pixel at an edge is part grey and
    part table), not at the binary mask's pixel steps."""
    image_smoothing_px: float = 0.7
    """Gaussian sigma (pixels) applied to the binary mask before sub-pixel edge tracing."""
    contour_smoothing_px: float = 1.0
    """Gaussian sigma along the traced edge before resampling, pixels (the tracer's noise scale)."""
    tangent_window: Optional[int] = None
    """Integer window delta of the tangent estimate theta_j (method.md 1.4). None = 1 plus the
    pixel footprint in units of s, rounded (1 when pixels are much finer than s): the window
    must span a few pixels, or pixel noise dominates the curvature."""
    concave_curvature_threshold: Optional[float] = None
    """epsilon, 1/m: concave where kappa > epsilon. None = 0.02 / s (radius below 50 s)."""
    concave_exit_curvature_threshold: Optional[float] = None
    """epsilon_exit, 1/m (hysteresis of the concave test): a concave run continues while
    kappa > epsilon_exit, once some point of it exceeds epsilon. None = epsilon / 2. Pixel noise
    on a bay whose curvature is near epsilon would otherwise cut it into several concave runs;
    straight sides, whose noise stays well below epsilon / 2, are unaffected."""
    min_concave_run: Optional[float] = None
    """Shortest concave run, metres of edge (n points cover n s); shorter runs are non-concave.
    None = 2 (delta + 1) s, the length over which the curvature estimate spreads a corner: a
    run no longer than that is a kink of the border (a concave corner, or the step where two
    height levels of a part meet in a camera image), with no defined normal for a finger."""
    corner_curvature_threshold: Optional[float] = None
    """kappa_corner, 1/m: non-concave runs split where kappa < -kappa_corner. None = 0.15 / s."""
    corner_margin_points: Optional[int] = None
    """Points on either side of a corner also dropped (their tangent window straddles the
    corner). None = tangent window - 1: with a window of 1 the flagged corner points already
    cover every point whose tangent straddles the corner."""
    curvature_smoothing_points: float = 0.0
    """Gaussian sigma (points) of the curvature used to tell concave from non-concave; keeps
    pixel noise from splitting a shallow bay (0 = off). Corners are found on the unsmoothed
    curvature."""
    min_segment_points: int = 2
    """Runs with fewer points are dropped."""
    corner_anchored: bool = True
    """Cut each traced edge at its convex corners (runs of kappa < -kappa_corner, placed where
    their convex turning reaches half its total) and resample every piece from its first
    corner as an analytic side is (s, 2s, ..., n s, n = floor(L / s) - 1), with tangent windows
    that stop short of the corners. False: one uniform closed resampling per edge, which
    loses the corner points and their margins on either side."""
    corner_clearance_px: float = 4.0
    """Pixels either side of a corner that no tangent chord reaches into: the traced edge is
    rounded there by the grey levels' anti-aliasing and the mask and contour smoothing (about
    three times their combined sigma; a rendered square's side tangents next to its corners
    are off by 0.07 degrees at 2.5 pixels, exact at 4)."""
    closed_count_like_outline: bool = True
    """An edge without corners (a hole, a disc) gets floor(P / s) - 1 points, spaced evenly
    all round: as many as the analytic rule puts on a circle of perimeter P (one arc, its
    start vertex excluded), so that holes weigh in n_potential as in the outline. False:
    round(P / s) points, spacing s."""
    piece_length_tolerance_px: float = 0.25
    """A piece between two corners counts this many pixels longer, vertex to vertex, when its
    points are counted: a side k s long, which the analytic rule gives k - 1 points, must not
    lose its last one to the pixel noise of its vertices."""

    def epsilon(self) -> float:
        return self.concave_curvature_threshold if self.concave_curvature_threshold is not None else 0.02 / self.spacing

    def concave_exit_epsilon(self) -> float:
        if self.concave_exit_curvature_threshold is not None:
            return self.concave_exit_curvature_threshold
        return 0.5 * self.epsilon()

    def min_concave_run_length(self, window: int) -> float:
        """The shortest concave run (m) for a tangent window of ``window`` points."""
        return 2 * (window + 1) * self.spacing if self.min_concave_run is None else self.min_concave_run

    def kappa_corner(self) -> float:
        return self.corner_curvature_threshold if self.corner_curvature_threshold is not None else 0.15 / self.spacing

    def window(self, pixel_size: float) -> int:
        """The tangent window delta for images of ``pixel_size`` metres per pixel."""
        if self.tangent_window is not None:
            return int(self.tangent_window)
        return 1 + int(round(pixel_size / self.spacing))

    def corner_margin(self, window: int) -> int:
        return window - 1 if self.corner_margin_points is None else int(self.corner_margin_points)

    def __post_init__(self):
        _positive(self, "spacing", "depth_threshold")
        for name in ("contour_smoothing_px", "image_smoothing_px", "corner_clearance_px",
                     "piece_length_tolerance_px"):
            if not getattr(self, name) >= 0:
                raise InvalidParameterError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.threshold_level is not None and not 0 <= self.threshold_level <= 255:
            raise InvalidParameterError(f"threshold_level must be in [0, 255], got {self.threshold_level!r}")
        if not 0 <= self.concave_exit_epsilon() <= self.epsilon():
            raise InvalidParameterError(
                f"concave_exit_curvature_threshold must be in [0, epsilon = {self.epsilon()!r}] 1/m, "
                f"got {self.concave_exit_curvature_threshold!r}")
        if self.min_concave_run is not None and not self.min_concave_run >= 0:
            raise InvalidParameterError(f"min_concave_run must be >= 0, got {self.min_concave_run!r}")
        for name in ("tangent_window", "min_segment_points"):
            value = getattr(self, name)
            if value is not None and int(value) < 1:
                raise InvalidParameterError(f"{name} must be >= 1, got {value!r}")


@dataclass(frozen=True)
class PlannerParams:
    """How grasps are enumerated, tested and ranked (method.md sections 2-5)."""

    finger_radius: float = 1.5e-3
    """R_f, fingertip radius, metres."""
    path_displacement: float = 1e-3
    """dg, displacement of a grasp point along its path in the LMG tests, metres."""
    n_fingers: int = 3
    """n_f >= 3."""
    weights: tuple[float, float] = (0.5, 0.5)
    """(w_1, w_2) of Q_g for lambda_mean and grasp polygon area; >= 0, summing to 1."""
    segment_mode: str = "concave-first"
    """'concave-first' (paper, default) or 'all' (every n_f distinct segments)."""
    clearance_tolerance: float = 0.1
    """A finger fits when its clearance to the material is >= -tol; tol = this times s.
    Relative to s because a polygonized edge lies inside the true one."""
    false_minimum_offset: Optional[float] = None
    """Step 3 test-point offset, metres. None = 2 pixels for image input, 2 s for analytic."""
    equilibrium_test: str = "settled"
    """Step 4: 'settled' (three fingers, frictionless; the default, an extension): the pushes
    positively span the plane and the squeezed part settles, by the quasi-static model of
    :mod:`drakegrasp.planning.settling`, into a stable equilibrium within ``settle_displacement``
    and ``settle_rotation`` with every finger still pushing; 'ceva' (three fingers, frictionless,
    the paper's): concurrent normals within ``ceva_tolerance`` at the planned pose that positively
    span; 'friction' (any number of fingers: pushing forces inside Coulomb cones of coefficient
    ``friction_coefficient`` with zero net force and moment), or 'none'. Over 383 grasps of 47
    random outlines checked in the planar contact simulation, Ceva's relative residual told held
    from mobile badly both ways (grasps with residuals of 0.4 to 1.5 held after settling 0.1 to
    0.8 mm; one of 0.12 settled 3.6 mm before it escaped), the settled model in 97 % of them.
    On 48 other random outlines, never used to tune it, the planner's verdicts with this test
    (and the steps after it) agreed with the check on 97.7 % of 348 sampled grasps."""
    friction_coefficient: float = 0.3
    """mu of the 'friction' equilibrium test (> 0; use 'ceva' for frictionless fingers)."""
    min_push_fraction: float = 0.05
    """'friction' test: every finger must push with at least this fraction of the mean force
    (so that no finger may be idle)."""
    ceva_tolerance: float = 0.2
    """tau: accepted relative residual of the trigonometric Ceva condition (step 4 'ceva')."""
    finger_compliance: float = 0.21
    """Step 4 'settled' and the stiffness step: how far a fingertip yields under the mean squeeze,
    as a fraction of R_f (the hand's servo and tip compliance together; the planar check's
    fingertips yield 0.15 R_f in the servo and 0.06 R_f in the tip). Each finger is a spring of
    that compliance in the quasi-static model."""
    settle_displacement: float = 0.03
    """Step 4 'settled': largest displacement of the contacts and the centre of mass while the
    squeezed part settles into equilibrium, as a fraction of the part's radius of gyration r_g
    (what the planar check accepts as holding the part where it was planned)."""
    settle_rotation: float = 0.02
    """Step 4 'settled': largest rotation while the part settles, rad."""
    min_force_share: float = 0.1
    """Step 4 'settled': every finger still pushes with at least this share of the mean squeeze
    once the part has settled (a finger that carries almost nothing lets go under a small load)."""
    disturbance_ratio: float = 0.1
    """Stiffness step (an extension; 0 = off): the disturbance the settled grasp must hold, as a
    fraction of the mean squeeze: a force of that size in any direction, and a torque of that
    times r_g (the planar check squeezes with ten times its loads)."""
    disturbance_displacement: float = 0.25
    """Stiffness step: largest displacement of the contacts and the centre of mass under the
    disturbance, as a fraction of r_g. Rejects very soft grasps (a hole's inside-out grasp whose
    stiffness comes from second-order curvature alone)."""
    disturbance_rotation: float = 0.1
    """Stiffness step: largest rotation under the disturbance, rad."""
    disturbance_force_share: float = 0.02
    """Stiffness step: under the disturbance every finger keeps at least this fraction of its
    settled force (it does not lift off)."""
    ceva_margin: float = 0.0
    """Ranking only (an extension; 0 = the paper): the optimum is chosen among the immobilizing
    grasps whose Ceva residual is at most tau - ceva_margin, when there are any. The Q_g
    optimum tends to lie at the edge of the immobilizing set, and tangents measured in an image
    move the residual by a few hundredths: through the palm camera, a margin of 0.05 makes the
    chosen grasp immobilizing on the true outline for part3 (Q_g 0.999 of the outline's
    best), where without it the choice fails Ceva's test there; where the residual is
    ill-conditioned ``ceva_tangent_error`` serves better. Grasps within the margin still
    count as immobilizing."""
    ceva_tangent_error: float = 0.0
    """Ranking only (an extension; 0 = the paper), rad: the optimum is chosen among the
    immobilizing grasps whose Ceva residual stays within tau when every finger's tangent is
    turned by this angle either way (all eight combinations), when there are any. Tangents
    measured in an image err by a few tenths of a degree (0.1 to 0.7 degrees through the
    palm camera on part2), and where the relative residual is ill-conditioned (a side of the
    grasp nearly along a finger's normal) that moves it past tau: part2's optimum through the
    camera, residual 0.16, has 1.7 on the true outline; with 0.5 degrees the choice holds
    there. Grasps outside it still count as immobilizing."""
    length_change_tolerance: float = 1e-3
    """A side counts as stretched (or shrunk) when its length changes by more than this
    fraction of dg. It keeps changes that are zero on the true shape (two fingers opposite
    on parallel sides, moved together) from being decided by rounding, or by the tangent
    error of an image edge: 1e-3 dg is the first-order change of a 0.06 degree tangent error,
    while the second-order stretches that immobilize are about dg^2 / 2L (16e-3 dg on a side
    L = 30 dg long). The numerical examples give the same result from 1e-9 to 1e-2; through
    the palm camera, 1e-9 let square-1's degenerate parallel-side grasp pass."""
    quality_tie_tolerance: float = 1e-9
    """Grasps whose Q_g is within this of the maximum tie; the first in enumeration order wins."""
    inside_out: bool = True
    """Also try grasps with every contact on a hole edge as inside-out."""
    finger_gap: float = 0.3
    """Feasibility (an extension; 0 = off), as a fraction of R_f: the finger discs of every two
    fingers of a grasp stay at least this far apart, grasp point to grasp point at least
    (2 + finger_gap) R_f. Discs that overlap or touch cannot be placed by any hand, and two
    tips that close collide as they approach along their normals (0.3 R_f is 1 mm for the
    3.3 mm grooved tip). Checked after step 4, and counted as ``rejected["finger_gap"]``."""
    segment_end_margin: float = 1.0
    """Feasibility (an extension; 0 = off), in units of dg: every contact lies at least this far
    along its segment from the segment's ends (an analytic side's or arc's vertices; an image
    segment's first and last points, plus half the spacing). The second-order test moves each
    grasp point by dg along its path: a contact closer than that to its segment's end is moved
    past it by the test itself, where the segment's model no longer holds. In the planar contact
    check of 47 random outlines (3.3 mm tip, s 0.8 mm, dg 1.6 mm), 11 of 27 immobilizing grasps
    with a contact 0.8 mm from a corner escaped, 1 of 22 at 1.6 mm, 2 of 21 at 2.4 mm. Checked
    after step 4, and counted as ``rejected["segment_end"]``."""
    segment_end_slide: float = 1.0
    """Feasibility (an extension; 0 = off): with the settled step 4, the margin to a segment's ends
    grows by this multiple of the slide the model predicts under its disturbance (the largest
    displacement of the contacts and the centre of mass, ``disturbance_displacement``'s measure,
    in metres), so that a contact stays on its segment while the part is loaded. Measured on 33
    random outlines with straight sides only: all 8 sampled immobilizing grasps that escaped had a
    contact within margin + slide of a corner (they turned 0.12 to 0.22 rad, where the model
    predicted 0.02 to 0.03: the contact ran off its side), against 26 of the 97 that held."""
    lowering_clearance: float = 3e-3
    """Robust choice (m): a finger is lowered beside its contact, on its normal through g, at the
    offset up to this with the most room (the cell's Drop point, ``ExecutionParams.drop_clearance``);
    a perturbed copy whose grasp, shifted as a whole by the position error, would lower a fingertip
    onto the part fails (a fingertip in a hole barely wider than itself: part1's holes)."""
    robust_samples: int = 64
    """The robust choice (an extension; 0 = off, the paper's optimum by Q_g alone): perturbed copies
    of a grasp whose share accepted by the planner's own tests is its robustness
    (:mod:`drakegrasp.planning.robustness`)."""
    robustness_threshold: float = 0.9
    """The robust choice: the optimum is the best grasp by Q_g whose robustness is at least this."""
    robust_candidates: int = 256
    """The robust choice: immobilizing grasps evaluated, best Q_g first, at most (bounds the work);
    when none of them reaches the threshold the most robust of them is chosen, and the result says so."""
    contact_position_error: Optional[float] = None
    """The robust choice's error model: standard deviation (m) of each contact's slide along its
    edge. None: one pixel footprint for an image, 0.1 mm (a drawing tolerance) for analytic input."""
    contact_normal_error: Optional[float] = None
    """The robust choice's error model: standard deviation (rad) of each contact's normal direction.
    None: 0.5 degrees for an image (the palm camera's tangent errors), 0.25 degrees for analytic input."""
    robust_seed: int = 0
    """Seed of the robust choice's draws (with each grasp's enumeration key)."""
    sampling: str = "paper"
    """Edge point rule of analytic sides and arcs (``SAMPLING_RULES``): "paper" (the default,
    from each primitive's first end) or "centred" (about each primitive's middle: independent of
    a loop's direction and of where it starts). The edge model is built with it
    (:func:`drakegrasp.geometry.edges.edge_model_from_shape`); recorded here so a result says
    which rule its points followed. Images follow the vision stage's own rule."""

    def __post_init__(self):
        _positive(self, "finger_radius", "path_displacement", "clearance_tolerance", "ceva_tolerance", "lowering_clearance",
                  "friction_coefficient")
        if not (isinstance(self.ceva_margin, (int, float)) and 0 <= self.ceva_margin < self.ceva_tolerance):
            raise InvalidParameterError(
                f"ceva_margin must be in [0, ceva_tolerance = {self.ceva_tolerance!r}), got {self.ceva_margin!r}")
        if not (isinstance(self.ceva_tangent_error, (int, float)) and 0 <= self.ceva_tangent_error < math.pi / 4):
            raise InvalidParameterError(
                f"ceva_tangent_error must be in [0, pi/4) rad, got {self.ceva_tangent_error!r}")
        for name in ("finger_compliance", "settle_displacement", "settle_rotation", "disturbance_displacement",
                     "disturbance_rotation"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"{name} must be a positive number, got {value!r}")
        for name in ("min_force_share", "disturbance_force_share"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 <= value < 1):
                raise InvalidParameterError(f"{name} must be a number in [0, 1), got {value!r}")
        if isinstance(self.disturbance_ratio, bool) or not (isinstance(self.disturbance_ratio, (int, float))
                                                           and 0 <= self.disturbance_ratio <= MAX_FEASIBILITY_RATIO):
            raise InvalidParameterError(f"disturbance_ratio must be a number from 0 to {MAX_FEASIBILITY_RATIO:g}, "
                                        f"got {self.disturbance_ratio!r}")
        for name in ("finger_gap", "segment_end_margin", "segment_end_slide"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 <= value <= MAX_FEASIBILITY_RATIO):
                raise InvalidParameterError(f"{name} must be a number from 0 to {MAX_FEASIBILITY_RATIO:g}, got {value!r}")
        for name in ("robust_samples", "robust_candidates", "robust_seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_ROBUST_COUNT:
                raise InvalidParameterError(f"{name} must be a whole number from 0 to {MAX_ROBUST_COUNT}, got {value!r}")
        if isinstance(self.robustness_threshold, bool) or not (isinstance(self.robustness_threshold, (int, float))
                                                              and 0 <= self.robustness_threshold <= 1):
            raise InvalidParameterError(f"robustness_threshold must be a number in [0, 1], "
                                        f"got {self.robustness_threshold!r}")
        for name in ("contact_position_error", "contact_normal_error"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not (isinstance(value, (int, float))
                                                                      and math.isfinite(value) and 0 <= value <= 1)):
                raise InvalidParameterError(f"{name} must be None or a number from 0 to 1, got {value!r}")
        if not 0 <= self.min_push_fraction < 1:
            raise InvalidParameterError(f"min_push_fraction must be in [0, 1), got {self.min_push_fraction!r}")
        if self.false_minimum_offset is not None:
            _positive(self, "false_minimum_offset")
        if not isinstance(self.n_fingers, int) or isinstance(self.n_fingers, bool) \
                or not 3 <= self.n_fingers <= MAX_FINGERS:
            raise InvalidParameterError(f"n_fingers must be an integer from 3 to {MAX_FINGERS}, got {self.n_fingers!r}")
        w = tuple(float(x) for x in self.weights)
        if len(w) != 2 or any(not math.isfinite(x) or x < 0 for x in w) or abs(sum(w) - 1) > 1e-9:
            raise InvalidParameterError(f"weights must be two non-negative numbers summing to 1, got {self.weights!r}")
        object.__setattr__(self, "weights", w)
        if self.segment_mode not in SEGMENT_MODES:
            raise InvalidParameterError(f"segment_mode must be one of {SEGMENT_MODES}, got {self.segment_mode!r}")
        if self.sampling not in SAMPLING_RULES:
            raise InvalidParameterError(f"sampling must be one of {SAMPLING_RULES}, got {self.sampling!r}")
        if self.equilibrium_test not in EQUILIBRIUM_TESTS:
            raise InvalidParameterError(
                f"equilibrium_test must be one of {EQUILIBRIUM_TESTS}, got {self.equilibrium_test!r}")

    def to_dict(self) -> dict:
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v) for f in fields(self)}


def _positive(obj, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InvalidParameterError(f"{name} must be a positive number, got {value!r}")


T = TypeVar("T", VisionParams, PlannerParams)


def load_params(path: str, cls: Type[T]) -> T:
    """Read ``cls`` from a YAML file whose top level maps field names to values."""
    import yaml

    with open(path, encoding="utf-8") as f:
        data = yaml.safe_load(f) or {}
    if not isinstance(data, dict):
        raise InvalidParameterError(f"{path}: expected a mapping of parameter names, got {type(data).__name__}")
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InvalidParameterError(f"{path}: unknown {cls.__name__} field(s) {unknown}")
    if "weights" in data:
        data["weights"] = tuple(data["weights"])
    return cls(**data)
