"""The hand's interchangeable fingertips (hardware-and-parts.md): names, radii, and the radius
at which each meets a part's edge.

- ``grooved``: radius 3.3 mm, with a circumferential V-groove that captures a
  sheet-metal edge (sheet parts);
- ``plain``: a cylinder of radius 6.4 mm (cast or machined parts).
"""

from drakegrasp.hardware.hand import GROOVE_DEPTH

MM = 1e-3

#: Fingertip radii (m), by fingertip name.
FINGERTIP_RADIUS = {"grooved": 3.3 * MM, "plain": 6.4 * MM}
#: The fingertip names, grooved first.
FINGERTIPS = tuple(FINGERTIP_RADIUS)


def groove_contact_radius(tip_radius: float, groove_depth: float, kind: str, thickness: float) -> float:
    """Distance (m) from a fingertip's axis to a part's edge where they touch.

    A sheet (``kind`` ``"sheet"``, ``thickness`` t) centred in a 90-degree V-groove of depth
    ``groove_depth`` touches the groove's flanks at the root radius plus t/2 (3.05 mm for a
    1.5 mm sheet in the 3.3 mm tip with its 1 mm groove), not at the tip's radius; a solid
    part, or a tip without a groove (depth 0), touches at ``tip_radius``.
    """
    if kind == "sheet" and groove_depth > 0:
        return tip_radius - groove_depth + 0.5 * thickness
    return tip_radius


def contact_radius(fingertip: str, kind: str, thickness: float) -> float:
    """The hand's fingertip ``fingertip`` meeting a part of ``kind`` and ``thickness`` (m): the
    radius R_f the planner grows the part by (:func:`groove_contact_radius`)."""
    depth = GROOVE_DEPTH if fingertip == "grooved" else 0.0
    return groove_contact_radius(FINGERTIP_RADIUS[fingertip], depth, kind, thickness)
