"""Process heap settings for array-heavy planning.

numpy allocates a fresh array for every intermediate result. glibc's malloc
serves blocks above its mmap threshold (128 KB at start, adapting) with fresh
page mappings, and hands memory freed at the top of the heap back to the
system once more than its trim threshold is free; either way the next
temporary of that size is faulted in again, page by page. In the planner's
larger cases that is 10 to 20 % of the time (bench-1m: about 10 ms against
9 ms). :func:`keep_freed_memory` raises both thresholds so that freed blocks
are reused. The ``drakegrasp`` command calls it at start (``bench
--default-heap`` measures without it). It changes the whole process, so the
library never calls it by itself: a notebook or service that plans many parts
may call it once.
"""

from __future__ import annotations

import ctypes
import sys

#: Memory freed at the top of the heap that is kept rather than returned to the system.
TRIM_THRESHOLD_BYTES = 256 << 20
#: Blocks below this size come from the heap instead of fresh page mappings (glibc's largest
#: allowed value on 64-bit systems is 32 MB).
MMAP_THRESHOLD_BYTES = 32 << 20
#: mallopt parameter numbers (glibc's malloc.h).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3


def keep_freed_memory() -> bool:
    """Raise glibc's trim and mmap thresholds; True if applied (Linux with glibc only)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # not glibc (e.g. musl has no mallopt)
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)) and bool(
        mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES))
