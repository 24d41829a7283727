"""The error hierarchy of drakegrasp.

Every error raised at the public boundary derives from :class:`DrakeGraspError`
and names the offending value in its message. The CLI turns any of them into
one line on stderr and exit status 2. "No immobilizing grasp exists" is not an
error: it is a :class:`drakegrasp.planning.result.PlanResult` with ``best=None``.
"""


class DrakeGraspError(Exception):
    """Base class of every error drakegrasp raises on purpose."""


class InvalidParameterError(DrakeGraspError, ValueError):
    """A parameter is out of its range (a non-positive length, too few fingers...)."""


class ImageError(DrakeGraspError):
    """An image could not be read, or holds no part that can be segmented."""


class UnknownExampleError(DrakeGraspError, KeyError):
    """A built-in example or scene name that does not exist."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ModelFileError(DrakeGraspError):
    """A model, directives or scenario file of the cell is missing, broken or inconsistent."""


class InvalidShapeError(InvalidParameterError):
    """A shape's geometry is not a valid part: an open or self-intersecting loop, a
    non-finite number, a zero-length side, a hole outside the part or touching another."""


class OutlineFileError(DrakeGraspError):
    """An outline file (DXF or SVG) cannot be read or holds no usable closed outline."""
