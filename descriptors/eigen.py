"""Generalized symmetric eigensolver A f = λ B f by shift-invert Lanczos.

A − σB (σ < 0, so SPD for A positive semidefinite) is factorized once with CHOLMOD through
cholespy, or with SuperLU when cholespy is unavailable or refuses the matrix; ARPACK
(``scipy.sparse.linalg.eigsh``) iterates on the factorization. Small problems go to LAPACK's
dense generalized solver.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

log = logging.getLogger(__name__)

# Below this many unknowns a dense LAPACK solve is faster and never fails to converge.
DENSE_LIMIT = 600

FACTORIZATIONS = ("auto", "cholmod", "superlu", "dense")


class EigenSolverError(RuntimeError):
    """The eigensolver did not converge, or the problem cannot be solved as posed."""


@dataclass(frozen=True)
class EigenResult:
    """Eigenpairs with the provenance of how they were computed.

    Attributes
    ----------
    eigenvalues : (k,) array, ascending
    eigenvectors : (n, k) array, B-orthonormal
    residuals : (k,) array
        ‖A f − λ B f‖ / (max(|λ|, |σ|) ‖B f‖): relative, and finite for λ = 0.
    shift : float
    factorization : str
        ``"cholmod"``, ``"superlu"`` or ``"dense"``.
    solves : int
        Number of linear solves with the factorization.
    attempts : int
        1 unless a retry with a larger Krylov space was needed.
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    residuals: np.ndarray
    shift: float
    factorization: str
    solves: int
    attempts: int


class _Factor:
    """Solve with (A − σB) by CHOLMOD or SuperLU, counting solves."""

    def __init__(self, C: sp.csc_matrix, kind: str):
        self.n = C.shape[0]
        self.solves = 0
        self.kind = kind
        if kind == "cholmod":
            from cholespy import CholeskySolverD, MatrixType

            C = sp.tril(C, format="csc")  # cholespy reads the lower triangle only
            self._chol = CholeskySolverD(
                self.n,
                C.indptr.astype(np.int32),
                C.indices.astype(np.int32),
                np.ascontiguousarray(C.data, dtype=np.float64),
                MatrixType.CSC,
            )
        else:
            self._lu = spla.splu(
                C.tocsc(),
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )

    def solve(self, b: np.ndarray) -> np.ndarray:
        self.solves += 1 if b.ndim == 1 else b.shape[1]
        if self.kind == "cholmod":
            b = np.ascontiguousarray(b, dtype=np.float64)
            x = np.zeros_like(b)
            self._chol.solve(b, x)
            return x
        return self._lu.solve(b)


def _factor(C: sp.csc_matrix, factorization: str) -> _Factor:
    if factorization in ("auto", "cholmod"):
        try:
            return _Factor(C, "cholmod")
        except ImportError:
            if factorization == "cholmod":
                raise EigenSolverError(
                    "cholespy is not installed; use factorization='superlu'"
                ) from None
        except ValueError as exc:
            if factorization == "cholmod":
                raise EigenSolverError(f"CHOLMOD failed: {exc}") from None
            log.info("CHOLMOD refused A - sigma B (%s); falling back to SuperLU", exc)
    return _Factor(C, "superlu")


def residuals(A, B, lam: np.ndarray, X: np.ndarray, shift: float) -> np.ndarray:
    """Relative residuals ‖A f − λ B f‖ / (max(|λ|, |σ|) ‖B f‖) of each column."""
    BX = B @ X
    R = A @ X - BX * lam[None, :]
    scale = np.maximum(np.abs(lam), abs(shift)) * np.linalg.norm(BX, axis=0)
    return np.linalg.norm(R, axis=0) / np.where(scale > 0, scale, 1.0)


def eigensolve(
    A: sp.spmatrix,
    B: sp.spmatrix,
    k: int,
    shift: float,
    factorization: str = "auto",
    tol: float = 0.0,
    v0: np.ndarray | None = None,
    ncv: int | None = None,
) -> EigenResult:
    """The ``k`` eigenpairs of A f = λ B f nearest to ``shift`` (the smallest, for σ below them).

    Parameters
    ----------
    A, B : sparse (n, n)
        Symmetric; B positive definite, A − σB positive definite.
    k : int
        Number of eigenpairs, ``1 <= k <= n``.
    shift : float
        σ, below the smallest eigenvalue (e.g. a small negative number).
    factorization : {"auto", "cholmod", "superlu", "dense"}
        ``"auto"``: dense below :data:`DENSE_LIMIT` unknowns, else CHOLMOD, else SuperLU.
    tol : float
        ARPACK tolerance (0: machine precision).
    v0 : (n,) array, optional
        Lanczos start vector (default: a fixed pseudo-random vector, for reproducibility).
    ncv : int, optional
        Number of Lanczos vectors (default ``max(2k + 1, 20)``).

    Returns
    -------
    EigenResult

    Raises
    ------
    EigenSolverError
        k out of range, or no convergence after one retry with a larger Krylov space.
    """
    if factorization not in FACTORIZATIONS:
        raise ValueError(f"factorization must be one of {FACTORIZATIONS}")
    n = A.shape[0]
    if k < 1:
        raise EigenSolverError(f"k must be at least 1, got {k}")
    if k > n:
        raise EigenSolverError(
            f"k = {k} eigenpairs requested but the problem has only {n} degrees of freedom"
        )
    if factorization == "dense" or (factorization == "auto" and (n <= DENSE_LIMIT or k >= n - 1)):
        Ad, Bd = A.toarray(), B.toarray()
        lam, X = sla.eigh(Ad, Bd, subset_by_index=[0, k - 1])
        return EigenResult(lam, X, residuals(A, B, lam, X, shift), shift, "dense", 0, 1)

    C = (A - shift * B).tocsc()
    fac = _factor(C, factorization)
    op = spla.LinearOperator((n, n), matvec=fac.solve, matmat=fac.solve, dtype=np.float64)
    if v0 is None:
        v0 = np.random.default_rng(0).standard_normal(n)
    ncv0 = min(n - 1, max(2 * k + 1, 20)) if ncv is None else ncv
    attempts = 0
    for ncv_try, maxiter in ((ncv0, 20 * n), (min(n - 1, 2 * ncv0 + 20), 100 * n)):
        attempts += 1
        try:
            lam, X = spla.eigsh(
                A, k=k, M=B, sigma=shift, which="LM", OPinv=op, mode="normal",
                tol=tol, ncv=ncv_try, maxiter=maxiter, v0=v0,
            )
            break
        except spla.ArpackNoConvergence as exc:
            log.warning(
                "ARPACK converged %d of %d eigenpairs with ncv=%d; retrying with a larger "
                "Krylov space", len(exc.eigenvalues), k, ncv_try,
            )
    else:
        raise EigenSolverError(
            f"eigensolver did not converge for k={k} (shift {shift:g}) even with ncv="
            f"{ncv_try}; try a smaller k or a different shift"
        )
    idx = np.argsort(lam)
    lam, X = lam[idx], X[:, idx]
    return EigenResult(
        lam, X, residuals(A, B, lam, X, shift), shift, fac.kind, fac.solves, attempts
    )
