"""Results of the planner: plain dataclasses whose ``to_dict()`` is the CLI's JSON."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Optional

import numpy as np

if TYPE_CHECKING:
    from drakegrasp.planning.context import PlanningContext
    from drakegrasp.planning.grasp_points import GraspPointSet

#: The paper's four immobilization steps (method.md section 4), and drakegrasp's stiffness step on
#: the settled grasp (step 4 "settled"; :mod:`drakegrasp.planning.settling`).
IMMOBILIZATION_STEPS = ("step1", "step2", "step3", "step4", "stiffness")
#: drakegrasp's physical feasibility steps, run on the grasps that pass the four (method.md 4):
#: finger discs apart (``PlannerParams.finger_gap``), contacts clear of their segments' ends
#: (``PlannerParams.segment_end_margin``).
FEASIBILITY_STEPS = ("finger_gap", "segment_end")
#: Keys of ``PlanResult.rejected``, in the order the tests run.
STEP_NAMES = IMMOBILIZATION_STEPS + FEASIBILITY_STEPS
STEP_TITLES = {
    "step1": "step 1 (a single grasp point can slide)",
    "step2": "step 2 (exceptional cases)",
    "step3": "step 3 (false local minima)",
    "step4": "step 4 (three-finger equilibrium)",
    "stiffness": "the stiffness step (too soft against a tenth of the squeeze)",
    "finger_gap": "the finger gap (two finger discs too close to place)",
    "segment_end": "the segment end margin (a contact too near the end of its segment)",
}
OUTSIDE_IN = "outside-in"
INSIDE_OUT = "inside-out"


@dataclass(frozen=True)
class FingerContact:
    """One finger of a grasp: contact c and grasp point g (metres, in the result's frame)."""

    contact: tuple[float, float]
    grasp_point: tuple[float, float]
    normal: tuple[float, float]
    segment_index: int
    segment_kind: str
    edge_kind: str

    def to_dict(self) -> dict:
        return {"contact": list(self.contact), "grasp_point": list(self.grasp_point),
                "normal": list(self.normal),
                "segment": {"index": self.segment_index, "kind": self.segment_kind, "edge": self.edge_kind}}


@dataclass(frozen=True)
class Grasp:
    """An immobilizing grasp with its metrics (lambda_mean dimensionless, area in m^2)."""

    type: str
    lambda_mean: float
    area: float
    quality: float
    fingers: tuple[FingerContact, ...]
    ceva_residual: Optional[float] = None
    """Relative residual of Ceva's condition (None where step 4 is not Ceva's test)."""
    ceva_worst_residual: Optional[float] = None
    """The residual at its worst under the planner's ``ceva_tangent_error`` (None unless set)."""
    robustness: Optional[float] = None
    """Share of perturbed copies the planner's tests accept (:mod:`drakegrasp.planning.robustness`;
    None where not evaluated)."""

    def to_dict(self) -> dict:
        return {"type": self.type, "lambda_mean": self.lambda_mean, "area": self.area,
                "quality": self.quality, "ceva_residual": self.ceva_residual,
                "ceva_worst_residual": self.ceva_worst_residual, "robustness": self.robustness,
                "fingers": [f.to_dict() for f in self.fingers]}


@dataclass
class ImmobilizingSet:
    """Every immobilizing grasp found, as arrays (for plots and comparisons).

    ``points`` holds row indices into the planner's GraspPointSet, fingers in
    cyclic order; ``key`` is 2 * candidate index + (0 outside-in, 1 inside-out),
    the enumeration order that breaks ties.
    """

    points: np.ndarray
    key: np.ndarray
    inside_out: np.ndarray
    lambda_mean: np.ndarray
    area: np.ndarray
    quality: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ceva_residual: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Relative residual of Ceva's condition per grasp (NaN where step 4 is not Ceva's test)."""
    ceva_worst_residual: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Largest residual with every tangent turned by ``ceva_tangent_error`` (computed when that
    is set; see :func:`drakegrasp.planning.vectorized.ceva_worst_residual`)."""
    robustness: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Robustness per grasp (NaN where not evaluated; :mod:`drakegrasp.planning.robustness`)."""

    def __len__(self) -> int:
        return len(self.key)


@dataclass
class PlanResult:
    """Everything the planner found, including why candidates failed."""

    n_potential: int
    n_trials: int
    n_immobilizing: int
    rejected: dict
    n_infeasible_contacts: int
    params: dict
    timings_s: dict
    frame: str
    best: Optional[Grasp]
    edge_summary: dict
    immobilizing: Optional[ImmobilizingSet] = None
    context: Optional[PlanningContext] = None
    """What the planner worked on: model, parameters, grasp points, grown object."""
    planner: str = ""
    segments_used: dict = field(default_factory=dict)
    """Segments that kept a reachable contact, by kind: the ones grasps are made of."""
    robust_choice: dict = field(default_factory=dict)
    """The robust choice: its error model and threshold, grasps evaluated, and whether the best
    reaches the threshold (empty where it is off or there is no grasp)."""

    @property
    def grasp_points(self) -> Optional[GraspPointSet]:
        """The planner's GraspPointSet (in the model's frame), whose rows ``immobilizing`` holds."""
        return None if self.context is None else self.context.points

    @property
    def message(self) -> str:
        """A plain sentence on the outcome."""
        if self.best is not None:
            robust = ""
            if self.robust_choice:
                robust = (f", robustness {self.best.robustness:.2f}" if self.robust_choice["passed"] else
                          f", robustness {self.best.robustness:.2f}: no grasp of the {self.robust_choice['evaluated']} "
                          f"evaluated reaches {self.robust_choice['threshold']:g}")
            return (f"{self.n_immobilizing} immobilizing grasp(s) among {self.n_potential} potential grasps; "
                    f"best is {self.best.type} with Q_g = {self.best.quality:.3f}{robust}")
        if self.n_potential == 0:
            return ("No immobilizing grasp: no potential grasp exists (fewer segments with a reachable "
                    "contact than fingers).")
        parts = [f"{STEP_TITLES[k]} rejected {self.rejected[k]}" for k in STEP_NAMES if self.rejected[k]]
        decisive = max(STEP_NAMES, key=lambda k: (self.rejected[k], STEP_NAMES.index(k)))
        return (f"No immobilizing grasp among {self.n_potential} potential grasps ({self.n_trials} trials): "
                + ", ".join(parts) + f"; most were rejected by {STEP_TITLES[decisive]}.")

    def to_dict(self) -> dict:
        return {
            "n_potential": self.n_potential,
            "n_trials": self.n_trials,
            "n_immobilizing": self.n_immobilizing,
            "rejected": dict(self.rejected),
            "n_infeasible_contacts": self.n_infeasible_contacts,
            "params": self.params,
            "timings_s": self.timings_s,
            "frame": self.frame,
            "edges": self.edge_summary,
            "segments_used": self.segments_used,
            "planner": self.planner,
            "robust_choice": self.robust_choice,
            "message": self.message,
            "best": None if self.best is None else self.best.to_dict(),
        }
