"""Thick-restart block Lanczos (block Krylov–Schur) for a shift-invert operator.

``T = (A − σB)^{-1} B`` is self-adjoint in the B-inner product; its largest eigenvalues θ are
the eigenvalues λ = σ + 1/θ of A f = λ B f nearest above σ. The method keeps a B-orthonormal
basis ``Q`` (contiguous columns) and the exact relation ``T Q[:, :m] = Q[:, :m + b] G``,
so Rayleigh–Ritz is on the small matrix ``G[:m, :m]`` and the residual of a Ritz pair is read
off ``G`` without touching the basis. A complex Hermitian ``B`` (flat U(1) bundles) makes the
basis complex and every transpose a conjugate transpose; the θ stay real.

Where the dense work goes, and why it is shaped this way (measurements: docs/benchmarks.md,
"Why the block Krylov method is built this way"):

- Each step solves one block of ``b`` right-hand sides (CHOLMOD solves blocks faster per
  column than single vectors) and costs two sparse products with B.
- The structural Lanczos coefficients (previous block, or the kept Ritz vectors after a
  restart) are known from ``G`` and subtracted without reading the basis; the diagonal block
  needs only the pending block's B-image, which the solve's right-hand side already holds.
- What is left is rounding, along every basis vector: a single classical Gram–Schmidt pass
  over the whole basis removes it (two reads of the basis, BLAS-3), and a second pass runs
  only when that pass removed a noticeable part of the norm (the DGKS criterion). Two full
  passes per step, as a plain block Lanczos does, cost twice as much for nothing. Every
  other step the pass leaves out the older active columns, where rounding grows slowly.
  What the pass finds is rounding-sized, so it is subtracted through a single-precision copy
  of the basis (half the bytes of the second read); the coefficients are found in double.
- The basis is bounded (thick restart); converged Ritz vectors are locked at a restart, so
  the restart's basis rotation only touches the active part.
- A cluster of exactly repeated eigenvalues can have no more copies in the basis than the
  random columns it started from: when the converged Ritz values show a cluster that fills
  them, random columns join the pending block (no solve from scratch with a wider block).
- Every product over the n rows of the basis runs in panels of rows sized from the core's
  caches (:mod:`descriptors.linalg.blocks`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from descriptors.linalg.blocks import (
    conj_t,
    herm_dot,
    inner,
    panel_sizes,
    permute_columns,
    subtract,
)
from descriptors.linalg.pages import mapped_empty
from descriptors.linalg.small_eigh import eigh

log = logging.getLogger(__name__)

# Blocks of 4: CHOLMOD solves 4-16 right-hand sides at about the same cost per column, and
# blocks of 4 converged in fewer column solves than wider ones on the benchmark meshes. A
# block sees at most ``block`` copies of an exactly repeated eigenvalue, so eigensolve retries
# with a wider block when a cluster fills one.
DEFAULT_BLOCK = 4

# DGKS: reorthogonalize again when the pass removed more than this fraction of the norm.
_DGKS = 0.7
# What a pass removes along an old active column is rounding; left in place for one step it
# stays as a loss of orthogonality of that order, which moves the k-th Ritz value by about
# that times (largest θ / k-th θ). So every other pass may leave the old active columns out
# while that ratio is at most this. The locked columns and the last two blocks are always in
# the pass. A dominant θ (the trivial bundle's λ0 = 0 when it is not locked from the start)
# keeps every pass full until it is locked.
_SKIP_RATIO = 200.0
# After a partial pass, the next full pass sees what it left out grown by one step. Past this
# bound (relative to the new vector) the growth is too fast, and the passes stay full for the
# rest of the run.
_SKIP_GROWN = 1e-9
# A pass's coefficients at most this times the column's B-norm go through the single-precision
# basis: the product's relative error (float32, ~6e-8 per term, over at most a few hundred
# terms) then stays below 1e-15 of the column.
_SHADOW = 1e-9
# Blocks with a Gram matrix better conditioned than this skip CholQR's orthogonality check.
_CHOLQR_COND = 50.0
# The worst wanted Ritz residual, relative to its tolerance, fell by far less than this per
# step on the benchmark meshes. Assuming at most this factor per step, a Rayleigh–Ritz step is
# skipped while no pair can have converged since the last one (restarts never skip it).
_RR_DECAY = 100.0
# Repeated eigenvalues: in exact arithmetic a Krylov space started from ``d`` random columns
# holds at most ``d`` copies of an eigenvalue, so a cluster of ``c >= d`` equal Ritz values may
# hide more copies (rounding supplies some, unreliably: blocks of 2 missed a fifth copy on
# the icosphere). When such a cluster appears, random columns join the pending block until
# ``d > c`` (the block widens for the rest of the run), instead of solving again from scratch
# with a wider block. Only a cluster above the k-th Ritz value counts: more copies of the
# k-th value change none of the k eigenvalues.
# Ritz values equal to this (relative) are copies of one eigenvalue, as in
# :func:`descriptors.linalg.eigen.largest_cluster`.
_CLUSTER_RTOL = 1e-8
# A Ritz pair counts in a cluster once its residual is below this times θ: its Ritz value is
# then accurate to about the square of it, well within _CLUSTER_RTOL.
_CLUSTER_RES = 1e-5
# After the block widened, the run returns only after this many more block solves, so that a
# copy the new columns reveal has become a Ritz value of the wanted set (a hidden copy lies
# above the k-th value, where the new columns' Krylov space converges first).
_WIDEN_STEPS = 6
# LAPACK's triangular inverse, without solve_triangular's checks (costly at this size)
_TRTRI = {"d": sla.lapack.dtrtri, "D": sla.lapack.ztrtri}


class KrylovError(RuntimeError):
    """The block Krylov–Schur iteration did not converge."""


def _remove(
    W: np.ndarray, Q: np.ndarray, Q32: np.ndarray, h: np.ndarray, norms: np.ndarray
) -> None:
    """``W −= Q h`` for rounding-sized ``h``, through the single-precision copy of the basis.

    ``h`` is what a Gram–Schmidt pass found along the basis, some 1e-11 of the columns'
    B-norms ``norms``: the product then needs only about 1e-6 relative accuracy to leave ``W``
    exact to double precision, and reading the basis in single precision halves the pass's
    second read. Larger ``h`` (a start block, a deflated direction) goes through the
    double-precision basis.
    """
    if np.abs(h).max(initial=0.0) <= _SHADOW * norms.min(initial=np.inf):
        subtract(W, Q32, h)
    else:
        subtract(W, Q, h)


def _chol_qr(
    W: np.ndarray,
    BW: np.ndarray,
    B: sp.spmatrix,
    Q: np.ndarray,
    rng: np.random.Generator,
    out: np.ndarray | None = None,
    M: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """B-orthonormalize the columns of ``W`` (already B-orthogonal to the columns of ``Q``).

    Returns ``Wn, BWn, R`` with ``W = Wn R``; ``Wn`` is written into ``out`` (an F-ordered
    block of the basis) when given; ``M`` is ``Wᴴ B W`` when the caller knows it. The columns
    are scaled to unit B-norm first, so a column that is tiny next to the others (an
    eigenvector already in the basis, seen again) is still resolved. Directions that are
    linearly dependent on the others are replaced by random columns B-orthogonal to ``Q`` and
    to the rest (deflation), with zero rows in ``R``.
    """
    b = W.shape[1]
    if M is None:
        M = herm_dot(W, BW)
    d = np.sqrt(np.maximum(np.diag(M).real, 0.0))
    dinv = np.divide(1.0, d, out=np.zeros_like(d), where=d > 0)
    Ms = dinv[:, None] * (0.5 * (M + conj_t(M))) * dinv[None, :]
    L = None
    try:
        L = np.linalg.cholesky(Ms)
        if np.diag(L).real.min() < 1e-6:  # nearly dependent: CholQR would lose orthogonality
            L = None
    except np.linalg.LinAlgError:
        pass
    if L is not None:
        # a b x b triangular inverse and one GEMM: cheaper than a triangular solve with n
        # right-hand sides, and as accurate at this size
        Linv, _ = _TRTRI[L.dtype.char](L, lower=1)
        Li = dinv[:, None] * conj_t(Linv)
        # Wn F-ordered: it goes into the basis' columns
        if out is None:
            Wn = (Li.T @ W.T).T
        else:
            Wn = out
            np.matmul(Li.T, W.T, out=out.T)
        # a real BWn F-ordered, as CHOLMOD takes the next right-hand side (no copy there); a
        # complex one C-ordered, for herm_dot's real views
        BWn = (Li.T @ BW.T).T if np.isrealobj(BW) else BW @ Li
        R = conj_t(L) * d[None, :]
        # CholQR loses orthogonality like u·cond(Ms)² at worst (about u·cond(Ms) measured on
        # the benchmark meshes): below _CHOLQR_COND it cannot reach the 1e-12 of the check
        s = np.linalg.eigvalsh(Ms)
        if s[-1] > _CHOLQR_COND * s[0] and np.abs(herm_dot(Wn, BWn) - np.eye(b)).max() > 1e-12:
            Wn, BWn, R2 = _chol_qr(Wn.copy(order="F"), B @ Wn, B, Q, rng, out)  # once more
            R = R2 @ R
        return Wn, BWn, R
    # Rank deficient: keep the well-determined directions, refill the rest at random.
    s, U = eigh(Ms)
    keep = s > 1e-10 * max(s[-1], 1e-300)
    sq = np.sqrt(s[keep])
    Wk = W @ ((dinv[:, None] * U[:, keep]) / sq[None, :])
    Rk = (sq[:, None] * conj_t(U[:, keep])) * d[None, :]
    # dividing by small singular values amplified what was left along Q
    for _ in range(2):
        Wk -= Q @ inner(Q, B @ Wk)
    Wk, BWk, R1 = _chol_qr(Wk, B @ Wk, B, Q, rng)
    Z = _random((W.shape[0], b - Wk.shape[1]), rng, W.dtype)
    basis = np.hstack([Q, Wk])
    for _ in range(2):
        Z -= basis @ inner(basis, B @ Z)
    Zn, BZn, _ = _chol_qr(Z, B @ Z, B, basis, rng)
    Wn = np.ascontiguousarray(np.hstack([Wk, Zn]))
    BWn = np.ascontiguousarray(np.hstack([BWk, BZn]))
    R = np.vstack([R1 @ Rk, np.zeros((b - Wk.shape[1], b), dtype=R1.dtype)])
    if out is not None:
        out[:] = Wn
        Wn = out
    return Wn, BWn, R


def _rotate(Q: np.ndarray, Q32: np.ndarray, lo: int, hi: int, Y: np.ndarray) -> None:
    """``Q[:, lo:lo + m] = Q[:, lo:hi] Y`` in place, and the same in the single-precision copy.

    Row block by row block (:attr:`~descriptors.linalg.blocks.PanelSizes.rotate_rows`), each
    product taken before its rows are overwritten: no n x m temporary (and its fresh pages to
    fault in at the first restart) and no second pass to copy it back, at the GEMM's speed.
    """
    Yf = np.asfortranarray(Y)
    m, n = Y.shape[1], Q.shape[0]
    step = panel_sizes().rotate_rows
    for r0 in range(0, n, step):
        r1 = min(n, r0 + step)
        part = Q[r0:r1, lo:hi] @ Yf
        Q[r0:r1, lo : lo + m] = part
        Q32[r0:r1, lo : lo + m] = part


def _reuse(buf: np.ndarray, shape: tuple[int, int], dtype) -> np.ndarray:
    """An uninitialized C-ordered array in the memory of the contiguous ``buf`` when it fits.

    The Ritz vectors are built when the single-precision basis is no longer needed: in its
    memory they need no fresh pages (each page fault costs microseconds on a virtual machine)
    and add nothing to the peak.
    """
    nbytes = int(np.prod(shape)) * np.dtype(dtype).itemsize
    flat = buf.reshape(-1, order="A") if buf.flags.forc else None
    if flat is None or flat.nbytes < nbytes or flat.ctypes.data % np.dtype(dtype).alignment:
        return np.empty(shape, dtype=dtype)
    return flat.view(np.uint8)[:nbytes].view(dtype).reshape(shape)


def basis_size(n: int, k: int, block: int, ncv: int | None = None) -> int:
    """Largest basis before a thick restart: ``ncv`` (default ``2k + 4 block``), at least
    ``k + 2 block``, at most ``n``."""
    if ncv is None:
        ncv = 2 * k + 4 * block
    return min(n, max(ncv, k + 2 * block))


def widest_block(k: int, block: int, ncv: int) -> int:
    """How wide the block may grow for clusters (see :data:`_CLUSTER_RTOL`): a restart must
    still keep the k wanted pairs and leave room for a few blocks, hence a third of what the
    basis ``ncv`` holds beyond them."""
    return max(block, (ncv - k) // 3)


def _uncovered(theta: np.ndarray, res: np.ndarray, kth: float, seen: int) -> int:
    """Start directions to add so that every cluster above the k-th value can show all copies.

    ``theta`` are the wanted Ritz values (locked ones with zero residual), ``kth`` the k-th
    one's magnitude, ``seen`` the random start directions the basis has had so far. Returns
    ``c + 1 − seen`` for the largest cluster of ``c >= seen`` converged-enough Ritz values
    (:data:`_CLUSTER_RES`) equal to :data:`_CLUSTER_RTOL` and above ``kth``, else 0.
    """
    mag = np.sort(np.abs(theta[res <= _CLUSTER_RES * np.abs(theta)]))[::-1]
    mag = mag[mag > kth * (1.0 + _CLUSTER_RTOL)]
    if mag.size < seen:
        return 0
    # runs of equal values: boundaries where consecutive values differ by more than rtol
    cut = np.flatnonzero(mag[:-1] - mag[1:] > _CLUSTER_RTOL * mag[1:])
    sizes = np.diff(np.concatenate([[0], cut + 1, [mag.size]]))
    return max(0, int(sizes.max()) + 1 - seen)


def _widen(
    Q: np.ndarray,
    Q32: np.ndarray,
    nq: int,
    extra: int,
    BQp: np.ndarray,
    B: sp.spmatrix,
    rng: np.random.Generator,
) -> np.ndarray:
    """Append ``extra`` random columns, B-orthonormal to ``Q[:, :nq]``, to the pending block.

    They have no coupling to the basis (zero rows of ``G``), so the Krylov relation holds as
    it is; the next solve takes them with the pending block. Returns the widened block's
    B-image.
    """
    Z = _random((Q.shape[0], extra), rng, Q.dtype)
    for _ in range(2):
        Z -= Q[:, :nq] @ inner(Q[:, :nq], B @ Z)
    Zn, BZ, _ = _chol_qr(Z, B @ Z, B, Q[:, :nq], rng, out=Q[:, nq : nq + extra])
    Q32[:, nq : nq + extra] = Zn
    BW = np.hstack([BQp, BZ])
    # the orders _chol_qr gives: F for a real block (CHOLMOD's), C for a complex one
    return np.asfortranarray(BW) if np.isrealobj(BW) else BW


def _random(shape: tuple[int, int], rng: np.random.Generator, dtype) -> np.ndarray:
    """Standard normal real, or complex with independent real and imaginary parts."""
    Z = rng.standard_normal(shape)
    if np.issubdtype(dtype, np.complexfloating):
        Z = Z + 1j * rng.standard_normal(shape)
    return Z


def block_krylov_schur(
    B: sp.spmatrix,
    solve: Callable[[np.ndarray], np.ndarray],
    k: int,
    block: int = DEFAULT_BLOCK,
    ncv: int | None = None,
    tol: float = 1e-13,
    maxiter: int | None = None,
    X0: np.ndarray | None = None,
    seed: int = 0,
    locked: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """The ``k`` eigenpairs of T = solve∘B (self-adjoint in the B-inner product) of largest |θ|.

    Parameters
    ----------
    B : sparse (n, n)
        Inner product (mass matrix); scipy multiplies blocks of 4 fastest in CSC.
    solve : callable
        ``solve(R)`` for an (n, b) block returns ``(A − σB)^{-1} R``.
    k : int
        Eigenpairs wanted.
    block : int
        Right-hand sides per solve at the start. The block widens, up to
        :func:`widest_block`, while a cluster of equal Ritz values above the k-th fills the
        random start directions it has had (see :data:`_CLUSTER_RTOL`).
    ncv : int, optional
        Largest basis size before a thick restart (default ``2k + 4 block``).
    tol : float
        A Ritz pair is converged when ``‖T x − θ x‖_B <= tol·θ``.
    maxiter : int, optional
        Maximum number of block solves (default ``max(100, 40 k / block)``).
    X0 : (n, p) array, optional
        Start block (e.g. eigenvectors of a nearby problem): random combinations of its
        columns fill half the first block, random vectors the rest.
    seed : int
        Seed of the random start.
    locked : (theta, X), optional
        Eigenpairs known exactly (``X`` B-orthonormal, ``T X = X diag(theta)``), e.g. the
        constant function of the trivial bundle: they are locked from the start and count
        among the ``k``.

    Returns
    -------
    theta : (k,) array, by decreasing magnitude
    X : (n, k) array, B-orthonormal columns
    steps : int
        Block solves performed.

    Raises
    ------
    KrylovError
        If ``maxiter`` block solves do not converge all ``k`` pairs.
    """
    n = B.shape[0]
    rng = np.random.default_rng(seed)
    b = int(block)
    dtype = np.complex128 if np.iscomplexobj(B) else np.float64
    start = _random((n, b), rng, dtype)
    if X0 is not None:
        X0 = np.asarray(X0).reshape(n, -1)
        if np.iscomplexobj(X0) and dtype == np.float64:
            raise ValueError("a complex warm start for a real problem")
        # All k previous eigenvectors as the start would make every block k columns wide
        # (slower than a cold start); their random combinations carry the information in a
        # block of the usual width.
        m = max(1, b // 2)
        start[:, :m] = X0 @ rng.standard_normal((X0.shape[1], m))
    ncv = basis_size(n, k, b, ncv)
    if maxiter is None:
        maxiter = max(100, 40 * k // b)
    cap = ncv + b  # the basis grows to at most ncv + b columns before a restart
    # Column j of the F-ordered basis is contiguous, so Q[:, :m] is one block and its panels
    # of rows are views that BLAS takes without copies.
    nl = 0  # locked Ritz vectors at the front of Q
    if locked is not None:
        theta_l, X_l = np.asarray(locked[0], dtype=np.float64), np.asarray(locked[1])
        nl = X_l.shape[1]
        cap += nl
    # Uninitialized: only the columns written so far are ever read.
    Q = mapped_empty((n, cap), dtype, order="F")
    # the same basis in single precision, for removing rounding-sized components (_remove)
    Q32 = mapped_empty((n, cap), np.complex64 if dtype == np.complex128 else np.float32, order="F")
    G = np.zeros((cap, cap), dtype=dtype)
    if nl:
        Q[:, :nl] = X_l
        Q32[:, :nl] = X_l
        G[:nl, :nl] = np.diag(theta_l)
        for _ in range(2):
            start -= Q[:, :nl] @ inner(Q[:, :nl], B @ start)
    Wn, BQp, _ = _chol_qr(start, B @ start, B, Q[:, :nl], rng)
    Q[:, nl : nl + b] = Wn
    Q32[:, nl : nl + b] = Wn
    loc0 = nl  # first column with structurally nonzero coefficients
    ratio = np.inf  # largest active |θ| over the k-th: how fast rounding along Q grows
    worst, since = 0.0, 0  # the last Rayleigh–Ritz's worst residual / tolerance, steps since
    partial_ok, was_partial = True, False
    ndone, nq, steps = nl, nl + b, 0
    seen, widened = b, -_WIDEN_STEPS  # random start directions so far; step of the last widening
    widest = widest_block(k, b, ncv)
    while True:
        bs = nq - ndone
        W = solve(BQp)
        steps += 1
        # Structural coefficients, known from G by the B-symmetry of T, and the diagonal
        # block, subtracted together. The diagonal block is read off W before the others
        # are taken out: they are B-orthogonal to the pending block, to rounding that the
        # Gram–Schmidt pass below removes with the rest.
        alpha = herm_dot(BQp, W)
        alpha = 0.5 * (alpha + conj_t(alpha))
        G[loc0:ndone, ndone:nq] = conj_t(G[ndone:nq, loc0:ndone])
        G[ndone:nq, ndone:nq] = alpha
        subtract(W, Q[:, loc0:nq], G[loc0:nq, ndone:nq])
        # Rounding left along the basis: one CGS pass, a second one if DGKS asks. Every other
        # step the first pass leaves out the older active columns (see _SKIP_RATIO).
        partial = steps % 2 == 0 and loc0 > nl and ratio <= _SKIP_RATIO and partial_ok
        for it in range(3):
            BW = B @ W
            M = herm_dot(W, BW)  # the block's Gram matrix: its diagonal for DGKS, and CholQR's
            before = np.diag(M).real
            if it == 0 and partial:
                h = np.zeros((nq, bs), dtype=dtype)
                h[:nl] = inner(Q[:, :nl], BW)
                h[loc0:nq] = inner(Q[:, loc0:nq], BW)
                norms = np.sqrt(np.maximum(before, 0.0))
                _remove(W, Q[:, :nl], Q32[:, :nl], h[:nl], norms)
                _remove(W, Q[:, loc0:nq], Q32[:, loc0:nq], h[loc0:nq], norms)
            else:
                h = inner(Q[:, :nq], BW)
                if it == 0 and was_partial and loc0 > nl:
                    # what the last partial pass left out, grown by one step
                    grown = np.abs(h[nl:loc0]).max() / np.sqrt(max(before.min(), 1e-300))
                    partial_ok = grown <= _SKIP_GROWN
                _remove(W, Q[:, :nq], Q32[:, :nq], h, np.sqrt(np.maximum(before, 0.0)))
            G[:nq, ndone:nq] += h
            # W − Q h has the Gram matrix M − hᴴ h (Q B-orthonormal, h = Qᴴ B W); the pass
            # kept most of the norm, so the difference loses no accuracy
            M = M - conj_t(h) @ h
            after = np.diag(M).real
            if np.all(after > _DGKS**2 * before):
                break
        else:
            M = None  # every pass removed most of the norm (a deflation): CholQR measures W
        was_partial = partial
        BW = B @ W
        Wn, BQp, R = _chol_qr(W, BW, B, Q[:, :nq], rng, out=Q[:, nq : nq + bs], M=M)
        del W, BW
        G[nq : nq + bs, ndone:nq] = R
        Q32[:, nq : nq + bs] = Wn
        loc0, ndone, nq = ndone, nq, nq + bs
        if ndone < k:
            continue
        since += 1
        if worst > _RR_DECAY**since and nq + bs <= cap and steps < maxiter:
            continue  # no pair can have converged yet, and no restart is due
        # Rayleigh–Ritz on the active part; locked pairs keep their θ.
        H = G[nl:ndone, nl:ndone]
        theta, Y = eigh(0.5 * (H + conj_t(H)))
        # largest |θ|: the eigenvalues nearest σ, also when A − σB is indefinite
        order = np.argsort(-np.abs(theta), kind="stable")
        theta, Y = theta[order], Y[:, order]
        ka = k - nl
        ratio = abs(theta[0]) / max(abs(theta[ka - 1]), 1e-300)
        res = np.linalg.norm(G[ndone:nq, nl:ndone] @ Y[:, :ka], axis=0)
        ok = res <= tol * np.abs(theta[:ka])
        nconv = ka if ok.all() else int(np.argmin(ok))
        worst, since = float(np.max(res / np.maximum(tol * np.abs(theta[:ka]), 1e-300))), 0
        extra = _uncovered(
            np.concatenate([np.diag(G)[:nl].real, theta[:ka]]),
            np.concatenate([np.zeros(nl), res]),
            abs(theta[ka - 1]),
            seen,
        )
        # at most what the basis has room for before the next restart
        extra = min(extra, widest - bs, (cap - nq - bs) // 2)
        if extra > 0:
            BQp = _widen(Q, Q32, nq, extra, BQp, B, rng)
            log.debug(
                "a cluster fills %d start directions: the block widens to %d", seen, bs + extra
            )
            seen, widened, nq = seen + extra, steps, nq + extra
            continue
        if nconv >= ka and steps >= widened + _WIDEN_STEPS:
            # C-ordered: the products with A and B that follow read rows of X
            X = _reuse(Q32, (n, k), dtype)
            X[:, :nl] = Q[:, :nl]
            X[:, nl:] = Q[:, nl:ndone] @ Y[:, :ka]
            th = np.concatenate([np.diag(G)[:nl].real, theta[:ka]])
            order = np.argsort(-np.abs(th), kind="stable")
            return th[order], permute_columns(X, order), steps
        if steps >= maxiter:
            raise KrylovError(
                f"block eigensolver converged {nl + nconv} of {k} eigenpairs in {steps} block "
                f"solves (maxiter={maxiter}); try a larger ncv or maxiter"
            )
        if nq + bs > cap:
            # Thick restart: lock the converged leading pairs, keep the best active Ritz
            # vectors and the pending block.
            keep = min(ndone - nl - bs, max(ka + bs, (ncv + k) // 2 - nl))
            keep = max(keep, nconv)
            # All wanted pairs converged only while the run waits after a widening
            # (_WIDEN_STEPS): the k-th stays active, for a copy the new columns reveal to
            # displace it.
            nconv = min(nconv, max(ka - 1, 0))
            _rotate(Q, Q32, nl, ndone, Y[:, :keep])
            Gb = G[ndone:nq, nl:ndone] @ Y[:, :keep]
            lockedG = np.diag(G)[:nl].copy()  # real: Ritz values
            G[:] = 0.0
            G[:nl, :nl] = np.diag(lockedG)
            G[nl : nl + keep, nl : nl + keep] = np.diag(theta[:keep])
            p = nl + keep  # <= ndone - bs: the pending block's columns are still intact
            Q[:, p : p + bs] = Q[:, ndone:nq]
            Q32[:, p : p + bs] = Q32[:, ndone:nq]
            # converged pairs are exact up to tol: dropping their coupling locks them
            Gb[:, :nconv] = 0.0
            G[p : p + bs, nl:p] = Gb
            nl += nconv
            loc0, ndone, nq = nl, p, p + bs
            log.debug("block Krylov-Schur restart: %d locked, %d kept", nl, keep - nconv)
