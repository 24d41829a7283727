"""A plan checked in the planar contact check against the planner's verdict: ``verify`` from Python.

:func:`verify_planar` plans an input (or takes its plan), chooses the grasps to check (the best,
a rank, hand-made contacts or a sample), checks each in the planar check without friction and,
beside it, with the fingertips' friction, and returns a :class:`PlanarReport` whose ``to_dict()``
is ``drakegrasp verify --json``'s object. A grasp that no try of the contact solver can simulate
is reported as not simulated, with its reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Optional

from drakegrasp.verification.agreement import Agreement
from drakegrasp.verification.planar_params import FINGERTIP_FRICTION, PlanarCheckParams
from drakegrasp.verification.verdict import NOT_SIMULATED, NotSimulated, VerifiedGrasp


@dataclass
class PlanarReport:
    """What ``verify`` found: the plan, the body checked, each grasp's verdicts, the grasps that
    could not be simulated, the agreement over a sample (None otherwise) and the timings (s)."""

    part: str
    frame: str
    result: object
    body: object
    check: object
    check_params: PlanarCheckParams
    verified: list
    not_simulated: list = field(default_factory=list)
    agreement: Optional[Agreement] = None
    timings_s: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        r = self.result
        out = {"part": self.part, "frame": self.frame, "check": "planar",
               "plan": {"n_potential": r.n_potential, "n_immobilizing": r.n_immobilizing,
                        "rejected": dict(r.rejected), "message": r.message},
               "body": {"source": self.body.source, "density": self.body.density, "mass": self.check.mass,
                        "radius_of_gyration": self.check.radius_of_gyration},
               "check_params": self.check_params.to_dict(),
               "verdicts": [v.to_dict() for v in self.verified]}
        if self.not_simulated:
            out["not_simulated"] = list(self.not_simulated)
        if self.agreement is not None:
            out["agreement"] = self.agreement.to_dict()
        out["timings_s"] = dict(self.timings_s)
        return out


def verify_planar(inp, name: str, *, result=None, contacts=None, sample: Optional[int] = None,
                  rank: Optional[int] = None, seed: int = 0, density: Optional[float] = None,
                  with_friction: float = FINGERTIP_FRICTION, planner: str = "fast") -> PlanarReport:
    """Check the grasps of ``inp`` (a :class:`~drakegrasp.inputs.PlanningInput`) chosen by
    ``contacts`` (X1 Y1 ... in the model's frame, m), ``sample`` K, ``rank`` K or the best (the
    default); ``with_friction`` 0 skips the check with friction. ``result``: the plan of ``inp``
    if it was planned already."""
    from drakegrasp.planning import plan
    from drakegrasp.sim.planar_check import PlanarCheck, part_body
    from drakegrasp.verification.selection import select_grasps

    t_start = time.perf_counter()
    timings = {"vision" if inp.vision_params is not None else "edge_model": inp.seconds}
    t = time.perf_counter()
    result = result if result is not None else plan(inp.model, inp.planner_params, planner=planner)
    timings["planning"] = time.perf_counter() - t
    t = time.perf_counter()
    chosen = select_grasps(result, contacts=contacts, n_sample=sample, rank=rank, seed=seed)
    timings["selection"] = time.perf_counter() - t
    t = time.perf_counter()
    check_params = PlanarCheckParams(density=density)
    params = inp.planner_params
    body = part_body(inp.model, inp.example, check_params)
    check = PlanarCheck(body, params.finger_radius, params.n_fingers, check_params)
    rough = None
    if with_friction > 0:
        rough = PlanarCheck(body, params.finger_radius, params.n_fingers,
                            replace(check_params, fingertip_friction=with_friction))
    timings["build"] = time.perf_counter() - t
    verified, failures = [], []
    for label, geometry, verdict in chosen:
        try:
            frictionless = check.check(geometry)
            verified.append(VerifiedGrasp(label, geometry, verdict, frictionless,
                                          None if rough is None else rough.check(geometry)))
        except NotSimulated as error:  # every try of the contact solver gave up on it: say so, go on
            failures.append({"label": label, "verdict": NOT_SIMULATED, "reason": str(error)})
    timings["checks"] = [v.simulation.wall_time_s for v in verified]
    timings["total"] = time.perf_counter() - t_start
    agreement = Agreement.of(verified, check_params, params.ceva_tolerance) if sample is not None else None
    return PlanarReport(name, inp.model.frame, result, body, check, check_params, verified, failures, agreement,
                        timings)
