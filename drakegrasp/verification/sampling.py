"""A sample of a plan's grasps for comparing the planner with the simulation (core, no Drake).

:func:`sample` draws K immobilizing grasps and K rejected candidates, the rejected spread evenly
over the steps that rejected any (drawn at random and tested with the reference planner's
steps): the grasps of ``drakegrasp verify --sample``.
"""

from __future__ import annotations

import math

import numpy as np

from drakegrasp.errors import InvalidParameterError
from drakegrasp.planning.result import IMMOBILIZATION_STEPS, INSIDE_OUT, OUTSIDE_IN, STEP_NAMES, PlanResult
from drakegrasp.verification.ranking import geometry_of, immobilizing_verdict, require_context
from drakegrasp.verification.verdict import PLANNER_REJECTED, GraspGeometry, PlannerVerdict

#: Random candidates drawn per rejected grasp asked for, at most, when sampling.
DRAWS_PER_SAMPLE = 2000


def _try_candidate(ctx, rows: list[int]):
    """(first failing step or None, sigma, trial) of a candidate, inside-out too where allowed."""
    from drakegrasp.planning.reference import Trial, cyclic_order

    pts = ctx.points
    ordered = [rows[i] for i in cyclic_order([tuple(pts.g[r]) for r in rows])]
    all_holes = all(pts.is_hole[pts.segment_of_point[r]] for r in rows)
    first = None
    for sigma in ((+1, -1) if (all_holes and ctx.params.inside_out) else (+1,)):
        trial = Trial(ctx, ordered, sigma)
        failed = next((s for s in STEP_NAMES if not getattr(trial, s)()), None)
        if failed is None:
            return None, sigma, trial
        first = first or (failed, sigma, trial)
    return first


def sample(result: PlanResult, k: int, seed: int = 0) -> list[tuple[str, GraspGeometry, PlannerVerdict]]:
    """``k`` immobilizing grasps drawn at random and ``k`` rejected candidates, the rejected
    spread evenly over the immobilization steps that rejected any (steps 1 to 4 and the
    stiffness step; a step with too few among the draws gives its share to the others), each as
    (label, geometry, planner verdict). Candidates of the feasibility steps are not drawn: those
    steps say that no hand can place the grasp or that the second-order model does not hold at
    a contact so near its segment's end, not that the part moves."""
    require_context(result)
    if not isinstance(k, int) or k < 1:
        raise InvalidParameterError(f"--sample must be a positive integer, got {k!r}")
    rng = np.random.default_rng(seed)
    ctx, found = result.context, result.immobilizing
    out = []
    picks = rng.choice(len(found), size=min(k, len(found)), replace=False) if len(found) else []
    for j, i in enumerate(sorted(int(x) for x in picks)):
        out.append((f"immobilizing {j + 1}", geometry_of(result, found.points[i]), immobilizing_verdict(result, i)))
    steps = [s for s in IMMOBILIZATION_STEPS if result.rejected.get(s, 0) > 0]
    if not steps or not ctx.combinations:
        return out
    quota = {s: k // len(steps) for s in steps}
    for s in sorted(steps, key=lambda s: -result.rejected[s])[:k % len(steps)]:
        quota[s] += 1
    counts = ctx.points.counts()
    weights = np.array([float(np.prod([counts[i] for i in combo])) for combo in ctx.combinations])
    weights /= weights.sum()
    pools = {s: [] for s in steps}
    seen = set()
    for _ in range(DRAWS_PER_SAMPLE * k):
        if all(len(pools[s]) >= k for s in steps):
            break
        combo = ctx.combinations[int(rng.choice(len(ctx.combinations), p=weights))]
        rows = [int(rng.integers(ctx.points.starts[i], ctx.points.starts[i + 1])) for i in combo]
        if tuple(sorted(rows)) in seen:
            continue
        seen.add(tuple(sorted(rows)))
        outcome = _try_candidate(ctx, rows)
        failed, sigma, trial = outcome
        if failed is None or failed not in pools or len(pools[failed]) >= k:
            continue
        residual = trial.ceva_residual()
        verdict = PlannerVerdict(PLANNER_REJECTED, failed_step=failed, type=OUTSIDE_IN if sigma > 0 else INSIDE_OUT,
                                 reason=f"rejected by {failed}", lambda_mean=trial.lambda_mean(), area=trial.area(),
                                 ceva_residual=residual if math.isfinite(residual) else None)
        pools[failed].append((geometry_of(result, trial.rows), verdict))
    short = sum(max(0, quota[s] - len(pools[s])) for s in steps)
    for s in sorted(steps, key=lambda s: -len(pools[s])):  # hand the missing shares on
        extra = min(short, len(pools[s]) - quota[s]) if len(pools[s]) > quota[s] else 0
        quota[s] += extra
        short -= extra
    for s in steps:
        for j, (geometry, verdict) in enumerate(pools[s][:quota[s]]):
            out.append((f"rejected {s} {j + 1}", geometry, verdict))
    return out
