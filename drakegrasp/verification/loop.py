"""Verification in the loop: the best of the planner's top grasps that a contact check holds.

``plan --verify planar --verify-top K`` (and :func:`first_that_holds` from Python) checks the
planner's grasps in the order the planner prefers them and returns the first one the check holds,
with the reason each better one was passed over. The order is the planner's: its optimum first,
then the other grasps whose robustness passes the threshold by decreasing Q_g, then the rest by
decreasing Q_g (robustness figures are computed for the ``top`` candidates where missing).

The check is passed in (an object with ``check(GraspGeometry) -> PlanarVerdict``, such as
:class:`drakegrasp.sim.planar_check.PlanarCheck`), so that this module needs no simulator.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from drakegrasp.errors import InvalidParameterError
from drakegrasp.verification.verdict import NOT_SIMULATED, GraspGeometry, NotSimulated, PlanarVerdict

#: Largest ``top``: each candidate is one contact simulation of a few seconds.
MAX_VERIFY_TOP = 50
#: Grasps the loop tries by default (``--verify-top``).
DEFAULT_VERIFY_TOP = 5
#: The verdict of a candidate refused before its check (``accept`` gave a reason).
NOT_EXECUTABLE = "not executable"


@dataclass(frozen=True)
class Candidate:
    """One grasp the loop checked: its place in the planner's order (1 = the optimum), Q_g,
    robustness (None where off), geometry and the check's verdict (None: not simulated, with
    ``reason``; or, with ``executable`` False, refused before the check, such as a grasp the cell
    cannot execute)."""

    rank: int
    quality: float
    robustness: Optional[float]
    grasp: GraspGeometry
    verdict: Optional[PlanarVerdict]
    reason: str = ""
    executable: bool = True

    @property
    def held(self) -> bool:
        return self.verdict is not None and self.verdict.held

    def to_dict(self) -> dict:
        return {"rank": self.rank, "quality": self.quality, "robustness": self.robustness,
                "grasp": self.grasp.to_dict(), "verdict": NOT_EXECUTABLE if not self.executable
                else NOT_SIMULATED if self.verdict is None else self.verdict.verdict,
                "reasons": [self.reason] if self.verdict is None else list(self.verdict.reasons)}


@dataclass(frozen=True)
class LoopResult:
    """The first candidate that held (None if none of the ``top`` did) and every one checked
    before it (the passed-over, in the planner's order)."""

    chosen: Optional[Candidate]
    passed_over: tuple[Candidate, ...]
    top: int

    def to_dict(self) -> dict:
        return {"top": self.top, "chosen": None if self.chosen is None else self.chosen.to_dict(),
                "passed_over": [c.to_dict() for c in self.passed_over], "message": self.message}

    @property
    def message(self) -> str:
        if self.chosen is None:
            return f"none of the {len(self.passed_over)} best grasp(s) held in the contact check"
        if not self.passed_over:
            return "the planner's optimum held in the contact check"
        return (f"grasp {self.chosen.rank} of the planner's order held; passed over "
                + "; ".join(f"{c.rank} ({why_passed_over(c)})" for c in self.passed_over))


def why_passed_over(c: Candidate) -> str:
    """The first reason a candidate was passed over: its refusal or why it was not simulated, else
    the check's first reason (or its verdict)."""
    if c.verdict is None:
        return c.reason
    return c.verdict.reasons[0] if c.verdict.reasons else c.verdict.verdict


def check_top(top) -> None:
    """Refuse a ``top`` (``--verify-top``) that is not a whole number from 1 to ``MAX_VERIFY_TOP``."""
    if isinstance(top, bool) or not isinstance(top, int) or not 1 <= top <= MAX_VERIFY_TOP:
        raise InvalidParameterError(f"--verify-top must be a whole number from 1 to {MAX_VERIFY_TOP}, got {top!r}")


def first_that_holds(result, check, top: int = 5, accept=None) -> LoopResult:
    """Check the planner's ``top`` best grasps (:func:`~drakegrasp.planning.planner.planner_order`)
    with ``check`` until one holds. ``accept(index) -> reason`` (an index into
    ``result.immobilizing``), where given, is asked first and refuses a grasp with a reason (""
    accepts it): ``execute --verify`` refuses there the grasps the cell cannot execute, which
    costs no simulation."""
    from drakegrasp.planning.planner import planner_order
    from drakegrasp.verification.ranking import geometry_of as _geometry

    check_top(top)
    found = result.immobilizing
    passed: list[Candidate] = []
    for rank, index in enumerate(planner_order(result, top), start=1):
        geometry = _geometry(result, found.points[index])
        robustness = float(found.robustness[index]) if len(found.robustness) == len(found) and \
            np.isfinite(found.robustness[index]) else None
        refused = accept(int(index)) if accept is not None else ""
        if refused:
            passed.append(Candidate(rank, float(found.quality[index]), robustness, geometry, None, refused, False))
            continue
        try:
            verdict, reason = check.check(geometry), ""
        except NotSimulated as error:
            verdict, reason = None, str(error)
        candidate = Candidate(rank, float(found.quality[index]), robustness, geometry, verdict, reason)
        if candidate.held:
            return LoopResult(candidate, tuple(passed), top)
        passed.append(candidate)
    return LoopResult(None, tuple(passed), top)
