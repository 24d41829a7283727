"""The real parts of the cell: two stamped sheet-metal parts and a cast housing.

Outlines are analytic (:class:`~drakegrasp.geometry.shapes.Line` and
:class:`~drakegrasp.geometry.shapes.Arc`), in metres, in the part frame P: origin near
the middle of the part's bounding box, x along its length, y across, z up
from the table top on which the part rests. They follow
../docs/hardware-and-parts.md:

- ``part1``, ``part2``: stamped sheet, 1.5 mm thick, about 280 x 180 mm, holes
  of radius 2 mm (smaller than the grooved fingertip) to 15 mm, concave bays of
  radius 20 to 30 mm along the perimeter, three height levels each.
  The lowest level is an interior panel that rests on the table; the perimeter
  lies on raised levels, so that a grooved fingertip can reach every outside
  edge and the edge height differs from one grasp point to another.
- ``part3``: a cast aluminium pump housing, solid, 40 mm high, lobed outline
  with concave bays, bolt holes all of radius 2.5 to 3 mm (smaller than the
  6.4 mm plain fingertip).

Every bay's radius is at most 30 mm, well below 50 edge point spacings
(40 mm at s = 0.8 mm), the radius under which the vision stage calls a curve
concave by default, so a plan from the camera and a plan from the outline
see the same concave segments.

A part's 3D body is a union of vertical prisms (:meth:`PartSpec.prisms`):
one slab per height level and one thin wall where two levels meet. The union
of the prisms' footprints is the outline, so a top-down image of the body
shows exactly the planner's shape. :mod:`drakegrasp.catalog` lists every part
as a built-in example too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional, Sequence

from drakegrasp.errors import InvalidParameterError, UnknownExampleError
from drakegrasp.catalog.example import Example
from drakegrasp.hardware.fingertips import FINGERTIP_RADIUS, contact_radius
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop

MM = 1e-3

#: Planner settings used on the real parts (hardware-and-parts.md).
PART_SPACING = 0.8 * MM
PART_PATH_DISPLACEMENT = 1.6 * MM
#: Pixel footprint (m) used when a part is rendered to a synthetic top-down image.
PART_RENDER_PIXEL_SIZE = 0.25 * MM
#: Densities (kg/m^3): sheet steel and cast aluminium.
STEEL_DENSITY = 7850.0
ALUMINIUM_DENSITY = 2700.0
#: Chord error of polygonized arcs in the 3D body, as a fraction of the arc
#: radius (1e-4: 222 vertices per circle, facets of 0.85 mm on a 30 mm bay).
#: Facets must not be much longer than the edge point spacing s, or the palm
#: camera sees a polygon whose vertices the curvature estimate takes for corners.
BODY_CHORD_ERROR_FRACTION = 1e-4
#: Pieces of a prism decomposition smaller than this area (m^2) are dropped
#: (slivers left by polygon set operations).
MIN_PRISM_AREA = 1e-9


@dataclass(frozen=True)
class HeightLevel:
    """One height level of a part: a region of the outline and the height of its top surface.

    ``region`` is a polygon (vertices in P, metres); the level covers the part's
    material inside it. ``None`` means the whole outline (the base level, listed
    first). Later levels cut their region out of earlier ones. ``z_top`` is the
    height of the level's top surface above the table (m).
    """

    name: str
    z_top: float
    region: Optional[tuple[tuple[float, float], ...]] = None


@dataclass(frozen=True)
class Prism:
    """A vertical prism of material: a shapely footprint in P between two heights (m)."""

    footprint: object  # shapely Polygon
    z_bottom: float
    z_top: float


@dataclass(frozen=True)
class PartSpec:
    """A real part: outline, 3D build, material, default fingertip and planner settings.

    Lengths in metres. ``thickness`` is the sheet thickness of a ``"sheet"``
    part; a ``"solid"`` part is its outline extruded from the table to its one
    level's ``z_top``. ``fingertip`` names the fingertip the part's scenarios use
    by default, which sets ``finger_radius``: the radius at which that fingertip meets the
    part's edge (:func:`~drakegrasp.hardware.fingertips.contact_radius`), which the planner
    grows the part by.
    """

    name: str
    shape: Shape
    description: str
    kind: str
    thickness: float
    levels: tuple[HeightLevel, ...]
    fingertip: str
    density: float
    spacing: float = PART_SPACING
    path_displacement: float = PART_PATH_DISPLACEMENT
    n_fingers: int = 3
    render_pixel_size: float = PART_RENDER_PIXEL_SIZE
    finger_radius: float = field(init=False)

    def __post_init__(self):
        if self.kind not in ("sheet", "solid"):
            raise InvalidParameterError(f"part kind must be 'sheet' or 'solid', got {self.kind!r}")
        if self.fingertip not in FINGERTIP_RADIUS:
            raise InvalidParameterError(f"fingertip must be one of {sorted(FINGERTIP_RADIUS)}, "
                                        f"got {self.fingertip!r}")
        if not self.levels or self.levels[0].region is not None:
            raise InvalidParameterError(f"{self.name}: the first level must cover the whole outline")
        object.__setattr__(self, "finger_radius", contact_radius(self.fingertip, self.kind, self.thickness))

    @property
    def height(self) -> float:
        """Height of the highest top surface above the table (m)."""
        return max(level.z_top for level in self.levels)

    def level_cells(self, chord_error_fraction: float = BODY_CHORD_ERROR_FRACTION) -> list[tuple[HeightLevel, object]]:
        """Each level with the part of the material it covers (a shapely geometry)."""
        import shapely

        material = self.shape.polygon(chord_error_fraction)
        cells = [material]
        for level in self.levels[1:]:
            region = shapely.Polygon(level.region)
            cell = material.intersection(region)
            cells = [c.difference(region) for c in cells] + [cell]
        return list(zip(self.levels, cells))

    def prisms(self, chord_error_fraction: float = BODY_CHORD_ERROR_FRACTION) -> list[Prism]:
        """The 3D body as disjoint vertical prisms (slabs and the walls between levels), its arcs
        polygonized to ``chord_error_fraction`` of their radius.

        A sheet level is a slab ``thickness`` thick under its top surface; where
        two levels meet, a wall ``thickness`` wide, cut from the lower level's
        slab along the common border, joins the two. A solid part is one prism
        from the table to its top.
        """
        if self.kind == "solid":
            return prisms_of(self.shape.polygon(chord_error_fraction), 0.0, self.height)
        cells = self.level_cells(chord_error_fraction)
        slabs = [cell for _, cell in cells]
        walls: list[tuple[object, float, float]] = []
        for i, (level_i, _) in enumerate(cells):
            for j, (level_j, _) in enumerate(cells):
                if level_i.z_top >= level_j.z_top:
                    continue
                band = slabs[j].buffer(self.thickness, join_style="mitre")
                wall = slabs[i].intersection(band)
                if wall.area < MIN_PRISM_AREA:
                    continue
                slabs[i] = slabs[i].difference(band)
                walls.append((wall, level_i.z_top - self.thickness, level_j.z_top))
        prisms = []
        for (level, _), slab in zip(cells, slabs):
            prisms += prisms_of(slab, level.z_top - self.thickness, level.z_top)
        for wall, z0, z1 in walls:
            prisms += prisms_of(wall, z0, z1)
        return prisms

    def volume(self) -> float:
        """Volume of the 3D body (m^3)."""
        return sum(p.footprint.area * (p.z_top - p.z_bottom) for p in self.prisms())

    def example(self) -> Example:
        """The part as a built-in example (planner settings of the real parts)."""
        return Example(self.name, self.shape, self.description, spacing=self.spacing,
                       path_displacement=self.path_displacement, finger_radius=self.finger_radius,
                       n_fingers=self.n_fingers, height=self.height,
                       render_pixel_size=self.render_pixel_size)


def prisms_of(geometry, z_bottom: float, z_top: float) -> list[Prism]:
    """The polygons of a shapely geometry as prisms, slivers dropped, in a fixed order."""
    polygons = [g for g in getattr(geometry, "geoms", [geometry]) if g.geom_type == "Polygon"]
    polygons = [p for p in polygons if p.area >= MIN_PRISM_AREA]
    polygons.sort(key=lambda p: (round(p.centroid.x, 9), round(p.centroid.y, 9)))
    return [Prism(p, z_bottom, z_top) for p in polygons]


# --- outline construction -------------------------------------------------


@dataclass(frozen=True)
class Bay:
    """A concave circular bay cut into one side of an outline polygon.

    ``side`` indexes the side from vertex ``side`` to vertex ``side + 1``;
    ``at`` is the position of the bay's middle along that side (fraction 0..1);
    ``radius`` and ``depth`` (m) size the circle and how far it cuts into the material.
    """

    side: int
    at: float
    radius: float
    depth: float


def _unit(v):
    n = math.hypot(v[0], v[1])
    return (v[0] / n, v[1] / n)


def _bay_arc(foot, direction, radius: float, depth: float) -> tuple[Arc, tuple, tuple]:
    """The arc of a bay centred at ``foot`` on a side travelled along ``direction``.

    The material lies to the left of the direction of travel; the circle's
    centre lies outside, ``radius - depth`` from the side. Returns the arc and
    its entry and exit points on the side.
    """
    left = (-direction[1], direction[0])
    h = radius - depth
    c = math.sqrt(radius * radius - h * h)
    center = (foot[0] - h * left[0], foot[1] - h * left[1])
    entry = (foot[0] - c * direction[0], foot[1] - c * direction[1])
    exit_ = (foot[0] + c * direction[0], foot[1] + c * direction[1])
    start = math.atan2(entry[1] - center[1], entry[0] - center[0])
    return Arc(center, radius, start, -2.0 * math.atan2(c, h)), entry, exit_


def _fillet(prev_vertex, vertex, next_vertex, radius: float):
    """Tangent points and arc of a fillet of ``radius`` rounding ``vertex``."""
    d_in = _unit((vertex[0] - prev_vertex[0], vertex[1] - prev_vertex[1]))
    d_out = _unit((next_vertex[0] - vertex[0], next_vertex[1] - vertex[1]))
    turn = math.atan2(d_in[0] * d_out[1] - d_in[1] * d_out[0], d_in[0] * d_out[0] + d_in[1] * d_out[1])
    reach = radius * math.tan(abs(turn) / 2.0)
    t1 = (vertex[0] - reach * d_in[0], vertex[1] - reach * d_in[1])
    t2 = (vertex[0] + reach * d_out[0], vertex[1] + reach * d_out[1])
    side = 1.0 if turn > 0 else -1.0
    center = (t1[0] - side * radius * d_in[1], t1[1] + side * radius * d_in[0])
    start = math.atan2(t1[1] - center[1], t1[0] - center[0])
    return t1, Arc(center, radius, start, turn), t2


def filleted_outline(vertices: Sequence[tuple[float, float]], fillet: float,
                     bays: Sequence[Bay] = ()) -> tuple:
    """A closed loop: a counter-clockwise polygon with rounded corners and bays cut into its sides.

    Every corner is rounded with radius ``fillet`` (m); each :class:`Bay` must
    lie between the fillets of its side.
    """
    n = len(vertices)
    corners = [_fillet(vertices[i - 1], vertices[i], vertices[(i + 1) % n], fillet) for i in range(n)]
    loop: list = []
    for i in range(n):
        _, arc, side_start = corners[i]
        side_end = corners[(i + 1) % n][0]
        loop.append(arc)
        p0, p1 = vertices[i], vertices[(i + 1) % n]
        direction = _unit((p1[0] - p0[0], p1[1] - p0[1]))
        cursor = side_start
        for bay in sorted((b for b in bays if b.side == i), key=lambda b: b.at):
            foot = (p0[0] + bay.at * (p1[0] - p0[0]), p0[1] + bay.at * (p1[1] - p0[1]))
            bay_arc, entry, exit_ = _bay_arc(foot, direction, bay.radius, bay.depth)
            loop += [Line(cursor, entry), bay_arc]
            cursor = exit_
        loop.append(Line(cursor, side_end))
    # Close exactly: each primitive starts where the previous one ends.
    return tuple(loop)


def _rect(x0: float, y0: float, x1: float, y1: float) -> tuple[tuple[float, float], ...]:
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


def _holes(*circles: tuple[float, float, float]) -> tuple:
    """Hole loops from (x, y, radius) triples in millimetres."""
    return tuple(circle_loop((x * MM, y * MM), r * MM) for x, y, r in circles)


def _mm(points):
    return [(x * MM, y * MM) for x, y in points]


# --- the parts ------------------------------------------------------------

SHEET_THICKNESS = 1.5 * MM


def _part1() -> PartSpec:
    outline = filleted_outline(
        _mm([(-140, -90), (140, -90), (140, 60), (110, 90), (-140, 90)]), 12 * MM,
        [Bay(0, (100 - 0) / 280, 30 * MM, 18 * MM),  # bottom, centred at x = -40 mm
         Bay(1, 0.5, 28 * MM, 12 * MM),              # right end, in the raised tab
         Bay(3, 90 / 250, 30 * MM, 18 * MM),         # top, centred at x = 20 mm
         Bay(4, 0.5, 25 * MM, 15 * MM)])             # left end, centred at y = 0
    holes = _holes((78, 0, 15), (-102, -45, 12), (122, 40, 8), (-105, 50, 5), (20, -65, 4),
                   (70, 65, 3), (-125, 75, 2.5), (-115, -72, 2))
    shape = Shape("part1", outline, holes)
    levels = (HeightLevel("flange", 12 * MM),
              HeightLevel("dish", SHEET_THICKNESS, tuple(_mm(_rect(-70, -40, 50, 40)))),
              HeightLevel("tab", 24 * MM, tuple(_mm(_rect(105, -100, 150, 100)))))
    return PartSpec("part1", shape, "stamped sheet, 280 x 180 mm, 8 holes r 2-15 mm, 4 bays, "
                    "3 levels (dish on the table, flange at 12 mm, tab at 24 mm)",
                    "sheet", SHEET_THICKNESS, levels, "grooved", STEEL_DENSITY)


def _part2() -> PartSpec:
    outline = filleted_outline(
        _mm([(-135, -85), (135, -85), (135, 30), (60, 85), (-135, 85)]), 12 * MM,
        [Bay(0, 75 / 270, 30 * MM, 15 * MM),   # bottom, x = -60 mm
         Bay(0, 185 / 270, 20 * MM, 12 * MM),  # bottom, x = 50 mm
         Bay(2, 0.5, 25 * MM, 10 * MM),        # chamfered corner
         Bay(3, 80 / 195, 30 * MM, 15 * MM),   # top, x = -20 mm
         Bay(4, 75 / 170, 30 * MM, 18 * MM)])  # left end, y = 10 mm
    holes = _holes((-35, 0, 10), (115, -45, 14), (0, 35, 6), (-115, -60, 6), (40, 20, 3),
                   (-120, 70, 2.5), (110, 0, 2))
    shape = Shape("part2", outline, holes)
    levels = (HeightLevel("rim", 8 * MM),
              HeightLevel("pan", SHEET_THICKNESS, tuple(_mm(_rect(-95, -50, 95, 50)))),
              HeightLevel("boss", 30 * MM, tuple(_mm(_rect(-60, -25, -10, 25)))))
    return PartSpec("part2", shape, "stamped sheet, 270 x 170 mm, 7 holes r 2-14 mm, 5 bays, "
                    "3 levels (pan on the table, rim at 8 mm, boss at 30 mm)",
                    "sheet", SHEET_THICKNESS, levels, "grooved", STEEL_DENSITY)


def _part3() -> PartSpec:
    height = 40 * MM
    outline = filleted_outline(
        _mm([(-140, -90), (140, -90), (140, 90), (-140, 90)]), 25 * MM,
        [Bay(0, 85 / 280, 30 * MM, 20 * MM), Bay(0, 195 / 280, 30 * MM, 20 * MM),
         Bay(1, 0.5, 28 * MM, 18 * MM),
         Bay(2, 85 / 280, 30 * MM, 20 * MM), Bay(2, 195 / 280, 30 * MM, 20 * MM),
         Bay(3, 0.5, 28 * MM, 18 * MM)])
    holes = _holes((115, 65, 2.75), (-115, 65, 2.75), (-115, -65, 2.75), (115, -65, 2.75),
                   (0, 78, 3.0), (0, -78, 3.0), (130, 40, 2.5), (-130, -40, 2.5))
    shape = Shape("part3", outline, holes)
    return PartSpec("part3", shape, "cast pump housing, 280 x 180 x 40 mm, 6 lobes, "
                    "8 bolt holes r 2.5-3 mm", "solid", height, (HeightLevel("top", height),),
                    "plain", ALUMINIUM_DENSITY)


_BUILDERS = {"part1": _part1, "part2": _part2, "part3": _part3}

#: Every real part, by name.
PARTS: dict[str, PartSpec] = {name: build() for name, build in _BUILDERS.items()}


def get_part(name: str) -> PartSpec:
    """The real part ``name`` (``part1``, ``part2`` or ``part3``)."""
    if name not in PARTS:
        raise UnknownExampleError(f"unknown part {name!r}; known: {', '.join(PARTS)}")
    return PARTS[name]

