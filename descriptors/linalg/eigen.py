"""Generalized symmetric eigensolver A f = λ B f by shift-invert Lanczos: the facade.

A − σB (σ < 0, so positive definite for A positive semidefinite) is factorized once
(:mod:`descriptors.linalg.factorization`: CHOLMOD with one analysis per sparsity pattern,
shared by every matrix with that pattern, e.g. all bundles of a mesh; SuperLU without cholespy
or when CHOLMOD refuses the matrix). Two Krylov methods iterate on the factorization:

- ``"block"`` (what ``"auto"`` uses): thick-restart block Lanczos in the B-inner product
  (:mod:`descriptors.linalg.krylov`). It solves blocks of right-hand sides, which CHOLMOD does
  faster per column than single vectors, and its dense work is BLAS-3 with one pass over the
  basis per step. Pairs whose residual stays above
  :data:`~descriptors.linalg.residuals.POLISH_RESIDUAL` are polished
  (:mod:`descriptors.linalg.residuals`).
- ``"arpack"``: ``scipy.sparse.linalg.eigsh`` (:mod:`descriptors.linalg.arpack`), the
  reference, and the fallback of the block method.

Small problems go to LAPACK's dense generalized solver.

Complex Hermitian problems (flat U(1) bundles, connections with curvature) take the same
paths: CHOLMOD factorizes ``C = A − σB`` itself, a backend without complex support its real
symmetric embedding (:mod:`descriptors.linalg.factorization`), and the Krylov method works on
n complex unknowns and finds each eigenvalue once per complex multiplicity.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

from descriptors.linalg.arpack import arpack_eigensolve
from descriptors.linalg.blocks import permute_columns
from descriptors.linalg.factorization import (
    Analyses,
    Factorization,
    FactorizationError,
    SingularMatrixError,
    factorize,
)
from descriptors.linalg.hermitian import MostlyReal
from descriptors.linalg.krylov import (
    DEFAULT_BLOCK,
    KrylovError,
    basis_size,
    block_krylov_schur,
    widest_block,
)
from descriptors.linalg.residuals import polish, residuals
from descriptors.linalg.result import EigenResult, EigenSolverError, Timed, timed_result
from descriptors.linalg.small_eigh import eigh

log = logging.getLogger(__name__)

# Below this many unknowns a dense LAPACK solve is faster and never fails to converge.
DENSE_LIMIT = 600

FACTORIZATIONS = ("auto", "cholmod", "superlu", "dense")
METHODS = ("auto", "block", "arpack")

# Ritz tolerance of the block method, ‖T x − θ x‖_B <= tol θ: against ARPACK (tol = 0), 1e-10
# gave the same eigenvalues and the same largest residual after polishing as 1e-11, in fewer
# solves; the pairs left above POLISH_RESIDUAL are polished.
BLOCK_TOL = 1e-10


def _factorize(C: sp.csc_matrix, factorization: str, analyses: Analyses | None) -> Factorization:
    """:func:`~descriptors.linalg.factorization.factorize`, its errors as the eigensolver's."""
    try:
        return factorize(C, factorization, analyses)
    except SingularMatrixError as exc:
        raise EigenSolverError(
            f"A - sigma B is singular ({exc}): the shift is an eigenvalue; choose another shift"
        ) from None
    except FactorizationError as exc:
        raise EigenSolverError(str(exc)) from None


def eigensolve(
    A: sp.spmatrix,
    B: sp.spmatrix,
    k: int,
    shift: float,
    factorization: str = "auto",
    tol: float = 0.0,
    v0: np.ndarray | None = None,
    ncv: int | None = None,
    method: str = "auto",
    block: int = DEFAULT_BLOCK,
    X0: np.ndarray | None = None,
    maxiter: int | None = None,
    exact: np.ndarray | None = None,
    analyses: Analyses | None = None,
) -> EigenResult:
    """The ``k`` eigenpairs of A f = λ B f nearest to ``shift`` (the smallest, for σ below them).

    Parameters
    ----------
    A, B : sparse (n, n)
        Symmetric, or complex Hermitian (see the module notes); B positive definite,
        A − σB positive definite.
    k : int
        Number of eigenpairs, ``1 <= k <= n``.
    shift : float
        σ, below the smallest eigenvalue (e.g. a small negative number).
    factorization : {"auto", "cholmod", "superlu", "dense"}
        ``"auto"``: dense below :data:`DENSE_LIMIT` unknowns, else CHOLMOD, else SuperLU.
    tol : float
        Relative tolerance on the shift-invert residual ``‖T x − θ x‖_B / θ``
        (0: ARPACK's machine precision; the block method then uses :data:`BLOCK_TOL`).
    v0 : (n,) array, optional
        ARPACK start vector (default: a fixed pseudo-random vector, for reproducibility); for
        the block method, a column of the start block.
    ncv : int, optional
        Krylov basis size (ARPACK default ``max(2k + 1, 20)``; block default
        ``2k + 4 block``).
    method : {"auto", "block", "arpack"}
        ``"auto"``: the block method on a CHOLMOD factor (falling back to ARPACK if it does
        not converge), ARPACK on a SuperLU factor.
    block : int
        Initial block size of the block method. A block Krylov space sees at most as many
        copies of an exactly repeated eigenvalue as it had random start columns, so the block
        widens during the run while a cluster of equal Ritz values (to 1e-8) below the k-th
        eigenvalue fills it (:func:`~descriptors.linalg.krylov.block_krylov_schur`);
        ``"auto"`` doubles it and solves again only if such a cluster fills the widest block.
    X0 : (n, p) array, optional
        Warm start (e.g. the previous frame's eigenvectors); ARPACK uses the sum of its
        columns as ``v0``.
    maxiter : int, optional
        Block method: maximum block solves; ARPACK: maximum restarts (then no retry).
    exact : (n, p) array, optional
        Exact eigenvectors known in advance (the constant function of a trivial bundle with
        Neumann conditions): the block method locks them from the start instead of
        rediscovering them, and their eigenvalues are their Rayleigh quotients. Left to
        ARPACK and the dense path otherwise.
    analyses : descriptors.linalg.factorization.Analyses, optional
        Symbolic analyses of sparsity patterns kept between calls: a CHOLMOD factorization of
        a matrix with a pattern seen before (every bundle of a mesh has the trivial bundle's)
        skips the ordering and symbolic factorization.

    Returns
    -------
    EigenResult

    Raises
    ------
    EigenSolverError
        k out of range, or no convergence (ARPACK: after one retry with a larger Krylov space).
    """
    if factorization not in FACTORIZATIONS:
        raise ValueError(f"factorization must be one of {FACTORIZATIONS}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}")
    t_start = time.perf_counter()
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
        total = time.perf_counter() - t_start
        secs = dict.fromkeys(("factorization", "solves", "products", "setup"), 0.0)
        secs.update(dense=total, total=total)
        return EigenResult(
            lam, X, residuals(A, B, lam, X, shift), shift, "dense", 0, 1, "dense", secs
        )

    # A bandwidth-reducing order (reverse Cuthill–McKee, cheap): the products with A and B
    # read their vectors with locality (a subdivided mesh's new vertices come last), and
    # CHOLMOD factorizes the reordered matrix faster too. The eigenvectors are returned in
    # the input order.
    perm = reverse_cuthill_mckee(sp.csr_matrix(A), symmetric_mode=True)
    A, B = A.tocsr()[perm][:, perm], B.tocsr()[perm][:, perm]
    dtype = np.complex128 if np.iscomplexobj(A) or np.iscomplexobj(B) else np.float64
    A, B = A.astype(dtype, copy=False), B.astype(dtype, copy=False)  # the Krylov basis' type
    clock = {"setup": time.perf_counter() - t_start, "products": 0.0}
    if X0 is not None:
        X0 = np.asarray(X0, dtype=dtype).reshape(n, -1)[perm]
    if v0 is not None:
        v0 = np.asarray(v0, dtype=dtype)[perm]
    if exact is not None:
        exact = np.asarray(exact, dtype=dtype).reshape(n, -1)[perm]
    res = _eigensolve_sparse(
        A, B, k, shift, factorization, tol, v0, ncv, method, block, X0, maxiter, exact, t_start,
        clock, analyses,
    )  # fmt: skip
    X = np.empty_like(res.eigenvectors)
    X[perm] = res.eigenvectors
    return replace(res, eigenvectors=X)


def _eigensolve_sparse(
    A,
    B,
    k,
    shift,
    factorization,
    tol,
    v0,
    ncv,
    method,
    block,
    X0,
    maxiter,
    exact,
    t_start,
    clock,
    analyses=None,
) -> EigenResult:
    n = A.shape[0]
    t0 = time.perf_counter()
    C = (A - shift * B).tocsc()
    clock["setup"] += time.perf_counter() - t0
    fac = _factorize(C, factorization, analyses)
    attempts = 0
    block = int(block)
    if block < 1:
        raise ValueError(f"block must be at least 1, got {block}")
    # A CHOLMOD factor proves A − σB positive definite, so σ is below the spectrum and the
    # wanted θ are the largest. SuperLU also factorizes indefinite matrices (a shift inside
    # the spectrum, after CHOLMOD refused it): there "auto" keeps to ARPACK, the reference.
    use_block = method == "block" or (method == "auto" and fac.kind == "cholmod")
    if use_block and k + 3 * block <= n:
        if X0 is None and v0 is not None:
            X0 = np.asarray(v0).reshape(n, 1)
        t0 = time.perf_counter()
        Bcsr = B.tocsr()  # the polishing's products with k vectors run row-wise
        if MostlyReal.worth_it(Bcsr):
            Bcsr = Bblock = MostlyReal(Bcsr)
        else:
            # blocks of a few columns: scipy's CSC product is faster than its CSR product
            # (about equal at 8 columns, slower at 16)
            Bblock = B.tocsc() if block <= 8 else Bcsr
        Aop = MostlyReal(A) if MostlyReal.worth_it(A) else A
        clock["setup"] += time.perf_counter() - t0
        Aop, Bcsr, Bblock = Timed(Aop, clock), Timed(Bcsr, clock), Timed(Bblock, clock)
        locked = None if exact is None else _exact_pairs(A, Bcsr, exact, shift)
        try:
            while True:
                attempts += 1
                theta, X, _ = block_krylov_schur(
                    Bblock,
                    fac.solve,
                    k,
                    block=block,
                    ncv=ncv,
                    tol=tol if tol > 0 else BLOCK_TOL,
                    maxiter=maxiter,
                    X0=X0,
                    locked=locked,
                )
                lam = shift + 1.0 / theta
                idx = np.argsort(lam)
                lam, X = lam[idx], permute_columns(X, idx)
                # The block widened during the run while a cluster below the k-th eigenvalue
                # filled it; one that fills the widest block may still hide copies (copies
                # of the k-th eigenvalue itself change none of the k)
                widest = widest_block(k, block, basis_size(n, k, block, ncv))
                wide = cluster_below_kth(lam) >= widest and k + 6 * block <= n
                if not wide or method == "block":
                    break
                log.info("a cluster fills a block of %d: again with %d", block, 2 * block)
                block *= 2
            lam, X, res = polish(Aop, Bcsr, lam, X, shift, fac)
            return timed_result(lam, X, res, shift, fac, attempts, "block", t_start, clock)
        except KrylovError as exc:
            if method == "block":
                raise EigenSolverError(str(exc)) from None
            log.warning("%s; falling back to ARPACK", exc)
    if v0 is None and X0 is not None:
        v0 = np.asarray(X0).reshape(n, -1).sum(axis=1)
    return arpack_eigensolve(A, B, k, shift, fac, tol, v0, ncv, maxiter, attempts, t_start, clock)


def _exact_pairs(A, B, V, shift) -> tuple[np.ndarray, np.ndarray]:
    """θ = 1/(λ − σ) and B-orthonormal vectors of known exact eigenvectors ``V``."""
    V = np.asarray(V, dtype=np.float64).reshape(A.shape[0], -1)
    M = V.T @ (B @ V)
    L = np.linalg.cholesky(0.5 * (M + M.T))
    V = sla.solve_triangular(L, V.T, lower=True).T
    H = V.T @ (A @ V)
    lam, U = eigh(0.5 * (H + H.T))
    return 1.0 / (lam - shift), np.ascontiguousarray(V @ U)


def cluster_below_kth(lam: np.ndarray, rtol: float = 1e-8) -> int:
    """:func:`largest_cluster` of the sorted ``lam`` without the cluster of the last value."""
    return largest_cluster(lam[lam < lam[-1] - rtol * max(abs(lam[-1]), 1e-300)], rtol)


def largest_cluster(lam: np.ndarray, rtol: float = 1e-8) -> int:
    """Size of the largest run of sorted eigenvalues equal to ``rtol`` (relative)."""
    if lam.size < 2:
        return int(lam.size)
    scale = np.maximum(np.abs(lam[1:]), 1e-8 * float(np.abs(lam).max()))
    same = np.diff(lam) <= rtol * scale
    best = run = 1
    for s in same:
        run = run + 1 if s else 1
        best = max(best, run)
    return best
