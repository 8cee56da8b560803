"""Dense kernels on tall blocks (n rows, a few columns) for the block Krylov method.

Every product over the n rows of the Krylov basis runs in panels of rows sized from the
core's caches: OpenBLAS's kernels for these skinny products run about twice as fast on panels
that stay in cache as in one call over all rows, which brings the reading of the basis to the
memory bandwidth. The panel sizes are derived from the cache sizes the machine reports
(:func:`panel_sizes`); the measurements behind them are in docs/benchmarks.md. Complex blocks
go through real products on their real views where that moves fewer bytes or avoids a
conjugated copy.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from descriptors.common.machine import cache_bytes

# Where the machine does not report its caches: the sizes the panels were measured on.
_FALLBACK_L2 = 512 << 10
_FALLBACK_L3 = 32 << 20
# From this many basis columns on, W − Q h runs as one matrix-vector product per column of W
# and panel, the panel staying in cache for the next; for fewer columns the extra calls cost
# more than they save. A complex basis gains from a quarter of this on.
_GEMV_WIDTH = 64


@dataclass(frozen=True)
class PanelSizes:
    """Panel sizes of the products over the rows of tall blocks.

    Attributes
    ----------
    panel_bytes : int
        Bytes of the wider operand's part in one panel: two L2 caches (panels of up to three
        ran as fast, of four as slowly as one call over all rows).
    subtract_rows : int
        Most rows per panel of ``W − Q h``: a panel of :data:`_GEMV_WIDTH` double columns.
    gemv_bytes : int
        A basis part of at most this many bytes stays in the last-level cache (3/8 of it,
        between the sizes measured to fit and not to fit), where one product per panel of
        ``W − Q h`` is the faster.
    rotate_rows : int
        Rows per block of the restart's in-place rotation: an input and an output panel of
        128 double columns together.
    residual_rows : int
        Rows per block of the residual norms: a block of 64 double columns.
    """

    panel_bytes: int
    subtract_rows: int
    gemv_bytes: int
    rotate_rows: int
    residual_rows: int


def panel_sizes_for(l2: int | None, l3: int | None) -> PanelSizes:
    """The panel sizes for a core with ``l2`` bytes of L2 and ``l3`` of last-level cache.

    None for a size the machine does not report: the sizes the panels were measured on
    (512 KiB and 32 MiB).
    """
    l2 = l2 if l2 and l2 > 0 else _FALLBACK_L2
    l3 = l3 if l3 and l3 > 0 else _FALLBACK_L3
    panel = 2 * l2
    return PanelSizes(
        panel_bytes=panel,
        subtract_rows=max(64, panel // (_GEMV_WIDTH * 8)),
        gemv_bytes=3 * l3 // 8,
        rotate_rows=max(64, panel // (2 * 128 * 8)),
        residual_rows=max(64, panel // (64 * 8)),
    )


@functools.cache
def panel_sizes() -> PanelSizes:
    """The panel sizes of this machine (:func:`panel_sizes_for` its reported caches)."""
    return panel_sizes_for(cache_bytes(2), cache_bytes(3))


def conj_t(X: np.ndarray) -> np.ndarray:
    """The conjugate transpose (a view for real arrays)."""
    return X.conj().T if np.iscomplexobj(X) else X.T


def panel_rows(width: int, itemsize: int, most: int = 4096, narrow: int = 4) -> int:
    """Rows per BLAS call in a product over panels of rows of tall blocks.

    ``width`` columns of ``itemsize`` bytes in the wider operand, ``narrow`` in the other; a
    wider narrow side makes the panels shorter.
    """
    rows = panel_sizes().panel_bytes * 4 // max(1, width * itemsize * max(4, narrow))
    return int(min(most, max(256, rows)))


def tall_dot(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``Xᴴ Y`` for tall blocks (n rows), summed over panels of rows."""
    n = X.shape[0]
    w = sorted((X.shape[1], Y.shape[1]))
    rows = panel_rows(w[1], max(X.itemsize, Y.itemsize), narrow=w[0])
    if n <= 2 * rows:
        return conj_t(X) @ Y
    out = conj_t(X[:rows]) @ Y[:rows]
    for r0 in range(rows, n, rows):
        out += conj_t(X[r0 : r0 + rows]) @ Y[r0 : r0 + rows]
    return out


def _paired_rows(W: np.ndarray) -> np.ndarray:
    """For a complex (n, b) block, the real (2n, 2b) block whose product with the real view
    of a complex basis gives ``Qᴴ W``: rows 2i and 2i + 1 hold (Re w, Im w) and (Im w, −Re w)
    of row i, column by column."""
    n, b = W.shape
    Wv = np.ascontiguousarray(W, dtype=np.complex128).view(np.float64)
    Wr = np.empty((n, 2, 2 * b))
    Wr[:, 0, :] = Wv
    Wr[:, 1, 0::2] = Wv[:, 1::2]
    np.negative(Wv[:, 0::2], out=Wr[:, 1, 1::2])
    return Wr.reshape(2 * n, 2 * b)


def inner(Q: np.ndarray, W: np.ndarray) -> np.ndarray:
    """``Qᴴ W`` for an F-ordered basis block and a C-ordered block of a few columns.

    Written as ``(Wᴴ Q)ᴴ``: OpenBLAS streams the basis faster in that form, and the conjugates
    are of the small blocks only. A complex basis goes through a real product on its real
    view (rows Re, Im of each row) against :func:`_paired_rows` of W, which OpenBLAS's real
    kernel runs faster than its complex one, pairing included.
    """
    if Q.dtype == np.complex128 and Q.T.flags.c_contiguous:
        P = tall_dot(_paired_rows(W), Q.T.view(np.float64).T)
        return (P[0::2] + 1j * P[1::2]).T
    return conj_t(tall_dot(W, Q))


def _real_view(X: np.ndarray) -> np.ndarray | None:
    """A C-ordered complex (n, b) block as (n, 2b) reals (columns re, im, re, ...), no copy."""
    if X.ndim == 2 and X.dtype == np.complex128 and X.flags.c_contiguous:
        return X.view(np.float64)
    return None


def herm_dot(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``Xᴴ Y`` for two blocks of a few columns.

    Two C-ordered complex blocks go through one real GEMM on their real views, which needs
    no conjugated copy of ``X``.
    """
    Xv, Yv = _real_view(X), _real_view(Y)
    if Xv is None or Yv is None:
        return tall_dot(X, Y)
    P = tall_dot(Xv, Yv).reshape(X.shape[1], 2, Y.shape[1], 2)
    M = np.empty((X.shape[1], Y.shape[1]), dtype=np.complex128)
    M.real = P[:, 0, :, 0] + P[:, 1, :, 1]
    M.imag = P[:, 0, :, 1] - P[:, 1, :, 0]
    return M


def column_dots(W: np.ndarray, V: np.ndarray) -> np.ndarray:
    """``Re(wᴴ v)`` for each pair of columns of ``W`` and ``V`` (squared norms for W = V)."""
    if np.iscomplexobj(W) or np.iscomplexobj(V):
        Wv, Vv = _real_view(W), _real_view(V)
        if Wv is not None and Vv is not None:
            # Re(wᴴ v) sums the products of the real and of the imaginary parts: adjacent
            # columns of the real views (faster than the strided .real and .imag)
            return np.einsum("ij,ij->j", Wv, Vv).reshape(-1, 2).sum(axis=1)
        W, V = np.asarray(W, dtype=np.complex128), np.asarray(V, dtype=np.complex128)
        return np.einsum("ij,ij->j", W.real, V.real) + np.einsum("ij,ij->j", W.imag, V.imag)
    return np.einsum("ij,ij->j", W, V)


def permute_columns(X: np.ndarray, order: np.ndarray) -> np.ndarray:
    """``X[:, order]`` for a permutation ``order``, in place: only the columns that move are
    copied (none, or a few swapped neighbours, after sorting eigenvalues that were nearly
    sorted), where ``X[:, order]`` would copy all of X (40 MB at n = 100k, k = 50)."""
    moved = np.flatnonzero(order != np.arange(X.shape[1]))
    if moved.size:
        X[:, moved] = X[:, order[moved]]
    return X


def subtract(W: np.ndarray, Q: np.ndarray, h: np.ndarray) -> None:
    """``W −= Q h`` in place, panel by panel of rows (see :class:`PanelSizes`)."""
    n, b = W.shape
    if Q.shape[1] == 0:
        return
    sizes = panel_sizes()
    rows = panel_rows(Q.shape[1], Q.itemsize, most=sizes.subtract_rows)
    h = h.astype(Q.dtype, copy=False)
    wide = Q.shape[1] >= (_GEMV_WIDTH // 4 if np.iscomplexobj(Q) else _GEMV_WIDTH)
    if not wide or n * Q.shape[1] * Q.itemsize <= sizes.gemv_bytes:
        for r0 in range(0, n, rows):
            W[r0 : r0 + rows] -= Q[r0 : r0 + rows] @ h
        return
    hF = np.asfortranarray(h)
    buf = np.empty((min(n, rows), b), dtype=Q.dtype)
    for r0 in range(0, n, rows):
        P = Q[r0 : r0 + rows]
        out = buf[: P.shape[0]]
        for c in range(b):
            np.matmul(P, hF[:, c], out=out[:, c])
        W[r0 : r0 + rows] -= out
