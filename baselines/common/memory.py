"""Process-level memory settings for CPU training: keep freed blocks instead of returning them.

A QMIX gradient step allocates a few dozen tensors of one to ten megabytes (activations, their
gradients, gathered rows) and frees them all at its end. glibc serves blocks that large with a
fresh ``mmap`` and gives them back with ``munmap``, so every step touches its working set for the
first time again: a page fault per 4 KiB, thousands per step (``ru_minflt``), several
milliseconds of kernel time. :func:`retain_freed_memory` raises glibc's thresholds so those
blocks come from the heap and stay there between steps. The cost is resident memory: the
process keeps up to ``keep_bytes`` of freed heap instead of returning it to the system.

This is a setting of the whole process (it also applies to allocations of numpy and of any other
library), so nothing in the package calls it on import: ``depp train`` and ``depp sweep``
call it (``--no-retain-memory`` to opt out), and scripts may call it themselves.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import platform

# glibc's mallopt parameter numbers (malloc.h)
_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_THRESHOLD = -3

#: blocks below this size come from the heap (glibc caps its own dynamic threshold at 32 MiB)
DEFAULT_MMAP_THRESHOLD = 256 * 2**20
#: freed heap memory kept (not trimmed) up to this size
DEFAULT_KEEP_BYTES = 1 * 2**30
#: extra bytes requested whenever the heap grows (address space; pages are touched only when used)
_TOP_PAD = 64 * 2**20


def _libc():
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:  # pragma: no cover - no loadable C library
        return None
    return libc if hasattr(libc, "mallopt") else None


def retain_freed_memory(mmap_threshold: int = DEFAULT_MMAP_THRESHOLD, keep_bytes: int = DEFAULT_KEEP_BYTES) -> bool:
    """Make glibc keep freed blocks of up to ``mmap_threshold`` bytes for reuse, up to ``keep_bytes`` in all.

    Args:
        mmap_threshold: allocations smaller than this come from the heap instead of a fresh
            ``mmap`` (at most ``2**31 - 1``: glibc takes an ``int``).
        keep_bytes: freed memory at the top of the heap is returned to the system only above this size.

    Returns True when the settings were applied, False where the C library is not glibc (macOS,
    Windows, musl): there this is a no-op and allocation behaves as before.
    """
    for name, value in (("mmap_threshold", mmap_threshold), ("keep_bytes", keep_bytes)):
        if isinstance(value, bool) or not isinstance(value, int) or not 0 < value < 2**31:
            raise ValueError(f"retain_freed_memory: {name} must be an int in [1, 2**31 - 1] bytes, got {value!r}")
    libc = _libc()
    if libc is None:
        return False
    libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    libc.mallopt.restype = ctypes.c_int
    applied = [
        libc.mallopt(_M_MMAP_THRESHOLD, mmap_threshold),
        libc.mallopt(_M_TRIM_THRESHOLD, keep_bytes),
        libc.mallopt(_M_TOP_PAD, _TOP_PAD),
    ]
    return all(result == 1 for result in applied)  # mallopt returns 1 on success
