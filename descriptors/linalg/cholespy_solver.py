"""cholespy's own class: CHOLMOD ordering and analysing every matrix itself.

The factorization backend ``"cholespy"`` (:mod:`descriptors.linalg.factorization`), used when
CHOLMOD's C interface in cholespy's library cannot be called directly
(:mod:`descriptors.linalg.cholmod_library`): the same CHOLMOD, without analyses shared between
matrices of one pattern.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

NAME = "cholespy"
LIBRARY = "cholmod"
DESCRIPTION = "CHOLMOD through cholespy's class: ordering and analysis again for every matrix"


def available() -> bool:
    """Whether cholespy can be imported (it is, if so: call after the BLAS is settled)."""
    try:
        import cholespy  # noqa: F401
    except ImportError:
        return False
    return True


class Factor:
    """Cholesky factor of a real symmetric positive definite matrix by cholespy's class.

    Parameters
    ----------
    C : sparse (n, n)
        Only its lower triangle is read.

    Raises
    ------
    ImportError
        If cholespy is not installed.
    ValueError
        If cholespy refuses the matrix.
    """

    def __init__(self, C: sp.spmatrix):
        # heavy, and importing it fixes CHOLMOD's BLAS (descriptors.linalg.runtime): only here
        from cholespy import CholeskySolverD, MatrixType

        L = sp.tril(C, format="csc")  # cholespy reads the lower triangle only
        self._solver = CholeskySolverD(
            L.shape[0],
            L.indptr.astype(np.int32),
            L.indices.astype(np.int32),
            np.ascontiguousarray(L.data, dtype=np.float64),
            MatrixType.CSC,
        )

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``C⁻¹ b`` for a vector or an (n, m) block."""
        b = np.ascontiguousarray(b, dtype=np.float64)
        x = np.zeros_like(b)
        self._solver.solve(b, x)
        return x


def factor(C: sp.spmatrix, analyses=None) -> Factor:
    """The factor of a real symmetric positive definite ``C``; ``analyses`` is not used."""
    return Factor(C)
