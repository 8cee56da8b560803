"""Generalized symmetric eigensolver A f = λ B f by shift-invert Lanczos.

A − σB (σ < 0, so SPD for A positive semidefinite) is factorized once with CHOLMOD through
cholespy, or with SuperLU when cholespy is unavailable or refuses the matrix. Two Krylov
methods iterate on the factorization:

- ``"block"``: a block Krylov–Schur (thick-restart block Lanczos) in the B-inner
  product with full reorthogonalization. It solves ``block`` right-hand sides per call, which
  CHOLMOD does 2–2.5× faster per column than single solves, and its dense work is BLAS-3.
- ``"arpack"`` (what ``"auto"`` uses): ``scipy.sparse.linalg.eigsh`` (implicitly restarted
  Lanczos, one vector at a time), the reference, and the fallback of the block method. On
  the benchmark (2 cores, n = 100k) it needed fewer solves than the block method (154 vs
  272) and ran faster, so the block method stays an option (``method="block"``).

Small problems go to LAPACK's dense generalized solver.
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
METHODS = ("auto", "block", "arpack")

# Default block size of the block method: CHOLMOD's per-column solve time stops improving
# beyond ~8-16 columns, and a block must be at least as large as the largest eigenvalue
# multiplicity expected (8 on a square flat torus) for exact-arithmetic Krylov to see it.
DEFAULT_BLOCK = 8
# Smallest n at which method="auto" picks the block method; None: never. The full benchmark
# (bench/results.md, genus-2 100k, 2 cores) measured the block method slower than ARPACK
# (solve 12.6 s vs 10.1 s, 272 vs 154 solves) and heavier (ncv = 5k basis), so auto is ARPACK.
BLOCK_MIN: int | None = None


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
    BX = B @ X
    R = A @ X - BX * lam[None, :]
    floor = max(abs(shift), 1e-8 * float(np.abs(lam).max(initial=0.0)))
    scale = np.maximum(np.abs(lam), floor) * np.linalg.norm(BX, axis=0)
    return np.linalg.norm(R, axis=0) / np.where(scale > 0, scale, 1.0)


def _borthonormalize(
    W: np.ndarray,
    B: sp.spmatrix,
    rng: np.random.Generator,
    Q: np.ndarray | None = None,
    ref: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """B-orthonormalize the columns of ``W`` (already B-orthogonal to ``Q``): ``W = Wn @ R``.

    Cholesky QR twice; directions below rounding level (B-norm under 1e-10 ``ref``, default
    the largest column norm) are replaced by random vectors B-orthogonal to ``Q`` and to the
    rest, with zero rows in ``R`` (deflation).
    """
    b = W.shape[1]
    R = np.eye(b)
    for it in range(2):
        M = W.T @ (B @ W)
        M = 0.5 * (M + M.T)
        s, U = np.linalg.eigh(M)
        if it == 0 and ref is None:
            ref = float(np.sqrt(max(np.diag(M).max(), 1e-300)))
        keep = s > (1e-10 * ref) ** 2 if it == 0 else s > 1e-24 * max(s[-1], 1e-300)
        if keep.all():
            try:
                Rc = np.linalg.cholesky(M).T  # M = Rc^T Rc
            except np.linalg.LinAlgError:  # numerically indefinite: treat as rank deficient
                keep = s > 1e-14 * max(s[-1], 1e-300)
            else:
                W = sla.solve_triangular(Rc, W.T, trans="T", lower=False).T
                R = Rc @ R
                continue
        # Rank deficient: keep the well-determined directions, refill the rest at random.
        sq = np.sqrt(s[keep])
        Wk = (W @ U[:, keep]) / sq[None, :]
        Rk = sq[:, None] * U[:, keep].T
        Z = rng.standard_normal((W.shape[0], b - Wk.shape[1]))
        basis = Wk if Q is None else np.hstack([Q, Wk])
        for _ in range(2):
            Z -= basis @ (basis.T @ (B @ Z))
        Zn, _ = _borthonormalize(Z, B, rng)
        W = np.hstack([Wk, Zn])
        R = np.vstack([Rk, np.zeros((b - Wk.shape[1], b))]) @ R
    return np.ascontiguousarray(W), R


def block_krylov_schur(
    B: sp.spmatrix,
    solve,
    k: int,
    block: int = DEFAULT_BLOCK,
    ncv: int | None = None,
    tol: float = 1e-13,
    maxiter: int | None = None,
    X0: np.ndarray | None = None,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Largest eigenpairs θ of T = solve∘B (self-adjoint in the B-inner product).

    Thick-restart block Lanczos with full reorthogonalization: the basis ``Q`` is kept
    B-orthonormal and ``T Q[:, :m] = Q[:, :m + b] G`` is maintained exactly, so Rayleigh–Ritz
    is on ``G[:m, :m]`` and the residual of a Ritz pair (θ, Q y) is ``‖G[m:, :m] y‖_B``.

    Parameters
    ----------
    B : sparse (n, n)
        Inner product (mass matrix).
    solve : callable
        ``solve(R)`` for an (n, b) C-contiguous block returns ``(A − σB)^{-1} R``.
    k : int
        Eigenpairs wanted.
    block : int
        Right-hand sides per solve.
    ncv : int, optional
        Basis size before a thick restart (default ``max(5k, k + 8 block)``).
    tol : float
        Converged when ``‖T x − θ x‖_B <= tol·θ``.
    maxiter : int, optional
        Maximum number of block solves (default ``max(100, 20 k / block)``).
    X0 : (n, p) array, optional
        Start block (e.g. eigenvectors of a nearby problem); random columns fill it up to
        ``block`` columns.
    seed : int
        Seed of the random start.

    Returns
    -------
    theta : (k,) array, descending
    X : (n, k) array, B-orthonormal
    steps : int
        Block solves performed.

    Raises
    ------
    EigenSolverError
        If ``maxiter`` block solves do not converge all ``k`` pairs.
    """
    n = B.shape[0]
    rng = np.random.default_rng(seed)
    start = rng.standard_normal((n, block))
    if X0 is not None:
        X0 = np.asarray(X0, dtype=np.float64).reshape(n, -1)
        # Random combinations of the previous eigenvectors fill half the start block, random
        # vectors the rest. (Starting from all k columns made every block step cost k solves
        # and was 3x slower than a cold start, measured; a start inside an invariant subspace
        # deflates, and the deflation path is the least tested one.)
        m = max(1, block // 2)
        X0 = X0 @ rng.standard_normal((X0.shape[1], m))
        start = np.hstack([X0, start[:, : block - m]])
    b0 = start.shape[1]
    if ncv is None:
        # measured (100k sphere, k=50): ncv 300 at block 8 was 0.75x ARPACK, ncv ~2k-2.5k
        # restarted so often that it was slower than ARPACK
        ncv = max(5 * k, k + 8 * block)
    ncv = min(n, max(ncv, k + 2 * block, 3 * b0))
    if maxiter is None:
        maxiter = max(100, 20 * k // block)
    cap = ncv + b0 + block
    Q = np.zeros((n, cap), order="F")
    G = np.zeros((cap, cap))
    Wn, _ = _borthonormalize(start, B, rng)
    Q[:, :b0] = Wn
    nq, ndone, steps = b0, 0, 0
    while True:
        # Extend: T applied to the pending block Q[:, ndone:nq].
        bs = nq - ndone
        W = solve(np.ascontiguousarray(B @ Q[:, ndone:nq]))
        steps += 1
        Qa = Q[:, :nq]
        BW = B @ W
        ref = float(np.sqrt(max(np.einsum("ij,ij->j", W, BW).max(), 1e-300)))
        h = Qa.T @ BW
        W -= Qa @ h
        h2 = Qa.T @ (B @ W)  # second pass: full reorthogonalization to working precision
        W -= Qa @ h2
        h += h2
        Wn, R = _borthonormalize(W, B, rng, Qa, ref)
        if np.linalg.svd(R, compute_uv=False).min() < 1e-3 * ref:
            # Near breakdown (e.g. a warm start close to an invariant subspace): normalizing
            # amplified the rounding left along Q, so orthogonalize once more (DGKS).
            h3 = Qa.T @ (B @ Wn)
            Wn -= Qa @ h3
            Wn, R2 = _borthonormalize(Wn, B, rng, Qa, 1.0)
            h += h3 @ R
            R = R2 @ R
        G[:nq, ndone:nq] = h
        G[nq : nq + bs, ndone:nq] = R
        Q[:, nq : nq + bs] = Wn
        ndone, nq = nq, nq + bs
        if ndone < k:
            continue
        H = G[:ndone, :ndone]
        theta, Y = np.linalg.eigh(0.5 * (H + H.T))
        theta, Y = theta[::-1], Y[:, ::-1]
        res = np.linalg.norm(G[ndone:nq, :ndone] @ Y[:, :k], axis=0)
        nconv = int(np.argmin(np.append(res <= tol * np.abs(theta[:k]), False)))
        if nconv >= k:
            X = Q[:, :ndone] @ Y[:, :k]
            return theta[:k].copy(), X, steps
        if steps >= maxiter:
            raise EigenSolverError(
                f"block eigensolver converged {nconv} of {k} eigenpairs in {steps} block "
                f"solves (maxiter={maxiter}); try a larger ncv or maxiter"
            )
        if nq + bs > ncv + b0 + block:
            # Thick restart (Krylov–Schur): keep the best Ritz vectors and the pending block.
            p = min(ndone - 1, k + max(bs, (ncv - k - bs) // 2))
            keepQ = Q[:, :ndone] @ Y[:, :p]
            pend = Q[:, ndone:nq].copy()
            Gb = G[ndone:nq, :ndone] @ Y[:, :p]
            Q[:, :p] = keepQ
            Q[:, p : p + bs] = pend
            del keepQ, pend
            G[:] = 0.0
            G[:p, :p] = np.diag(theta[:p])
            G[p : p + bs, :p] = Gb
            ndone, nq = p, p + bs
            log.debug("block Krylov-Schur restart: kept %d Ritz vectors, %d converged", p, nconv)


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
        Relative tolerance on the shift-invert residual ``‖T x − θ x‖_B / θ``
        (0: ARPACK's machine precision; the block method then uses 1e-13).
    v0 : (n,) array, optional
        ARPACK start vector (default: a fixed pseudo-random vector, for reproducibility); for
        the block method, the first column of the start block.
    ncv : int, optional
        Krylov basis size (ARPACK default ``max(2k + 1, 20)``; block default
        ``max(5k, k + 8 block)``).
    method : {"auto", "block", "arpack"}
        ``"auto"``: ARPACK; block Krylov–Schur from :data:`BLOCK_MIN` unknowns on if that is
        set (falling back to ARPACK if it does not converge).
    block : int
        Block size of the block method.
    X0 : (n, p) array, optional
        Warm start for the block method (e.g. the previous frame's eigenvectors); ARPACK uses
        the sum of its columns as ``v0``.
    maxiter : int, optional
        Block method: maximum block solves; ARPACK: maximum restarts (then no retry).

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
    attempts = 0
    # The block method needs room for k vectors plus a few blocks; "auto" uses it from
    # BLOCK_MIN unknowns on, if set (ARPACK was faster at 10k and 100k, measured).
    use_block = method == "block" or (method == "auto" and BLOCK_MIN is not None and n >= BLOCK_MIN)
    if use_block and k + 3 * block <= n:
        attempts += 1
        if X0 is None and v0 is not None:
            X0 = np.asarray(v0, dtype=np.float64).reshape(n, 1)
        try:
            theta, X, _ = block_krylov_schur(
                B,
                fac.solve,
                k,
                block=block,
                ncv=ncv,
                tol=tol if tol > 0 else 1e-13,
                maxiter=maxiter,
                X0=X0,
            )
            lam = shift + 1.0 / theta
            idx = np.argsort(lam)
            lam, X = lam[idx], X[:, idx]
            return EigenResult(
                lam, X, residuals(A, B, lam, X, shift), shift, fac.kind, fac.solves, attempts
            )
        except EigenSolverError as exc:
            if method == "block":
                raise
            log.warning("%s; falling back to ARPACK", exc)
    if v0 is None and X0 is not None:
        v0 = np.asarray(X0, dtype=np.float64).reshape(n, -1).sum(axis=1)
    return _arpack(A, B, k, shift, fac, tol, v0, ncv, maxiter, attempts)


def _arpack(A, B, k, shift, fac, tol, v0, ncv, maxiter, attempts) -> EigenResult:
    n = A.shape[0]
    op = spla.LinearOperator((n, n), matvec=fac.solve, matmat=fac.solve, dtype=np.float64)
    if v0 is None:
        v0 = np.random.default_rng(0).standard_normal(n)
    ncv0 = min(n - 1, max(2 * k + 1, 20)) if ncv is None else ncv
    tries = ((ncv0, 20 * n), (min(n - 1, 2 * ncv0 + 20), 100 * n))
    if maxiter is not None:
        tries = ((ncv0, maxiter),)
    for ncv_try, maxit in tries:
        attempts += 1
        try:
            lam, X = spla.eigsh(
                A, k=k, M=B, sigma=shift, which="LM", OPinv=op, mode="normal",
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
    lam, X = lam[idx], X[:, idx]
    return EigenResult(
        lam, X, residuals(A, B, lam, X, shift), shift, fac.kind, fac.solves, attempts
    )
