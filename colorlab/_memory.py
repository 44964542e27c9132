"""Keep the memory one frame frees for the next (glibc): no page faults in the per-frame loop.

A frame's large temporaries (HSV image, masks, the renderer's buffers) are freed and allocated
again every frame. glibc gives freed memory at the top of its heap back to the kernel once more
than a threshold is free, so the next frame faults the same pages in again, one by one; in a
virtual machine each fault is costly (measured here: Follower.step 2.2 ms with, 0.9 ms without).
Real-time ROS 2 code avoids this the same way: keep freed memory, allocate large blocks from the
heap. The process then keeps up to TRIM_BYTES of freed memory it has already used once.
"""

from __future__ import annotations

import ctypes
import functools
import sys

__all__ = ["keep_freed_memory", "MMAP_BYTES", "TRIM_BYTES"]

_M_TRIM_THRESHOLD = -1      # glibc's <malloc.h>
_M_MMAP_THRESHOLD = -3
MMAP_BYTES = 32 << 20
"""Blocks up to this size come from the heap (glibc's own ceiling for its moving threshold)."""
TRIM_BYTES = 128 << 20
"""Freed memory at the top of the heap is handed back only beyond this much."""


@functools.cache
def keep_freed_memory() -> bool:
    """Tune glibc's malloc once per process as the module says; False where that is not
    possible (not glibc: macOS, musl), which changes speed only, never a result."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    return mallopt(_M_MMAP_THRESHOLD, MMAP_BYTES) == 1 and mallopt(_M_TRIM_THRESHOLD, TRIM_BYTES) == 1
