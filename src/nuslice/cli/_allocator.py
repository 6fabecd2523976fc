"""The command line's memory allocator settings (glibc only): reuse freed memory instead of faulting in new pages.

A slicing run allocates and frees many temporaries of a few MB (the per-face work
goes in chunks of 2**17 faces). glibc hands such blocks back to the kernel when they
are freed (blocks over its ``mmap`` threshold, and the top of the heap past its
``trim`` threshold), so the next one of the same size costs its page faults again,
and on the benchmark machine (a virtual machine) a page fault is expensive. Raising
both thresholds keeps blocks up to 32 MiB (glibc's largest ``mmap`` threshold) in
the heap for reuse. Measured with ``/usr/bin/time`` on ``nuslice slice`` of the bent
tube, H = 2 [1, 3], on a loaded machine: at 1M triangles 65,000 -> 48,000 page
faults and 0.61 -> 0.43 s of system time (means of 3 alternated runs; user time the
same, 3.1 s), at 4M 172,000 -> 94,000 faults and 4.7 -> 3.8 s (one run each), for
a peak resident memory 0.5 to 2 % higher.

Blocks over 32 MiB come from the heap as well (``M_MMAP_MAX = 0``: no block gets
an ``mmap`` of its own, which is unmapped when freed): the STL file's bytes, the
(3m, 3) corners and the sort keys of vertex merging are freed early and their pages
are reused by the later arrays instead of faulting in fresh ones. Measured on
``nuslice slice`` of the 1M tube, 6 alternated runs each on a loaded machine:
45,300 -> 40,100 page faults and 0.43 -> 0.16 s of system time (medians), the same
peak memory (465-477 MB).

The worker threads of :mod:`nuslice.parallel` allocate from the same heap as the
main thread (one arena, ``M_ARENA_MAX = 1``): with a heap of its own per thread,
which glibc gives by default, a freed block of one thread is not reused by the
other, and the peak memory at 1M triangles rose from 447 to 564 MB (with one
arena 470-480 MB; ``MALLOC_ARENA_MAX=1`` against the default, 3 runs each, loaded
machine). The threads allocate few, large blocks, so sharing the heap's lock costs
nothing measurable.

Only the ``nuslice`` process itself is tuned (the console script and ``python -m
nuslice``): the library, imported into someone else's program, leaves its
allocator alone. Elsewhere than on glibc (macOS, Windows, musl) this does nothing.
"""

from __future__ import annotations

import ctypes
import sys

__all__ = ["tune_allocator"]

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_M_MMAP_MAX = -4
_M_ARENA_MAX = -8
#: heaps (arenas) for all threads together
ARENA_MAX = 1
#: freed blocks up to this size stay in the heap (glibc's maximum on 64-bit systems)
MMAP_THRESHOLD = 32 * 1024 * 1024
#: blocks allocated with their own ``mmap`` (0: all from the heap, larger ones too, so that they are reused)
MMAP_MAX = 0
#: the free memory at the top of the heap kept before any is given back
TRIM_THRESHOLD = 1024 * 1024 * 1024


def tune_allocator() -> bool:
    """Set glibc's ``mmap`` threshold and count, ``trim`` threshold and arena count for this process; False where that is not possible."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the process's own symbols: libc's, without a library search
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    ok = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    ok = bool(mallopt(_M_MMAP_MAX, MMAP_MAX)) and ok
    return bool(mallopt(_M_ARENA_MAX, ARENA_MAX)) and ok
