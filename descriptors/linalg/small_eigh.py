"""Eigenpairs of the small Hermitian matrices of the eigensolver (Rayleigh–Ritz, Gram matrices).

LAPACK's divide-and-conquer driver (``?heevd``, what :func:`numpy.linalg.eigh` calls) can fail
to converge on a well-scaled Hermitian matrix: OpenBLAS 0.3.31's ``zheevd`` does so on a
36 × 36 Rayleigh–Ritz matrix of the degree-1 bundle on an icosphere, whose Ritz values come in
near-degenerate clusters (``tests/data/zheevd_fails.npy``), while the MRRR driver (``?heevr``)
and the QR driver (``?heev``) solve it. :func:`eigh` tries them in that order.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.linalg as sla

log = logging.getLogger(__name__)


def eigh(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and orthonormal eigenvectors of a Hermitian ``H``.

    Parameters
    ----------
    H : (m, m) array
        Real symmetric or complex Hermitian; only its lower triangle is read, as by
        :func:`numpy.linalg.eigh`.

    Returns
    -------
    w : (m,) float array
    U : (m, m) array

    Raises
    ------
    numpy.linalg.LinAlgError
        When no driver converges, or divide and conquer fails on a matrix with NaN or
        infinite entries.
    """
    try:
        return np.linalg.eigh(H)
    except np.linalg.LinAlgError:
        if not np.isfinite(H).all():
            raise
        log.debug("divide and conquer failed on a %d x %d matrix; MRRR instead", *H.shape)
    for driver in ("evr", "ev"):
        try:
            return sla.eigh(H, lower=True, driver=driver, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            continue
    raise np.linalg.LinAlgError(f"no LAPACK driver found the eigenpairs of a {H.shape} matrix")
