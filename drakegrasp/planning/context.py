"""The planning context: what the planner works on (edge model, parameters, grasp points, grown object).

Built by :func:`drakegrasp.planning.planner.prepare`, read by every planner
implementation and kept by :class:`~drakegrasp.planning.result.PlanResult`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drakegrasp.config import PlannerParams
from drakegrasp.geometry.edges import EdgeModel
from drakegrasp.planning.grasp_points import GraspPointSet, GrownObject


@dataclass(frozen=True, eq=False)
class PlanningContext:
    model: EdgeModel
    params: PlannerParams
    points: GraspPointSet
    combinations: list
    grown: GrownObject
    false_minimum_offset: float
    """Step 3 test-point offset, metres (resolved from the params and the model)."""
    length_tolerance: float
    """Absolute length change (m) that counts as a stretch or shrink."""
    centre_of_mass: tuple = (0.0, 0.0)
    """Centroid (m, the model's frame) of the part's material, uniform density (step 4 "settled")."""
    radius_of_gyration: float = 0.0
    """Radius of gyration (m) of the material about its centroid: the length the settled model's
    tolerances and disturbances are measured in."""

    def n_potential(self) -> int:
        counts = self.points.counts()
        return int(sum(int(np.prod([counts[i] for i in combo], dtype=np.int64)) for combo in self.combinations))
