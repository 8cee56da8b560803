"""The ARPACK path: scipy's implicitly restarted Lanczos on a factorization.

``scipy.sparse.linalg.eigsh`` in shift-invert mode, one vector at a time, with the solves of
a :class:`~descriptors.linalg.factorization.Factorization` as its inverse: the reference the
block method is checked against, and its fallback. Its single-vector reorthogonalization is
memory-bound BLAS-2, which is why the block method is the default (docs/benchmarks.md).
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse.linalg as spla

from descriptors.linalg.blocks import permute_columns
from descriptors.linalg.factorization import Factorization
from descriptors.linalg.residuals import residuals
from descriptors.linalg.result import EigenResult, EigenSolverError, Timed, timed_result

log = logging.getLogger(__name__)


def arpack_eigensolve(
    A,
    B,
    k: int,
    shift: float,
    fac: Factorization,
    tol: float,
    v0: np.ndarray | None,
    ncv: int | None,
    maxiter: int | None,
    attempts: int,
    t_start: float,
    clock: dict,
) -> EigenResult:
    """The ``k`` eigenpairs nearest ``shift`` by ARPACK, retried once with a larger basis.

    Parameters
    ----------
    A, B : sparse (n, n)
    k : int
    shift : float
    fac : Factorization
        Of ``A − shift·B``.
    tol : float
        ARPACK's tolerance (0: machine precision).
    v0 : (n,) array, optional
        Start vector (default: a fixed pseudo-random vector, for reproducibility).
    ncv : int, optional
        Basis size (default ``max(2k + 1, 20)``).
    maxiter : int, optional
        Maximum restarts (then no retry).
    attempts : int
        Attempts made before this one (a failed block method).
    t_start : float
        ``time.perf_counter()`` when the solve began.
    clock : dict
        ``setup`` and ``products`` seconds so far.

    Raises
    ------
    EigenSolverError
        If ARPACK does not converge.
    """
    n = A.shape[0]
    op = spla.LinearOperator((n, n), matvec=fac.solve, matmat=fac.solve, dtype=A.dtype)
    Bt = Timed(B, clock)
    Bop = spla.LinearOperator((n, n), matvec=Bt.__matmul__, matmat=Bt.__matmul__, dtype=B.dtype)
    if v0 is None:
        v0 = np.random.default_rng(0).standard_normal(n).astype(A.dtype)
    ncv0 = min(n - 1, max(2 * k + 1, 20)) if ncv is None else ncv
    tries = ((ncv0, 20 * n), (min(n - 1, 2 * ncv0 + 20), 100 * n))
    if maxiter is not None:
        tries = ((ncv0, maxiter),)
    for ncv_try, maxit in tries:
        attempts += 1
        try:
            lam, X = spla.eigsh(
                A, k=k, M=Bop, sigma=shift, which="LM", OPinv=op, mode="normal",
                tol=tol, ncv=ncv_try, maxiter=maxit, v0=v0,
            )  # fmt: skip
            break
        except spla.ArpackNoConvergence as exc:
            log.warning(
                "ARPACK converged %d of %d eigenpairs with ncv=%d",
                len(exc.eigenvalues), k, ncv_try,
            )  # fmt: skip
    else:
        raise EigenSolverError(
            f"eigensolver did not converge for k={k} (shift {shift:g}) with ncv="
            f"{ncv_try}; try a smaller k, a larger ncv or a different shift"
        )
    idx = np.argsort(lam)
    lam, X = lam[idx], permute_columns(X, idx)
    res = residuals(Timed(A, clock), Bt, lam, X, shift)
    return timed_result(lam, X, res, shift, fac, attempts, "arpack", t_start, clock)
