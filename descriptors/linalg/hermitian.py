"""Complex Hermitian problems (U(1) bundles, connections) in real arithmetic where it pays.

CHOLMOD factorizes a complex Hermitian ``C`` itself (:mod:`descriptors.linalg.cholmod`); a
backend that cannot goes through the real symmetric embedding
``[[Re C, −Im C], [Im C, Re C]]`` (2n real unknowns, positive definite when C is), where one
complex solve is one real solve of the embedding. The Krylov method works on the n complex
unknowns; a matrix that is real but for a few entries multiplies through its real part
(:class:`MostlyReal`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def real_embedding(H: sp.spmatrix) -> sp.csc_matrix:
    """``[[Re H, −Im H], [Im H, Re H]]``, real symmetric for Hermitian ``H``.

    ``H (x + iy) = u + iv`` is ``embedding @ [x; y] = [u; v]``.
    """
    H = H.tocsc()
    # explicit copies: the ``real``/``imag`` views of a sparse matrix share its data, and
    # dropping zeros in place would overwrite it
    Hr = sp.csc_matrix((H.data.real.copy(), H.indices.copy(), H.indptr.copy()), shape=H.shape)
    Hi = sp.csc_matrix((H.data.imag.copy(), H.indices.copy(), H.indptr.copy()), shape=H.shape)
    Hr.eliminate_zeros()
    Hi.eliminate_zeros()
    return sp.bmat([[Hr, -Hi], [Hi, Hr]], format="csc")


class MostlyReal:
    """A complex sparse matrix applied as its real entries plus the few complex ones.

    A flat U(1) bundle's matrices are real except across the generators' transition sets
    (360 of 141k entries on a 20k-vertex torus). The real entries act on the real
    view of a complex block as a real CSR product on twice the columns, which moves half the
    bytes of a complex product; the complex rest is a product with a few hundred entries.

    Parameters
    ----------
    M : sparse (n, n) complex
    """

    def __init__(self, M: sp.spmatrix):
        M = M.tocsr()
        cplx = M.data.imag != 0
        # explicit index copies: eliminate_zeros works in place on shared arrays
        self.real = sp.csr_matrix(
            (np.where(cplx, 0.0, M.data.real), M.indices.copy(), M.indptr.copy()), shape=M.shape
        )
        self.rest = sp.csr_matrix(
            (np.where(cplx, M.data, 0.0), M.indices.copy(), M.indptr.copy()), shape=M.shape
        )
        self.real.eliminate_zeros()
        self.rest.eliminate_zeros()
        self.shape = M.shape
        self.dtype = np.dtype(np.complex128)

    @staticmethod
    def worth_it(M: sp.spmatrix) -> bool:
        """Whether at most a tenth of the entries of a complex matrix are not real."""
        data = M.data
        return np.iscomplexobj(data) and np.count_nonzero(data.imag) <= 0.1 * max(data.size, 1)

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=np.complex128)
        n = X.shape[0]
        Xv = X.view(np.float64).reshape(n, -1)  # columns re, im, re, im, ...
        out = np.ascontiguousarray(self.real @ Xv).view(np.complex128).reshape(X.shape)
        if self.rest.nnz:
            out += self.rest @ X
        return out
