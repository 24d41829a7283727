"""Helpers shared by the core tests."""

from drakegrasp.config import PlannerParams
from drakegrasp.edges import edge_model_from_shape
from drakegrasp.examples import get_example

#: The numerical examples of hardware-and-parts.md plus the plate with holes.
SMALL_EXAMPLES = ("triangle", "square-1", "square-2", "square-3", "square-plain", "disc", "plate-holes")


def example_model(name: str, scale: float = 1.0):
    """(Example, analytic EdgeModel, PlannerParams with the example's own settings)."""
    ex = get_example(name, scale=scale)
    model = edge_model_from_shape(ex.shape, ex.spacing)
    params = PlannerParams(finger_radius=ex.finger_radius, path_displacement=ex.path_displacement,
                           n_fingers=ex.n_fingers)
    return ex, model, params
