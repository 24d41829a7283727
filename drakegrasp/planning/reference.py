"""The reference planner: method.md sections 3-5 written plainly, one candidate at a time.

It is slow on purpose: it is the oracle the vectorized and fast planners are
tested against, so every step reads like the method's text.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from drakegrasp.planning.context import PlanningContext
from drakegrasp.planning.evaluation import Evaluation
from drakegrasp.planning.feasibility import FEASIBILITY_SLACK
from drakegrasp.planning.result import STEP_NAMES, ImmobilizingSet


def length(p, q) -> float:
    dx, dy = p[0] - q[0], p[1] - q[1]
    return math.sqrt(dx * dx + dy * dy)


def cyclic_order(g: list) -> list[int]:
    """Fingers ordered by angle around the centroid of their grasp points (identity for 3)."""
    n = len(g)
    if n == 3:
        return [0, 1, 2]
    cx = sum(p[0] for p in g) / n
    cy = sum(p[1] for p in g) / n
    angles = [math.atan2(p[1] - cy, p[0] - cx) for p in g]
    return sorted(range(n), key=lambda i: (angles[i], i))


class Trial:
    """One candidate grasp tried as outside-in (sigma=+1) or inside-out (sigma=-1)."""

    def __init__(self, ctx: PlanningContext, rows: list[int], sigma: int):
        pts = ctx.points
        self.ctx, self.sigma, self.n = ctx, sigma, len(rows)
        self.rows = rows
        self.g = [tuple(pts.g[r]) for r in rows]
        self.moved = {+1: [tuple(pts.g_plus[r]) for r in rows], 0: self.g,
                      -1: [tuple(pts.g_minus[r]) for r in rows]}
        self.tangents = [tuple(pts.tangents[r]) for r in rows]
        self.normals = [tuple(pts.normals[r]) for r in rows]

    def stretches(self, new_length: float, old_length: float) -> bool:
        """Outside-in: the side got longer; inside-out: shorter (beyond the tolerance)."""
        return self.sigma * (new_length - old_length) > self.ctx.length_tolerance

    def step1(self) -> bool:
        n, g = self.n, self.g
        for a in range(n):
            j, k = (a + 1) % n, (a - 1) % n
            for v in (-1, +1):
                m = self.moved[v][a]
                if not (self.stretches(length(m, g[j]), length(g[a], g[j]))
                        or self.stretches(length(m, g[k]), length(g[a], g[k]))):
                    return False
        return True

    def step2(self) -> bool:
        n, g = self.n, self.g
        for u in itertools.product((-1, 0, 1), repeat=n):
            if not any(u):
                continue
            held = False
            for a in range(n):
                b = (a + 1) % n
                if self.stretches(length(self.moved[u[a]][a], self.moved[u[b]][b]), length(g[a], g[b])):
                    held = True
                    break
            if not held:
                return False
        return True

    def step3(self) -> bool:
        n, g, off = self.n, self.g, self.ctx.false_minimum_offset
        tests = []
        for a in range(n):
            b = (a + 1) % n
            side = length(g[a], g[b])
            if side == 0.0:
                return False
            ex, ey = (g[b][0] - g[a][0]) / side, (g[b][1] - g[a][1]) / side
            # outside-in: from both ends towards each other; inside-out: apart
            d = off * self.sigma
            tests.append((g[a][0] + d * ex, g[a][1] + d * ey))
            tests.append((g[b][0] - d * ex, g[b][1] - d * ey))
        return bool(np.all(self.ctx.grown.contains_exact(np.array(tests))))

    def ceva_residual(self) -> float:
        """|p1 - p2| / max(|p1|, |p2|) of the trigonometric Ceva condition (three fingers), or
        NaN where step 4 is not Ceva's test."""
        if self.n != 3 or self.ctx.params.equilibrium_test not in ("ceva", "settled"):
            return math.nan
        g, t = self.g, self.tangents
        l1 = (g[1][0] - g[0][0], g[1][1] - g[0][1])
        l2 = (g[2][0] - g[1][0], g[2][1] - g[1][1])
        l3 = (g[0][0] - g[2][0], g[0][1] - g[2][1])
        dot = lambda a, b: a[0] * b[0] + a[1] * b[1]
        p1 = dot(l1, t[0]) * dot(l2, t[1]) * dot(l3, t[2])
        p2 = dot(l3, t[0]) * dot(l1, t[1]) * dot(l2, t[2])
        scale = max(abs(p1), abs(p2))
        return abs(p1 - p2) / scale if scale > 0 else 0.0

    def settling(self):
        """The quasi-static squeeze of this grasp (:func:`~drakegrasp.planning.settling.settle_one`)."""
        from drakegrasp.planning.settling import settle_one

        pts = self.ctx.points
        return settle_one(self.g, self.normals, [float(pts.curvature[r]) for r in self.rows],
                          self.ctx.centre_of_mass, self.ctx.radius_of_gyration, self.ctx.params)

    def step4(self) -> bool:
        test = self.ctx.params.equilibrium_test
        if test == "friction":
            return self.friction_equilibrium()
        if self.n != 3 or test == "none":
            return True
        if test == "settled":
            from drakegrasp.planning.settling import settles

            return settles(self.settling(), self.ctx.params)
        if self.ceva_residual() > self.ctx.params.ceva_tolerance:
            return False
        nrm = self.normals
        cross = lambda a, b: a[0] * b[1] - a[1] * b[0]
        c = [cross(nrm[0], nrm[1]), cross(nrm[1], nrm[2]), cross(nrm[2], nrm[0])]
        return all(x > 0 for x in c) or all(x < 0 for x in c)

    def friction_equilibrium(self) -> bool:
        """Pushing forces inside the friction cones with zero net force and moment, every
        cone edge weighted at least delta (weights summing to 1): a linear program."""
        from scipy.optimize import linprog

        p = self.ctx.params
        mu, n = p.friction_coefficient, self.n
        contacts = [(g[0] - p.finger_radius * nr[0], g[1] - p.finger_radius * nr[1])
                    for g, nr in zip(self.g, self.normals)]
        cx = sum(c[0] for c in contacts) / n
        cy = sum(c[1] for c in contacts) / n
        size = max(math.hypot(c[0] - cx, c[1] - cy) for c in contacts)
        rows = [[], [], [], []]
        for sign in (+1.0, -1.0):
            for c, t, nr in zip(contacts, self.tangents, self.normals):
                ex, ey = -nr[0] + sign * mu * t[0], -nr[1] + sign * mu * t[1]
                for row, value in zip(rows, (ex, ey, ((c[0] - cx) * ey - (c[1] - cy) * ex) / size, 1.0)):
                    row.append(value)
        delta = p.min_push_fraction / (2 * n)
        res = linprog(np.zeros(2 * n), A_eq=np.array(rows), b_eq=np.array([0.0, 0.0, 0.0, 1.0]),
                      bounds=[(delta, None)] * (2 * n), method="highs")
        return res.status == 0

    def stiffness(self) -> bool:
        """The settled grasp holds the model's disturbance (step 4 "settled" with three fingers only)."""
        p = self.ctx.params
        if self.n != 3 or p.equilibrium_test != "settled" or p.disturbance_ratio <= 0:
            return True
        from drakegrasp.planning.settling import stiff

        return stiff(self.settling(), p)

    def finger_gap(self) -> bool:
        """Every two grasp points at least (2 + finger_gap) R_f apart (0: no such step)."""
        p = self.ctx.params
        if p.finger_gap <= 0:
            return True
        limit = (2.0 + p.finger_gap) * p.finger_radius * (1.0 - FEASIBILITY_SLACK)
        return all(length(self.g[a], self.g[b]) >= limit for a in range(self.n) for b in range(a + 1, self.n))

    def segment_end(self) -> bool:
        """Every contact at least segment_end_margin dg from the ends of its segment, plus
        segment_end_slide times the settled model's slide under its disturbance (0: no such step)."""
        p, ends = self.ctx.params, self.ctx.points.end_distance
        if p.segment_end_margin <= 0 or ends is None:
            return True
        limit = p.segment_end_margin * p.path_displacement
        if self.n == 3 and p.equilibrium_test == "settled" and p.disturbance_ratio > 0 and p.segment_end_slide > 0:
            slide = self.settling().disturbance_displacement * self.ctx.radius_of_gyration
            limit = limit + p.segment_end_slide * slide
        limit = limit * (1.0 - FEASIBILITY_SLACK)
        return all(float(ends[r][0]) >= limit and float(ends[r][1]) >= limit for r in self.rows)

    def lambda_mean(self) -> float:
        n, g, dg = self.n, self.g, self.ctx.params.path_displacement
        total = 0.0
        for i in range(n):
            for other in ((i + 1) % n, (i - 1) % n):
                base = length(g[i], g[other])
                for v in (+1, -1):
                    grad = (length(self.moved[v][i], g[other]) - base) / dg
                    if self.sigma * grad > 0:
                        total += abs(grad)
        return total / (4 * n)

    def area(self) -> float:
        g, n = self.g, self.n
        twice = sum(g[i][0] * g[(i + 1) % n][1] - g[(i + 1) % n][0] * g[i][1] for i in range(n))
        return abs(0.5 * twice)


def evaluate_reference(ctx: PlanningContext) -> Evaluation:
    """Try every potential grasp with plain loops."""
    pts = ctx.points
    rejected = {name: 0 for name in STEP_NAMES}
    found_rows, found_key, found_io, found_lambda, found_area, found_residual = [], [], [], [], [], []
    n_trials = 0
    candidate = 0
    for combo in ctx.combinations:
        for rows in itertools.product(*[pts.rows(i) for i in combo]):
            rows = [int(r) for r in rows]
            g = [tuple(pts.g[r]) for r in rows]
            ordered = [rows[i] for i in cyclic_order(g)]
            all_holes = all(pts.is_hole[pts.segment_of_point[r]] for r in rows)
            sigmas = (+1, -1) if (all_holes and ctx.params.inside_out) else (+1,)
            for sigma in sigmas:
                n_trials += 1
                trial = Trial(ctx, ordered, sigma)
                failed = next((name for name in STEP_NAMES if not getattr(trial, name)()), None)
                if failed:
                    rejected[failed] += 1
                    continue
                found_rows.append(ordered)
                found_key.append(2 * candidate + (sigma < 0))
                found_io.append(sigma < 0)
                found_lambda.append(trial.lambda_mean())
                found_area.append(trial.area())
                found_residual.append(trial.ceva_residual())
            candidate += 1
    found = ImmobilizingSet(points=np.array(found_rows, dtype=np.int64).reshape(-1, ctx.params.n_fingers),
                            key=np.array(found_key, dtype=np.int64), inside_out=np.array(found_io, dtype=bool),
                            lambda_mean=np.array(found_lambda, float), area=np.array(found_area, float),
                            ceva_residual=np.array(found_residual, float))
    return Evaluation(n_potential=candidate, n_trials=n_trials, rejected=rejected, found=found)
