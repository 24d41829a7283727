"""The one owner of the settings a part is planned with: finger radius, edge point spacing, dg
and finger count, for a catalog shape held by a given fingertip and for an outline drawing.

Every path that plans a part (``plan --example``, ``plan --scene``, ``execute``, ``verify``,
suites and benchmarks) takes its defaults from :func:`grasp_settings` or
:func:`outline_settings`, so that they plan alike. The planner's R_f is the radius at which the
fingertip meets the part's edge (:func:`~drakegrasp.hardware.fingertips.contact_radius`): 3.05 mm
for a 1.5 mm sheet in the grooved 3.3 mm tip, the tip's radius on a solid part. A built-in
numerical example keeps the R_f of the paper's example. Pure data: no pydrake.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from drakegrasp.catalog.parts import PART_PATH_DISPLACEMENT, PART_SPACING, PARTS
from drakegrasp.errors import InvalidParameterError
from drakegrasp.hardware.fingertips import FINGERTIP_RADIUS, contact_radius

#: The fingertip a cell holding a built-in numerical example uses, and that outline drawings
#: are planned for.
EXAMPLE_FINGERTIP = "grooved"
#: The part kind an outline drawing is assumed to be (its fingertip touches at its radius).
OUTLINE_KIND = "solid"


@dataclass(frozen=True)
class GraspSettings:
    """What a part is planned with (lengths in m): ``finger_radius`` the planner's R_f (the
    radius at which the fingertip meets the edge), ``spacing`` the edge point spacing s,
    ``path_displacement`` dg."""

    finger_radius: float
    spacing: float
    path_displacement: float
    n_fingers: int


def _fingertip(name: Optional[str], default: str) -> str:
    if name is None:
        return default
    if name not in FINGERTIP_RADIUS:
        raise InvalidParameterError(f"fingertip must be one of {', '.join(FINGERTIP_RADIUS)}, got {name!r}")
    return name


def default_fingertip(name: str) -> str:
    """The fingertip that a cell holding catalog shape ``name`` uses by default."""
    return PARTS[name].fingertip if name in PARTS else EXAMPLE_FINGERTIP


def grasp_settings(name: str, fingertip: Optional[str] = None, scale: float = 1.0) -> GraspSettings:
    """The settings of catalog shape ``name`` (scaled by ``scale``) held by ``fingertip`` (its
    default where None): a real part's own s, dg and finger count with the fingertip's contact
    radius; a numerical example's own settings."""
    from drakegrasp.catalog import get_example

    example = get_example(name, scale=scale)
    spec = PARTS.get(name)
    if spec is None:
        _fingertip(fingertip, EXAMPLE_FINGERTIP)  # a bad name is refused here too
        return GraspSettings(example.finger_radius, example.spacing, example.path_displacement, example.n_fingers)
    tip = _fingertip(fingertip, spec.fingertip)
    return GraspSettings(contact_radius(tip, spec.kind, spec.thickness) * scale, example.spacing,
                         example.path_displacement, example.n_fingers)


def outline_settings(fingertip: str = EXAMPLE_FINGERTIP) -> GraspSettings:
    """The settings an outline drawing is planned with unless flags say otherwise: the real
    parts' s = 0.8 mm and dg = 1.6 mm, and the radius of ``fingertip`` on a solid part
    (3.3 mm for the grooved tip)."""
    tip = _fingertip(fingertip, EXAMPLE_FINGERTIP)
    return GraspSettings(contact_radius(tip, OUTLINE_KIND, 0.0), PART_SPACING, PART_PATH_DISPLACEMENT, 3)
