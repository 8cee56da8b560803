"""Large workspace arrays whose memory is mapped when they are allocated.

A new array's pages are mapped by the kernel one 4 KiB page at a time, on first write; on a
virtual machine each such fault costs microseconds, and the faults land in the middle of the
solver's memory-bound work. Asking the kernel to map the whole range in one call
(``MADV_POPULATE_WRITE``, Linux 5.14) is cheaper. This advice concerns the array's own fresh
memory only; it changes no process-wide setting.

Huge pages are not asked for: populated they cost the kernel more time over a whole run than
the faults they save, and left to fault lazily they stall on compaction, which is why
:func:`descriptors.linalg.runtime.configure_process` turns numpy's own advice off. Elsewhere,
or on older kernels, the arrays are plain ``numpy.empty`` arrays. Measurements:
docs/benchmarks.md.
"""

from __future__ import annotations

import ctypes
import functools
import sys

import numpy as np

_MADV_POPULATE_WRITE = 23
_PAGE = 4096
# Below this the faults cost less than the calls.
_MIN_BYTES = 8 << 20


@functools.cache
def _madvise():
    """libc's ``madvise`` on Linux, or None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        f = ctypes.CDLL(None, use_errno=True).madvise
    except (OSError, AttributeError):
        return None
    f.argtypes = (ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int)
    f.restype = ctypes.c_int
    return f


def mapped_empty(shape: tuple[int, ...], dtype, order: str = "C") -> np.ndarray:
    """``numpy.empty(shape, dtype, order)`` with its memory mapped up front (see the module).

    Parameters
    ----------
    shape : tuple of int
    dtype : numpy dtype
    order : {"C", "F"}

    Returns
    -------
    ndarray
        Uninitialized, like ``numpy.empty``.
    """
    X = np.empty(shape, dtype=dtype, order=order)
    madvise = _madvise()
    if madvise is None or X.nbytes < _MIN_BYTES:
        return X
    lo, hi = X.ctypes.data, X.ctypes.data + X.nbytes
    lo = -(-lo // _PAGE) * _PAGE
    # pages already mapped (memory the process freed and got back) are left as they are; a
    # failure (an older kernel) leaves the pages to fault on first write, as without the call
    madvise(lo, hi // _PAGE * _PAGE - lo, _MADV_POPULATE_WRITE)
    return X
