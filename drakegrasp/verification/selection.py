"""Which grasps a verification checks (core, no Drake): given contacts, a sample, or one by rank."""

from __future__ import annotations

from typing import Optional

from drakegrasp.errors import InvalidParameterError
from drakegrasp.planning.result import PlanResult
from drakegrasp.verification.contacts import contacts_verdict
from drakegrasp.verification.ranking import ranked
from drakegrasp.verification.sampling import sample
from drakegrasp.verification.verdict import GraspGeometry, PlannerVerdict


def select_grasps(result: PlanResult, contacts=None, n_sample: Optional[int] = None, rank: Optional[int] = None,
                  seed: int = 0) -> list[tuple[str, GraspGeometry, PlannerVerdict]]:
    """(label, geometry, planner verdict) of the grasps a verification checks: the ``contacts``
    given (X1 Y1 X2 Y2 ..., m, in the model's frame), or a sample of ``n_sample`` immobilizing
    grasps and as many rejected candidates, or the immobilizing grasp of ``rank`` (1, the
    default, is the planner's optimum; no grasp at all where none is immobilizing and no rank
    was asked for)."""
    if contacts is not None:
        geometry, verdict = contacts_verdict(result, contacts)
        return [("contacts", geometry, verdict)]
    if n_sample is not None:
        return sample(result, n_sample, seed=seed)
    k = rank or 1
    grasps = ranked(result, count=k)
    if not grasps and rank is None:  # no immobilizing grasp: a result (the plan's message says why)
        return []
    if len(grasps) < k:
        raise InvalidParameterError(f"--rank {k}: there are only {len(grasps)} immobilizing grasps")
    geometry, verdict = grasps[k - 1]
    return [("best" if k == 1 else f"rank {k}", geometry, verdict)]
