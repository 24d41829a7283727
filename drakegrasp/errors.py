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


class RunsLostError(DrakeGraspError):
    """Some runs of a suite were lost with their workers (a crashed or killed process, a cluster
    going away): their rows are missing, and a resumed run makes them. ``lost`` counts them;
    ``report`` is the report of the rows that were written (None where the folder was left as
    it was because not one run came back)."""

    def __init__(self, message: str, lost: int, report=None):
        super().__init__(message)
        self.lost, self.report = lost, report


#: Longest text of a bad value quoted whole in a message; a longer one is shortened (its start and
#: its length), so that a 5000-digit number is still one readable line.
MAX_QUOTED_CHARS = 40
#: The same for a file name (as long as a path may be on Linux, PATH_MAX).
MAX_QUOTED_PATH = 4096


def quoted(value, limit: int = MAX_QUOTED_CHARS) -> str:
    """``repr`` of a bad value for a message, shortened past ``limit`` characters (an integer too
    long for Python to print, beyond 4300 digits, is described by its size)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 3 * limit:
        return f"an integer of about {int(abs(value).bit_length() * 0.30103) + 1} digits"
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit - 10]}... ({len(value) if isinstance(value, str) else len(text)} characters)"


def quoted_path(value) -> str:
    """A file name as a message quotes it: whole, unless longer than any path can be."""
    return quoted(value, MAX_QUOTED_PATH)
