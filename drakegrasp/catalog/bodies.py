"""The 3D body of every catalog shape, as vertical prisms (numbers and shapely only).

A real part has its own build (:meth:`~drakegrasp.catalog.parts.PartSpec.prisms`:
slabs per height level and walls between them); every other example is its
outline extruded to the example's height, in aluminium plate.
"""

from __future__ import annotations

import functools

from drakegrasp.catalog import get_example, is_real_part
from drakegrasp.catalog.parts import BODY_CHORD_ERROR_FRACTION, PARTS, prisms_of

#: Density (kg/m^3) of the extruded examples (aluminium plate).
EXAMPLE_DENSITY = 2700.0


#: Chord error of the arcs of the parts' collision meshes, as a fraction of the radius: coarser
#: than the visual mesh's (BODY_CHORD_ERROR_FRACTION, which the palm camera needs), at most
#: 45 um off on the largest bay and 5 um on a 5 mm hole, a third of the faces (part1: 3,112
#: against 9,444), and the simulated execution of part1 takes 37 s instead of 62.
COLLISION_CHORD_ERROR_FRACTION = 1e-3


@functools.lru_cache(maxsize=None)
def part_prisms(name: str, chord_error_fraction: float = BODY_CHORD_ERROR_FRACTION) -> tuple[tuple, float]:
    """The 3D body of a catalog shape as prisms (m, in P), arcs polygonized to
    ``chord_error_fraction`` of their radius, and its density (kg/m^3) (computed once)."""
    if is_real_part(name):
        spec = PARTS[name]
        return tuple(spec.prisms(chord_error_fraction)), spec.density
    example = get_example(name)
    return tuple(prisms_of(example.shape.polygon(chord_error_fraction), 0.0, example.height)), EXAMPLE_DENSITY


def top_height_at(name: str, p_P) -> float:
    """Height (m) of the highest top surface of catalog shape ``name`` above the point p_P (x, y in P),
    0 off the part (the table)."""
    import shapely

    prisms, _ = part_prisms(name)
    x, y = float(p_P[0]), float(p_P[1])
    return max((p.z_top for p in prisms if shapely.contains_xy(p.footprint, x, y)), default=0.0)
