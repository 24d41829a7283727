"""The hand's interchangeable fingertips (hardware-and-parts.md): names and radii.

- ``grooved``: radius 3.3 mm, with a circumferential V-groove that captures a
  sheet-metal edge (sheet parts);
- ``plain``: a cylinder of radius 6.4 mm (cast or machined parts).
"""

MM = 1e-3

#: Fingertip radii (m), by fingertip name.
FINGERTIP_RADIUS = {"grooved": 3.3 * MM, "plain": 6.4 * MM}
#: The fingertip names, grooved first.
FINGERTIPS = tuple(FINGERTIP_RADIUS)
