"""What execution knows of the hardware and the part, from the hardware data and the catalog."""

from __future__ import annotations

from typing import Optional

from drakegrasp.catalog import PARTS
from drakegrasp.execution.params import Fingertip, PartFacts
from drakegrasp.hardware import hand
from drakegrasp.hardware.fingertips import FINGERTIP_RADIUS
from drakegrasp.hardware.table import PART_FRICTION


def fingertip_of(name: str) -> Fingertip:
    """The hand's fingertip ``name`` (``grooved`` or ``plain``) as execution sees it."""
    grooved = name == "grooved"
    return Fingertip(name, FINGERTIP_RADIUS[name], hand.FINGERTIP_LENGTH,
                     hand.GROOVE_CENTER_HEIGHT if grooved else 0.0, hand.GROOVE_DEPTH if grooved else 0.0)


def combined_friction(fingertip: str, fingertip_friction: Optional[float] = None) -> float:
    """The Coulomb friction between ``fingertip`` and a part (Drake's rule: 2 a b / (a + b)), the
    fingertip's coefficient ``fingertip_friction`` where given, else the hardware's."""
    a = hand.FINGERTIP_FRICTION[fingertip] if fingertip_friction is None else fingertip_friction
    b = PART_FRICTION
    return 2 * a * b / (a + b) if a + b > 0 else 0.0


def part_facts(part: str, mass: float, fingertip: str, top: float,
               fingertip_friction: Optional[float] = None) -> PartFacts:
    """The part's kind and thickness from the catalog (a built-in example is a solid plate), its
    mass (kg), the friction with ``fingertip`` (of coefficient ``fingertip_friction`` where
    given), the estimate of its top's height (m), and the friction of the hardware's fingertip."""
    spec = PARTS.get(part)
    kind = spec.kind if spec is not None else "solid"
    return PartFacts(kind, spec.thickness if spec is not None else 0.0, mass,
                     combined_friction(fingertip, fingertip_friction), top, combined_friction(fingertip))
