"""Generalized symmetric eigensolver A f = λ B f by shift-invert Lanczos.

A − σB (σ < 0, so SPD for A positive semidefinite) is factorized once with CHOLMOD, called
through its C interface in cholespy's library (:mod:`descriptors.linalg.cholmod`: one METIS ordering
and symbolic analysis per sparsity pattern, shared by every matrix with that pattern, e.g. all
bundles of a mesh; cholespy's own class when that interface cannot be used), or with SuperLU
when cholespy is unavailable or CHOLMOD refuses the matrix. Two Krylov methods iterate on the
factorization:

- ``"block"`` (what ``"auto"`` uses): thick-restart block Lanczos in the B-inner product
  (:mod:`descriptors.linalg.krylov`). It solves blocks of right-hand sides, which CHOLMOD does 2×
  faster per column than single vectors, and its dense work is BLAS-3 with one pass over the
  basis per step. Pairs whose residual stays above :data:`POLISH_RESIDUAL` get one step of
  inverse iteration and a Rayleigh–Ritz with the others.
- ``"arpack"``: ``scipy.sparse.linalg.eigsh`` (implicitly restarted Lanczos, one vector at a
  time), the reference, and the fallback of the block method. On 100k unknowns its own
  single-vector reorthogonalization was 76 % of its time (memory-bound BLAS-2).

Small problems go to LAPACK's dense generalized solver.

Complex Hermitian problems (flat U(1) bundles) take the same paths: the factorization is of
the real symmetric embedding ``[[Re C, −Im C], [Im C, Re C]]`` of ``C = A − σB`` (2n real
unknowns, SPD when C is), and one complex solve is one real solve of the embedding, while the
Krylov method works on n complex unknowns and finds each eigenvalue once per complex
multiplicity.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from descriptors.linalg import cholmod
from descriptors.linalg.cholmod import Analyses
from descriptors.linalg.krylov import (
    DEFAULT_BLOCK,
    KrylovError,
    block_krylov_schur,
    column_dots,
    conj_t,
    herm_dot,
    permute_columns,
)

log = logging.getLogger(__name__)

# Below this many unknowns a dense LAPACK solve is faster and never fails to converge.
DENSE_LIMIT = 600

FACTORIZATIONS = ("auto", "cholmod", "superlu", "dense")
METHODS = ("auto", "block", "arpack")

# Ritz tolerance of the block method, ‖T x − θ x‖_B <= tol θ. Against ARPACK (tol = 0), 1e-10
# gave the same eigenvalues as 1e-11 (4e-15 relative on the 100k sphere) and the same largest
# residual after polishing (3.2e-10 there, 5.0e-10 on four 89k genus-2 bundles), with 3 % and
# 2 % fewer solves (229 vs 237, 785 vs 801); the pairs left above POLISH_RESIDUAL are polished.
BLOCK_TOL = 1e-10
# Pairs with a relative residual above this get one inverse-iteration step (see _polish).
POLISH_RESIDUAL = 5e-10
# Rows per block of the residual norms: a block of k = 50 columns fits in the core's L2.
_RESIDUAL_ROWS = 2048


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
    (360 of 141k entries on a 20k-vertex torus). The real entries act on the real view of a
    complex block as a real CSR product on twice the columns, which moves half the bytes of
    a complex product; the complex rest is a product with a few hundred entries.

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


class _Timed:
    """A sparse matrix whose products with vectors and blocks are timed into ``clock``."""

    def __init__(self, M, clock: dict):
        self.M, self.clock = M, clock
        self.shape, self.dtype = M.shape, M.dtype

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        out = self.M @ X
        self.clock["products"] += time.perf_counter() - t0
        return out


class _Factor:
    """Solve with (A − σB) by CHOLMOD or SuperLU, counting solves (columns).

    A complex Hermitian ``C`` is factorized through its real embedding (CHOLMOD's own complex
    factor solved 3x slower than the embedding's, 4.2-4.8 vs 1.6 ms per column at 20k
    unknowns, measured); ``solve`` then takes and returns complex arrays.
    """

    def __init__(self, C: sp.csc_matrix, kind: str, analyses: Analyses | None = None):
        t0 = time.perf_counter()
        self.n = C.shape[0]
        self.solves = 0
        self.seconds = 0.0  # time spent in solves
        self.kind = kind
        self._chol = self._cholespy = self._lu = None
        self.embedded = np.iscomplexobj(C)
        if self.embedded:
            C = real_embedding(C)
        if kind == "cholmod" and cholmod.load() is not None:
            low = cholmod.Lower(C)  # one lower triangle for the pattern check and the factor
            self._chol = cholmod.Factor(low, analyses.of(low) if analyses is not None else None)
        else:
            if kind == "cholmod":
                from cholespy import CholeskySolverD, MatrixType

                C = sp.tril(C, format="csc")  # cholespy reads the lower triangle only
                self._cholespy = CholeskySolverD(
                    C.shape[0],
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
        self.factor_seconds = time.perf_counter() - t0

    def solve(self, b: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        self.solves += 1 if b.ndim == 1 else b.shape[1]
        if self.embedded:
            b = np.concatenate([b.real, b.imag])
        if self._chol is not None:
            x = self._chol.solve(b)
        elif self._cholespy is not None:
            b = np.ascontiguousarray(b, dtype=np.float64)
            x = np.zeros_like(b)
            self._cholespy.solve(b, x)
        else:
            x = self._lu.solve(b)
        if self.embedded:
            z = np.empty(x[: self.n].shape, dtype=np.complex128)
            z.real, z.imag = x[: self.n], x[self.n :]
            x = z
        self.seconds += time.perf_counter() - t0
        return x


def _factor(C: sp.csc_matrix, factorization: str, analyses: Analyses | None = None) -> _Factor:
    if factorization in ("auto", "cholmod"):
        try:
            return _Factor(C, "cholmod", analyses)
        except ImportError:
            if factorization == "cholmod":
                raise EigenSolverError(
                    "cholespy is not installed; use factorization='superlu'"
                ) from None
        except ValueError as exc:
            if factorization == "cholmod":
                raise EigenSolverError(f"CHOLMOD failed: {exc}") from None
            log.info("CHOLMOD refused A - sigma B (%s); falling back to SuperLU", exc)
    try:
        return _Factor(C, "superlu")
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        raise EigenSolverError(
            f"A - sigma B is singular ({exc}): the shift is an eigenvalue; choose another shift"
        ) from None


def residuals(A, B, lam: np.ndarray, X: np.ndarray, shift: float) -> np.ndarray:
    """Relative residuals ‖A f − λ B f‖ / (max(|λ|, |σ|, 1e-8 max|λ|) ‖B f‖) of each column.

    The floor keeps the residual of a zero eigenvalue meaningful when σ = 0.
    """
    return _residual_norms(A @ X, B @ X, lam, shift)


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
        Block size of the block method. ``"auto"`` doubles it and solves again while a cluster
        of equal eigenvalues (to 1e-8) is as large as the block: a block Krylov space sees at
        most ``block`` copies of an exactly repeated eigenvalue.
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
    analyses : descriptors.linalg.cholmod.Analyses, optional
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

    # A bandwidth-reducing order (reverse Cuthill–McKee, 13 ms at 89k): the products with A
    # and B read their vectors with locality (B @ W 35 % faster on a subdivided mesh, whose
    # new vertices come last), and CHOLMOD's factorization of the reordered matrix was 25 %
    # faster too (0.72 vs 0.95 s, measured). The eigenvectors are returned in the input order.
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
    fac = _factor(C, factorization, analyses)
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
            # a block of 4 columns: scipy's CSC product is faster than its CSR product
            # (1.69 vs 2.03 ms at n = 100k, P1 mass matrix; equal at 8 columns, slower at 16)
            Bblock = B.tocsc() if block <= 8 else Bcsr
        Aop = MostlyReal(A) if MostlyReal.worth_it(A) else A
        clock["setup"] += time.perf_counter() - t0
        Aop, Bcsr, Bblock = _Timed(Aop, clock), _Timed(Bcsr, clock), _Timed(Bblock, clock)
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
                # a cluster as wide as the block may hide more copies of the eigenvalue
                wide = largest_cluster(lam) >= block and k + 6 * block <= n
                if not wide or method == "block":
                    break
                log.info("a cluster fills a block of %d: again with %d", block, 2 * block)
                block *= 2
            lam, X, res = _polish(Aop, Bcsr, lam, X, shift, fac)
            return _result(lam, X, res, shift, fac, attempts, "block", t_start, clock)
        except KrylovError as exc:
            if method == "block":
                raise EigenSolverError(str(exc)) from None
            log.warning("%s; falling back to ARPACK", exc)
    if v0 is None and X0 is not None:
        v0 = np.asarray(X0).reshape(n, -1).sum(axis=1)
    return _arpack(A, B, k, shift, fac, tol, v0, ncv, maxiter, attempts, t_start, clock)


def _exact_pairs(A, B, V, shift) -> tuple[np.ndarray, np.ndarray]:
    """θ = 1/(λ − σ) and B-orthonormal vectors of known exact eigenvectors ``V``."""
    V = np.asarray(V, dtype=np.float64).reshape(A.shape[0], -1)
    M = V.T @ (B @ V)
    L = np.linalg.cholesky(0.5 * (M + M.T))
    V = sla.solve_triangular(L, V.T, lower=True).T
    H = V.T @ (A @ V)
    lam, U = np.linalg.eigh(0.5 * (H + H.T))
    return 1.0 / (lam - shift), np.ascontiguousarray(V @ U)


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


def _result(lam, X, res, shift, fac, attempts, method, t_start, clock) -> EigenResult:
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


def _polish(A, B, lam, X, shift, fac):
    """Residuals of the pairs, after one inverse-iteration step for those above the target.

    A Ritz vector of the shift-invert operator carries rounding in its high-frequency part,
    which ``A`` amplifies by up to λ_max; one more application of ``(A − σB)^{-1} B`` damps
    it by λ/λ_max. The polished vectors are made B-orthogonal to the others and put through
    Rayleigh–Ritz among themselves: their coupling to the others through A is those others'
    residuals (below the target), so leaving it out moves no residual above the target.
    """
    AX, BX = A @ X, B @ X
    res = _residual_norms(AX, BX, lam, shift)
    bad = np.flatnonzero(res > POLISH_RESIDUAL)
    if not bad.size:
        return lam, X, res
    Y = fac.solve(np.ascontiguousarray(BX[:, bad]))
    for _ in range(2):  # B-orthogonal to the pairs that stay (no copy of them)
        c = herm_dot(BX, Y)
        c[bad] = 0.0
        Y -= X @ c
        # Y ≈ θ x with ‖x‖_B = 1: when the pass removed little of that (the other pairs are
        # nearly exact), what it left is rounding of what it removed, and one pass is enough
        if np.all(np.linalg.norm(c, axis=0) <= 0.5 / np.abs(lam[bad] - shift)):
            break
    BY = B @ Y
    M = herm_dot(Y, BY)
    L = np.linalg.cholesky(0.5 * (M + conj_t(M)))
    Li = conj_t(sla.solve_triangular(L, np.eye(L.shape[0]), lower=True))
    Y, BY = Y @ Li, BY @ Li
    AY = A @ Y
    H = herm_dot(Y, AY)
    mu, U = np.linalg.eigh(0.5 * (H + conj_t(H)))
    X[:, bad], lam = Y @ U, lam.copy()
    lam[bad] = mu
    res = res.copy()
    res[bad] = _residual_norms(AY @ U, BY @ U, mu, shift)
    order = np.argsort(lam, kind="stable")
    log.debug("polished %d eigenpairs; max residual %.1e", bad.size, res.max())
    return lam[order], np.ascontiguousarray(permute_columns(X, order)), res[order]


def _residual_norms(AX, BX, lam, shift) -> np.ndarray:
    # Row block by row block: the residual's block stays in cache, and there is no n x k
    # temporary (40 MB at n = 100k, k = 50, whose fresh pages cost more than the arithmetic)
    n, k = BX.shape
    rr, bb = np.zeros(k), np.zeros(k)
    buf = np.empty((min(n, _RESIDUAL_ROWS), k), dtype=np.result_type(AX, BX, lam))
    for r0 in range(0, n, _RESIDUAL_ROWS):
        r1 = min(n, r0 + _RESIDUAL_ROWS)
        R, BXr = buf[: r1 - r0], BX[r0:r1]
        np.multiply(BXr, lam[None, :], out=R)
        np.subtract(AX[r0:r1], R, out=R)
        rr += column_dots(R, R)
        bb += column_dots(BXr, BXr)
    floor = max(abs(shift), 1e-8 * float(np.abs(lam).max(initial=0.0)))
    scale = np.maximum(np.abs(lam), floor) * np.sqrt(bb)
    return np.sqrt(rr) / np.where(scale > 0, scale, 1.0)


def _arpack(A, B, k, shift, fac, tol, v0, ncv, maxiter, attempts, t_start, clock) -> EigenResult:
    n = A.shape[0]
    op = spla.LinearOperator((n, n), matvec=fac.solve, matmat=fac.solve, dtype=A.dtype)
    Bt = _Timed(B, clock)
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
    res = residuals(_Timed(A, clock), Bt, lam, X, shift)
    return _result(lam, X, res, shift, fac, attempts, "arpack", t_start, clock)
