"""Whether the arm's paths are clear: the hand against the table and the part along a path of postures.

:func:`path_collisions` samples a path of arm postures (:func:`straight_path` in joint space) and
reports where the hand comes within a clearance of the table or the part, from the signed
distances of the station's query object, before any of it is simulated.
"""

from __future__ import annotations

import numpy as np

#: Clearance (m) the hand keeps from the table and the part along the arm's paths, and the
#: postures checked along each path.
ARM_PATH_CLEARANCE = 5e-3
ARM_PATH_SAMPLES = 25


def path_collisions(station, q_arms, q_hand, skip_tips_on_part: bool = False,
                    clearance: float = None) -> list[str]:
    """Where a path of arm postures (rows, rad) with the fingers at ``q_hand`` brings the hand
    within ``clearance`` (m; default ARM_PATH_CLEARANCE) of the table or the part, by signed
    distances from the query object (meshes count as their convex hulls there: conservative)."""
    clearance = ARM_PATH_CLEARANCE if clearance is None else clearance
    cell = station.cell
    plant, inspector = cell.plant, cell.scene_graph.model_inspector()
    context = station.CreateDefaultContext()
    plant_context = station.plant_context(context)
    hand_ids = {g for i in plant.GetBodyIndices(cell.hand) for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))}
    tip_ids = {g for i in range(1, 4) for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"finger{i}", cell.hand))}
    table_ids = {g for i in plant.GetBodyIndices(cell.table) for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))}
    part_ids = set(plant.GetCollisionGeometriesForBody(cell.part_body))
    plant.SetPositions(plant_context, cell.hand, q_hand)
    found = []
    for k, q in enumerate(q_arms):
        plant.SetPositions(plant_context, cell.arm, q)
        query = station.GetOutputPort("query_object").Eval(context)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(clearance):
            ids = {pair.id_A, pair.id_B}
            if not ids & hand_ids or not ids & (table_ids | part_ids) or pair.distance >= clearance:
                continue
            if skip_tips_on_part and ids & tip_ids and ids & part_ids:
                continue
            names = " and ".join(sorted(inspector.GetName(g) for g in ids))
            found.append(f"{names} {pair.distance * 1e3:.1f} mm apart at sample {k} of {len(q_arms)}")
    return found


def straight_path(q_from, q_to, count: int = None) -> np.ndarray:
    """``count`` (default ARM_PATH_SAMPLES) arm postures evenly from ``q_from`` to ``q_to``, both included."""
    count = count or ARM_PATH_SAMPLES
    return np.array([q_from + s * (q_to - q_from) for s in np.linspace(0.0, 1.0, count)])
