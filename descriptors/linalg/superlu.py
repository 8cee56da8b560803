"""SuperLU (scipy's sparse LU) in symmetric mode: the factorization without cholespy.

The factorization backend ``"superlu"`` (:mod:`descriptors.linalg.factorization`): used when
cholespy is not installed, when CHOLMOD refuses a matrix as not positive definite (a shift
inside the spectrum: LU also factorizes indefinite matrices), or when asked for.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

NAME = "superlu"
LIBRARY = "superlu"
DESCRIPTION = "SuperLU (scipy): minimum degree on A + Aᵀ, symmetric mode, no pivoting"


class Factor:
    """LU factor of a real symmetric matrix, the diagonal as pivots.

    Parameters
    ----------
    C : sparse (n, n)

    Raises
    ------
    RuntimeError
        If ``C`` is exactly singular (SuperLU's "Factor is exactly singular").
    """

    def __init__(self, C: sp.spmatrix):
        self._lu = spla.splu(
            C.tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``C⁻¹ b`` for a vector or an (n, m) block."""
        return self._lu.solve(b)


def factor(C: sp.spmatrix, analyses=None) -> Factor:
    """The factor of a real symmetric ``C``; ``analyses`` is not used."""
    return Factor(C)
