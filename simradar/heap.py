"""Keep freed memory in the process between frames (glibc only).

A camera frame allocates and frees several 3-6 MB buffers. glibc hands the top of the heap back to the kernel when
more than `M_TOP_PAD` (128 KiB by default) is free there, and the next frame faults the pages in again: 40-420
minor page faults per frame, 0.2-1.4 ms of system CPU (measured in docs/SCALE.md). Padding the heap top by 64 MiB
keeps those pages; the same as MALLOC_TOP_PAD_=67108864 in the environment, set from inside the process.
"""
from __future__ import annotations

import ctypes
import ctypes.util

M_TOP_PAD = -2  # glibc malloc.h
TOP_PAD_BYTES = 64 << 20


def keep_freed_memory() -> bool:
    """Set glibc's heap top pad to TOP_PAD_BYTES; False (and nothing done) where libc is not glibc."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else None
    except OSError:
        return False
    mallopt = getattr(libc, "mallopt", None)
    return bool(mallopt and mallopt(M_TOP_PAD, TOP_PAD_BYTES) == 1)
