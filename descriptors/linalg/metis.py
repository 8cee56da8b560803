"""METIS nested dissection called directly, as the fill-reducing order of CHOLMOD's analysis.

CHOLMOD's own METIS interface runs METIS with its default ten refinement iterations per level;
one iteration orders about 13 % faster for under 1 % more fill (docs/benchmarks.md), so the
analysis calls ``METIS_NodeND`` in cholespy's library itself and hands CHOLMOD the order. That
needs the library's METIS to take 64-bit indices, as SuiteSparse builds it: checked once on a
small graph (:func:`takes_64_bit_indices`); otherwise CHOLMOD orders with its own METIS call.
"""

from __future__ import annotations

import ctypes as ct
import functools

import numpy as np
import scipy.sparse as sp

# METIS 5 options (metis.h): their count and the index of the refinement iterations
_NOPTIONS, _NITER = 40, 6
_ITERATIONS = 1


def _node_nd(lib, xadj: np.ndarray, adjncy: np.ndarray, options: np.ndarray) -> np.ndarray | None:
    """``METIS_NodeND`` on a graph in 64-bit CSR form; the elimination order (CHOLMOD's Perm)."""
    n = xadj.size - 1
    nv = np.array([n], dtype=np.int64)
    # METIS' first output ("perm") lists the vertices in elimination order: CHOLMOD's Perm
    order, inverse = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    ok = lib.METIS_NodeND(
        *(a.ctypes.data_as(ct.c_void_p) for a in (nv, xadj, adjncy)), None,
        *(a.ctypes.data_as(ct.c_void_p) for a in (options, order, inverse)),
    )  # fmt: skip
    return order if ok == 1 else None


@functools.cache
def takes_64_bit_indices(lib) -> bool:
    """Whether the library's METIS can be called with 64-bit indices (ordering a path)."""
    if not hasattr(lib, "METIS_NodeND"):
        return False
    lib.METIS_NodeND.restype = ct.c_int
    xadj = np.array([0, 1, 3, 5, 7, 8], dtype=np.int64)
    adjncy = np.array([1, 0, 2, 1, 3, 2, 4, 3], dtype=np.int64)
    order = _node_nd(lib, xadj, adjncy, np.full(_NOPTIONS, -1, dtype=np.int64))
    return order is not None and np.array_equal(np.sort(order), np.arange(5))


def metis_order(n: int, indptr: np.ndarray, rows: np.ndarray, lib) -> np.ndarray | None:
    """METIS nested dissection of the graph of a symmetric pattern, as CHOLMOD's Perm.

    Parameters
    ----------
    n : int
    indptr, rows : arrays
        The pattern's lower triangle, CSC with sorted rows (diagonal included or not).
    lib : ctypes library
        cholespy's, holding METIS.

    Returns
    -------
    (n,) int64 array or None
        None when the library's METIS cannot be called this way (CHOLMOD then orders).
    """
    if lib is None or n < 3 or not takes_64_bit_indices(lib):
        return None
    cols = np.repeat(np.arange(n, dtype=np.int32), np.diff(indptr))
    strict = rows != cols
    r = rows[strict]  # the strict lower triangle, column by column
    below = np.bincount(cols[strict], minlength=n)
    lower = sp.csc_matrix(
        (np.ones(r.size, dtype=np.int8), r, np.concatenate([[0], np.cumsum(below)])), shape=(n, n)
    ).tocsr()
    above = np.diff(lower.indptr)
    # row i of the graph: its neighbours above the diagonal (row i of the strict lower
    # triangle), then those below it (column i)
    xadj = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(above + below, out=xadj[1:])
    adjncy = np.empty(xadj[-1], dtype=np.int64)
    pos = np.repeat(xadj[:-1] - lower.indptr[:-1], above) + np.arange(lower.indices.size)
    adjncy[pos] = lower.indices
    col_start = np.concatenate([[0], np.cumsum(below)[:-1]])
    pos = np.repeat(xadj[:-1] + above - col_start, below) + np.arange(r.size)
    adjncy[pos] = r
    options = np.full(_NOPTIONS, -1, dtype=np.int64)
    options[_NITER] = _ITERATIONS
    return _node_nd(lib, xadj, adjncy, options)
