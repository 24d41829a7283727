"""Plain planar geometry: analytic shapes (lines and arcs), the edge model, triangle meshes.

- :mod:`.shapes`: :class:`~.shapes.Shape` (outside loop and holes of
  :class:`~.shapes.Line` and :class:`~.shapes.Arc`), in metres, in P;
- :mod:`.edges`: :class:`~.edges.EdgeModel`, the segments and points that
  vision produces and planning consumes;
- :mod:`.mesh`: triangle meshes of prisms (the parts' 3D bodies) and their
  mass properties.
"""
