"""What the eigensolver returns, the error it raises, and the clock of its phases."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np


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
        Number of linear solves with the factorization (columns).
    attempts : int
        1 unless a fallback or a retry with a larger Krylov space was needed.
    method : str
        ``"block"``, ``"arpack"`` or ``"dense"``.
    seconds : dict
        Wall time by phase: ``factorization`` (CHOLMOD's analysis and numeric factor),
        ``solves``, ``products`` (sparse matrix products with A and B: the B-inner products,
        residuals and polishing), ``setup`` (the bandwidth-reducing order, permuting the
        matrices, forming A − σB and the formats the products read), ``dense`` (everything
        else: orthogonalization, Rayleigh–Ritz, restarts, Ritz vectors; ARPACK's own work on
        its path) and ``total``.
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    residuals: np.ndarray
    shift: float
    factorization: str
    solves: int
    attempts: int
    method: str = "arpack"
    seconds: dict = field(default_factory=dict)


class Timed:
    """A sparse matrix whose products with vectors and blocks are timed into ``clock``.

    Parameters
    ----------
    M : sparse (n, n) or an object with ``@``
    clock : dict
        Its ``"products"`` entry accumulates the seconds.
    """

    def __init__(self, M, clock: dict):
        self.M, self.clock = M, clock
        self.shape, self.dtype = M.shape, M.dtype

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        out = self.M @ X
        self.clock["products"] += time.perf_counter() - t0
        return out


def timed_result(lam, X, res, shift, fac, attempts, method, t_start, clock) -> EigenResult:
    """The result of a sparse solve with a factorization ``fac``, its phases timed.

    ``clock`` holds the ``setup`` and ``products`` seconds; the factorization's own times
    come from ``fac``, and ``dense`` is what is left of the time since ``t_start``.
    """
    total = time.perf_counter() - t_start
    secs = {
        "factorization": fac.factor_seconds,
        "solves": fac.seconds,
        "products": clock["products"],
        "setup": clock["setup"],
    }
    secs["dense"] = total - sum(secs.values())
    secs["total"] = total
    return EigenResult(lam, X, res, shift, fac.kind, fac.solves, attempts, method, secs)
