"""The 3D body of every catalog shape, as vertical prisms (numbers and shapely only).

A real part has its own build (:meth:`~drakegrasp.catalog.parts.PartSpec.prisms`:
slabs per height level and walls between them); every other example is its
outline extruded to the example's height, in aluminium plate.
"""

from __future__ import annotations

from drakegrasp.catalog import get_example, is_real_part
from drakegrasp.catalog.parts import BODY_CHORD_ERROR_FRACTION, PARTS, prisms_of

#: Density (kg/m^3) of the extruded examples (aluminium plate).
EXAMPLE_DENSITY = 2700.0


def part_prisms(name: str) -> tuple[list, float]:
    """The 3D body of a catalog shape as prisms (m, in P), and its density (kg/m^3)."""
    if is_real_part(name):
        spec = PARTS[name]
        return spec.prisms(), spec.density
    example = get_example(name)
    return prisms_of(example.shape.polygon(BODY_CHORD_ERROR_FRACTION), 0.0, example.height), EXAMPLE_DENSITY
