"""The touches of the touch localisation as finger moves in the cell (method.md section 6).

Each touch site (:func:`drakegrasp.execution.touch.touch_sites`) becomes a finger's moves like a
grasp finger's: Probe next to the site (the edge's height there), Contact made, Retract, Drop at
the touch's start (``touch_standoff`` outside the believed edge), Approach at the height the
fingertip meets the edge at, and then a guarded move along the edge's inward normal that ends
where the fingertip meets the part, or ``2 touch_standoff`` on (the plan's Grasp position). The
three fingers touch the first three sites together (:func:`assign_touches` picks which finger
touches which site, with the least travel from their parked corners), then one finger touches
each site left, the others waiting at their first sites' starts. Afterwards the fingers go back
to their corners, and the grasp follows as planned, carried by the correction
(:func:`corrected_plan`). Numbers and shapely only: no pydrake.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Callable, Optional

import numpy as np
import shapely

from drakegrasp.execution.conflicts import fingertip_conflicts
from drakegrasp.execution.palm import finger_z_range, parked_T, to_palm
from drakegrasp.execution.params import ExecutionParams, Fingertip, PartFacts
from drakegrasp.execution.positions import POSITION_NAMES, FingerPlan, MaterialQueries, finger_plan
from drakegrasp.execution.touch import Localisation, corrected_points, corrected_vectors, touch_sites
from drakegrasp.hardware import hand


#: Gravity (m/s^2), for a part's weight.
GRAVITY = 9.81
#: Rounding (m) allowed at the ends of the reach (the palm is placed with positions exactly there).
REACH_TOLERANCE = 1e-9


@dataclass
class TouchPlan:
    """The touches: the sites (in T), their smallest singular value and correction model, per
    site the finger's moves (``fingers[k]``, a FingerPlan whose ``finger`` is the finger that
    makes touch k once :func:`assign_touches` has run, its Grasp the guarded move's end), the
    rounds (site indices touched together, in order), and why there are none (``reason``)."""

    sites: list
    singular: float
    model: str
    fingers: list[FingerPlan] = field(default_factory=list)
    rounds: list[list[int]] = field(default_factory=list)
    reason: str = ""
    return_order: list[list[int]] = field(default_factory=list)
    """The fingers' way back to their parked corners after the touches: groups of fingers that
    move together, in order."""
    force: float = 0.0
    """Force (N) of the servo's estimate that ends each touch (:func:`touch_force_for`)."""
    speed: float = 0.0
    """Speed (m/s) of each touch's move across (:func:`touch_speed_for`)."""

    @property
    def planned(self) -> bool:
        return bool(self.rounds)

    def points_T(self) -> np.ndarray:
        """Every xy position (m, in T) the touching fingers take."""
        names = ("probe", "drop", "grasp")
        return np.array([getattr(f, n)[:2] for f in self.fingers for n in names]).reshape(-1, 2)

    def heights(self) -> tuple[float, float]:
        """The lowest and the highest fingertip height (m, in T) of the touches."""
        return (min(min(f.grasp[2], f.height_estimate) for f in self.fingers),
                max(f.probe[2] for f in self.fingers))

    def to_dict(self) -> dict:
        return {"sites": [s.to_dict() for s in self.sites], "singular": self.singular, "model": self.model,
                "rounds": [[k + 1 for k in r] for r in self.rounds],
                "fingers": [f.finger for f in self.fingers] if self.rounds else [], "reason": self.reason,
                "force": self.force, "speed": self.speed}


def touch_force_for(mass: float, params: ExecutionParams) -> float:
    """The force (N) that ends a touch of a part of ``mass`` (kg): ``touch_force``, or
    ``touch_weight_share`` of its weight where that is less."""
    return min(params.touch_force, params.touch_weight_share * mass * GRAVITY)


def touch_speed_for(force: float, params: ExecutionParams) -> float:
    """The speed (m/s) of a touch that stops at ``force`` (N): ``touch_speed``, or
    ``force / touch_overshoot`` where that is less."""
    return min(params.touch_speed, force / params.touch_overshoot)


def too_light_to_touch(mass: float, params: ExecutionParams) -> str:
    """Why a part of ``mass`` (kg) is not touched (``touch_least_force``), or ""."""
    if touch_force_for(mass, params) >= params.touch_least_force:
        return ""
    least = params.touch_least_force / (params.touch_weight_share * GRAVITY)
    return (f"the part weighs {mass * 1e3:.3g} g: a touch at {params.touch_weight_share:g} of its weight "
            f"would be under the least touch force of {params.touch_least_force * 1e3:g} mN "
            f"(touches need {least * 1e3:.2g} g or more)")


def plan_touches(material_T, part: PartFacts, tip: Fingertip, height_at: Callable[[np.ndarray], float],
                 params: ExecutionParams) -> TouchPlan:
    """The touch sites on the believed ``material_T`` and each one's finger moves (fingers not yet
    assigned: :func:`assign_touches`); no moves, with the reason, where the part is too light to
    touch (:func:`too_light_to_touch`) or a site has no room for its probe."""
    light = too_light_to_touch(part.mass, params)
    if light:
        return TouchPlan([], 0.0, "", reason=light)
    radius = tip.contact_radius(part)
    sites, singular, model = touch_sites(material_T, radius, params)
    if not sites:
        return TouchPlan([], 0.0, "", reason="the outer edge has no straight places that fix the part's shift")
    queries = MaterialQueries(material_T, tip.radius + params.probe_margin)
    plans = []
    for k, site in enumerate(sites):
        plan, why = finger_plan(k + 1, np.asarray(site.point), np.asarray(site.normal), queries, part, tip,
                                len(sites), params, height_at)
        if plan is None:
            return TouchPlan(sites, singular, model, reason=why.replace(f"finger {k + 1}", f"touch {k + 1}"))
        start = np.asarray(site.start)
        end = start - 2.0 * params.touch_standoff * np.asarray(site.normal)
        z = plan.approach[2]
        plans.append(replace(plan, drop=(*map(float, start), plan.drop[2]), approach=(*map(float, start), z),
                             grasp=(*map(float, end), z), push=0.0, grasp_force=0.0))
    force = touch_force_for(part.mass, params)
    return TouchPlan(sites, singular, model, plans, force=force, speed=touch_speed_for(force, params))


def assign_touches(touches: TouchPlan, X_TH: np.ndarray, tip: Fingertip, params: ExecutionParams) -> TouchPlan:
    """The touches with their fingers and rounds for the palm at ``X_TH``: of every choice of the
    first round's sites and fingers (one site per finger) and of the finger for each site left,
    the one with the least travel whose moves keep every two fingertips ``2 R +
    fingertip_clearance`` apart (the first round's as the grasp's are checked, each later
    touch's paths from every other finger's waiting point) and every position within the
    fingers' reach; the reason where there is none."""
    n = len(hand.FINGER_HOMES)
    parked = parked_T(X_TH)
    if not all(_in_reach(f, X_TH, params.joint_margin) for f in touches.fingers):
        return replace(touches, reason="a touch lies outside the fingers' reach")
    gap = 2.0 * tip.radius + params.fingertip_clearance
    best, best_cost = None, np.inf
    sites = range(len(touches.fingers))
    for first in itertools.combinations(sites, min(n, len(touches.fingers))):
        for fingers in itertools.permutations(range(1, n + 1), len(first)):
            plans = [replace(touches.fingers[k], finger=f) for k, f in zip(first, fingers)]
            if fingertip_conflicts(sorted(plans, key=lambda p: p.finger), parked, tip, params):
                continue
            cost = sum(float(np.linalg.norm(np.asarray(p.probe[:2]) - parked[p.finger])) for p in plans)
            waiting = {p.finger: np.asarray(p.drop[:2]) for p in plans}
            later = []
            for k in (k for k in sites if k not in first):
                options = []
                for f in waiting:
                    plan = replace(touches.fingers[k], finger=f)
                    path = shapely.LineString([waiting[f], plan.probe[:2], plan.drop[:2], plan.grasp[:2]])
                    if all(path.distance(shapely.Point(w)) >= gap for g, w in waiting.items() if g != f):
                        options.append((float(np.linalg.norm(np.asarray(plan.probe[:2]) - waiting[f])), f, plan))
                if not options:
                    break
                travel, f, plan = min(options, key=lambda o: o[:2])
                cost += travel
                waiting[f] = np.asarray(plan.drop[:2])
                later.append((k, plan))
            else:
                back = return_order(waiting, parked, gap)
                if back is not None and cost < best_cost:
                    best_cost = cost
                    best = (first, plans, later, back)
    if best is None:
        return replace(touches, reason="no order of the touches keeps the fingertips apart")
    first, plans, later, back = best
    fingers = list(touches.fingers)
    for k, plan in zip(first, plans):
        fingers[k] = plan
    for k, plan in later:
        fingers[k] = plan
    return replace(touches, fingers=fingers, rounds=[list(first)] + [[k] for k, _ in later], return_order=back)


def return_order(waiting: dict, parked: dict, gap: float) -> Optional[list[list[int]]]:
    """How the fingers go straight back from ``waiting`` to ``parked`` (xy in T, per finger)
    keeping their fingertips ``gap`` apart: all together where their paths keep that far apart,
    else one at a time in the first order whose every path keeps that far from where the
    others are; None if no order does."""
    paths = {f: shapely.LineString([waiting[f], parked[f]]) for f in waiting}
    keys = sorted(paths)
    if all(paths[a].distance(paths[b]) >= gap for i, a in enumerate(keys) for b in keys[i + 1:]):
        return [keys]
    for order in itertools.permutations(keys):
        where = dict(waiting)
        for f in order:
            if any(paths[f].distance(shapely.Point(where[g])) < gap for g in keys if g != f):
                break
            where[f] = parked[f]
        else:
            return [[f] for f in order]
    return None


def _in_reach(plan: FingerPlan, X_TH: np.ndarray, margin: float) -> bool:
    """Whether every position of the plan lies within the fingers' reach and stroke (less ``margin``)."""
    reach = np.asarray(hand.FINGER_REACH_XY) - margin + REACH_TOLERANCE
    lowest, highest = finger_z_range()
    p_H = to_palm(np.array(list(plan.positions().values())), X_TH)
    return bool(np.all(np.abs(p_H[:, :2]) <= reach) and np.all(p_H[:, 2] >= lowest + margin - REACH_TOLERANCE)
                and np.all(p_H[:, 2] <= highest - margin + REACH_TOLERANCE))


def corrected_plan(fingers: list[FingerPlan], localisation: Localisation, X_TH: np.ndarray, tip: Fingertip,
                   params: ExecutionParams) -> tuple[Optional[list[FingerPlan]], str]:
    """The grasp's finger plans carried by the localisation's correction: every position's xy,
    the contact and the normal moved as the correction moves the part (the heights as they
    are: the depth image is off as its outline is, so each point's estimate moves with it, and
    the probes measure them), the palm and the fingers as they are; (None, why) where the
    fingers' reach or the gaps between fingertips do not allow it. Planning the positions again
    on the corrected outline would be the same up to the scale's effect on the clearances, and
    can refuse a Drop point that the planned grasp had (a hole barely wider than the tip,
    0.3 % smaller)."""
    c = localisation.correction
    plans = []
    for f in fingers:
        moved = {name: (*corrected_points([getattr(f, name)[:2]], c)[0], getattr(f, name)[2])
                 for name in POSITION_NAMES}
        plan = replace(f, contact_T=tuple(corrected_points([f.contact_T], c)[0]),
                       normal_T=tuple(corrected_vectors([f.normal_T], c)[0]),
                       **{name: tuple(float(v) for v in p) for name, p in moved.items()})
        if not _in_reach(plan, X_TH, params.joint_margin):
            return None, f"finger {f.finger}'s corrected positions lie outside its reach"
        plans.append(plan)
    parked = parked_T(X_TH)
    conflict = fingertip_conflicts(plans, parked, tip, params)
    return (None, conflict) if conflict else (plans, "")
