"""The CSC pattern of a P1 matrix, read off the edges of a mesh (triangles or tetrahedra).

The nonzeros of a P1 matrix are the diagonal and both directions of every edge, so the pattern
needs no sort of the element matrices' entries: column ``j`` holds the rows of its lower
neighbours, ``j``, then its higher neighbours, ascending, and the position of every entry
follows from the edges' order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from descriptors.topology.edges import stable_order


@dataclass(frozen=True)
class EdgePattern:
    """Where each nonzero of a P1 matrix sits in its CSC arrays.

    Attributes
    ----------
    indptr, indices : arrays
        The CSC structure (int32 where it can hold the counts, else int64).
    diagonal : (n,) int64 array
        Position of entry ``(j, j)``.
    lo_hi, hi_lo : (ne,) int64 arrays
        Positions of entries ``(lo, hi)`` (in column ``hi``) and ``(hi, lo)`` (in column ``lo``)
        of every edge ``(lo, hi)``.
    """

    indptr: np.ndarray
    indices: np.ndarray
    diagonal: np.ndarray
    lo_hi: np.ndarray
    hi_lo: np.ndarray

    @property
    def nnz(self) -> int:
        """Number of nonzeros."""
        return len(self.indices)


def edge_pattern(edges: np.ndarray, n: int) -> EdgePattern:
    """The P1 pattern of ``n`` nodes joined by ``edges``.

    Parameters
    ----------
    edges : (ne, 2) int array
        Distinct vertex pairs, lower index first, sorted by (lower, higher) (as
        :func:`~descriptors.topology.edges.edge_topology` and
        :func:`~descriptors.topology.tetrahedra.tet_topology` give them).
    n : int
        Number of nodes.

    Returns
    -------
    EdgePattern
    """
    ne = len(edges)
    lo, hi = edges[:, 0], edges[:, 1]
    n_low = np.bincount(hi, minlength=n)
    n_up = np.bincount(lo, minlength=n)
    itype = np.int32 if 2 * ne + n < np.iinfo(np.int32).max else np.int64
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(n_low + 1 + n_up, out=indptr[1:])
    diagonal = indptr[:-1] + n_low
    # entry (hi, lo) in column lo: edges are sorted by (lo, hi), so its rank there is e minus
    # the first edge of lo
    hi_lo = np.arange(1, ne + 1) + (diagonal - (np.cumsum(n_up) - n_up))[lo]
    # entry (lo, hi) in column hi, ranked by lo among the edges ending at hi
    by_hi = stable_order(hi)
    lo_hi = np.empty(ne, dtype=np.int64)
    lo_hi[by_hi] = np.arange(ne) + (indptr[:-1] - (np.cumsum(n_low) - n_low))[hi[by_hi]]
    indices = np.empty(int(indptr[-1]), dtype=itype)
    indices[diagonal] = np.arange(n)
    indices[lo_hi] = lo
    indices[hi_lo] = hi
    return EdgePattern(indptr.astype(itype), indices, diagonal, lo_hi, hi_lo)
