"""How far the planner and the planar check agree over many grasps, and why they differ (pure data, no Drake).

:class:`Agreement` counts planner against simulation over a sample of
:class:`~drakegrasp.verification.verdict.VerifiedGrasp` (the 2 x 2 table, the disagreements, and
the rank correlation of the planner's lambda_mean with the measured stiffness); :func:`explain`
gives each disagreement a first reading from its metrics. ``to_dict()`` is the JSON of
``drakegrasp verify --sample``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from drakegrasp.verification.planar_params import PlanarCheckParams
from drakegrasp.verification.verdict import GraspGeometry, PLANNER_NOT_A_CANDIDATE, PlanarVerdict, VerifiedGrasp


@dataclass(frozen=True)
class Agreement:
    """Planner against simulation over a sample: the 2 x 2 counts, the disagreements (each with
    a reason read from its metrics), and Spearman's rank correlation between lambda_mean and
    the measured stiffness over the immobilizing grasps that were held."""

    immobilizing_held: int
    immobilizing_escaped: int
    rejected_held: int
    rejected_escaped: int
    disagreements: tuple[dict, ...] = ()
    stiffness_rank_correlation: Optional[float] = None
    stiffness_rank_p_value: Optional[float] = None
    n_correlated: int = 0

    @property
    def total(self) -> int:
        return self.immobilizing_held + self.immobilizing_escaped + self.rejected_held + self.rejected_escaped

    @property
    def rate(self) -> Optional[float]:
        """Fraction of grasps on which planner and simulation agree (None for an empty sample)."""
        return None if self.total == 0 else (self.immobilizing_held + self.rejected_escaped) / self.total

    def confusion_matrix(self) -> np.ndarray:
        """Rows: planner immobilizing, planner not; columns: held, escaped."""
        return np.array([[self.immobilizing_held, self.immobilizing_escaped],
                         [self.rejected_held, self.rejected_escaped]], dtype=int)

    @staticmethod
    def of(verified: Sequence[VerifiedGrasp], params: Optional[PlanarCheckParams] = None,
           ceva_tolerance: Optional[float] = None) -> "Agreement":
        counts = {"immobilizing_held": 0, "immobilizing_escaped": 0, "rejected_held": 0, "rejected_escaped": 0}
        disagreements, lam, stiff = [], [], []
        for v in verified:
            if v.simulation is None:
                continue
            key = ("immobilizing" if v.planner.immobilizing else "rejected") + \
                  ("_held" if v.simulation.held else "_escaped")
            counts[key] += 1
            if not v.agrees:
                disagreements.append({"label": v.label, "planner": v.planner.to_dict(),
                                      "simulation": _summary(v.simulation),
                                      "reason": explain(v, params, ceva_tolerance)})
            if v.planner.immobilizing and v.simulation.held and v.simulation.stiffness is not None \
                    and v.planner.lambda_mean is not None:
                lam.append(v.planner.lambda_mean)
                stiff.append(v.simulation.stiffness)
        rho = p = None
        if len(lam) >= 3 and len(set(lam)) > 1 and len(set(stiff)) > 1:
            from scipy.stats import spearmanr

            result = spearmanr(lam, stiff)
            rho, p = float(result.statistic), float(result.pvalue)
        return Agreement(**counts, disagreements=tuple(disagreements), stiffness_rank_correlation=rho,
                         stiffness_rank_p_value=p, n_correlated=len(lam))

    def to_dict(self) -> dict:
        return {"immobilizing_held": self.immobilizing_held, "immobilizing_escaped": self.immobilizing_escaped,
                "rejected_held": self.rejected_held, "rejected_escaped": self.rejected_escaped,
                "rate": self.rate, "n": self.total, "confusion_matrix": self.confusion_matrix().tolist(),
                "disagreements": list(self.disagreements),
                "stiffness_rank_correlation": self.stiffness_rank_correlation,
                "stiffness_rank_p_value": self.stiffness_rank_p_value, "n_correlated": self.n_correlated}


def _summary(v: PlanarVerdict) -> dict:
    """The metrics a reader of a disagreement needs first."""
    worst_d = max(v.disturbances, key=lambda d: d.peak_displacement, default=None)
    worst_r = max(v.disturbances, key=lambda d: d.peak_rotation, default=None)
    return {"verdict": v.verdict, "reasons": list(v.reasons), "settle": v.settle.to_dict(),
            "largest_displacement": None if worst_d is None else [worst_d.name, worst_d.peak_displacement],
            "largest_rotation": None if worst_r is None else [worst_r.name, worst_r.peak_rotation],
            "fingers_kept_contact": v.fingers_kept_contact, "stiffness": v.stiffness,
            "radius_of_gyration": v.scales.radius_of_gyration, "equilibrium_residual": v.scales.equilibrium_residual}


def normals_miss_distance(grasp: GraspGeometry) -> Optional[float]:
    """How far (m) the lines of action of three fingers' normals are from meeting in one point:
    the largest distance from where two of them cross to the third (inf if two are parallel;
    None unless there are three fingers). Ceva's relative residual measures the same defect,
    but badly conditioned where a side of the grasp runs nearly along a normal."""
    if len(grasp.contacts) != 3:
        return None
    c, n = np.asarray(grasp.contacts, float), np.asarray(grasp.normals, float)
    worst = 0.0
    for a, b, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        A = np.column_stack([n[a], -n[b]])
        if abs(np.linalg.det(A)) < 1e-12:
            return math.inf
        s = np.linalg.solve(A, c[b] - c[a])
        d = c[a] + s[0] * n[a] - c[k]
        worst = max(worst, abs(d[0] * n[k][1] - d[1] * n[k][0]))
    return float(worst)


def explain(v: VerifiedGrasp, params: Optional[PlanarCheckParams] = None,
            ceva_tolerance: Optional[float] = None) -> str:
    """A first reading of why planner and simulation disagree on ``v``, from its metrics."""
    s, pv = v.simulation, v.planner
    params = params or PlanarCheckParams()
    notes = []
    tau = ceva_tolerance
    if pv.ceva_residual is not None and tau is not None and abs(pv.ceva_residual - tau) < 0.25 * tau:
        notes.append(f"Ceva residual {pv.ceva_residual:.3f} is near the tolerance {tau:g}")
    if pv.immobilizing and not s.held:
        margins = []
        r_g = s.scales.radius_of_gyration
        for d in s.disturbances:
            if d.peak_rotation > params.max_rotation:
                margins.append(d.peak_rotation / params.max_rotation)
            if d.peak_displacement > params.max_displacement * r_g:
                margins.append(d.peak_displacement / (params.max_displacement * r_g))
        stuck = [d for d in s.disturbances if d.residual_displacement > params.max_release_displacement * r_g]
        lost = [d for d in s.disturbances if not d.kept_contact]
        if stuck:
            d = stuck[0]
            notes.append(f"{d.name} pushed the part into another pose ({d.residual_displacement * 1e3:.3g} mm, "
                         f"{d.residual_rotation:.3g} rad away after the release): second-order immobility is "
                         f"local, and this grasp's well is shallower than the load")
        elif lost:
            share = min(s.scales.preloads) / (sum(s.scales.preloads) / len(s.scales.preloads))
            notes.append(f"a finger lifted off under {lost[0].name}: the normals balance with one finger "
                         f"carrying {share:.0%} of the mean preload, which a 1 g load in the wrong direction "
                         f"undoes (the planner ranks geometry, not the force distribution)")
        elif margins and max(margins) < 2.0:
            notes.append(f"within {max(margins):.2f} times a threshold: a soft second-order grasp, not an escape")
        elif any(d.escaped for d in s.disturbances):
            notes.append("the part escaped: the planner's verdict does not hold in contact")
        if s.scales.equilibrium_residual > 0.05:
            notes.append(f"the normals balance only to {s.scales.equilibrium_residual:.2f} (settling must turn "
                         f"the part to where they meet)")
        notes.append("simulation: " + "; ".join(s.reasons[:3]))
    elif not pv.immobilizing and s.held:
        if pv.failed_step in ("step1", "step2"):
            notes.append(f"{pv.failed_step} found a motion within dg that keeps the sides' lengths, but the "
                         f"contact model resists it (a second-order tie the discrete test decides by rounding)")
        elif pv.failed_step == "step3":
            notes.append("step 3 (false local minimum) is a finite-motion test; the disturbances are small")
        elif pv.failed_step == "step4":
            miss = normals_miss_distance(v.grasp)
            where = "" if miss is None else f" (its normals miss meeting by {miss * 1e3:.2f} mm)"
            notes.append(f"step 4 rejected it{where}, yet settling found an equilibrium "
                         f"{s.settle.displacement * 1e3:.2f} mm and {s.settle.rotation:.3f} rad from the planned "
                         f"pose, within the settling thresholds: a near-tie of Ceva's tolerance")
        elif pv.verdict == PLANNER_NOT_A_CANDIDATE:
            notes.append(f"the planner never tries it ({pv.reason})")
        if pv.failed_step != "step4":
            notes.append(f"simulation held it: settle {s.settle.displacement * 1e3:.3g} mm, "
                         f"{s.settle.rotation:.3g} rad")
    return "; ".join(notes)



__all__ = ["Agreement", "explain", "normals_miss_distance"]
