"""Residuals of eigenpairs, and the polishing of those above the target.

The block method's Ritz pairs are accurate to its tolerance in the shift-invert operator;
measured in A f − λ B f, a few pairs can stay above :data:`POLISH_RESIDUAL`, and one step of
inverse iteration followed by a Rayleigh–Ritz among them brings them below it (:func:`polish`).
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.linalg as sla

from descriptors.linalg.blocks import column_dots, conj_t, herm_dot, panel_sizes, permute_columns
from descriptors.linalg.small_eigh import eigh

log = logging.getLogger(__name__)

# Pairs with a relative residual above this get one inverse-iteration step (see polish).
POLISH_RESIDUAL = 5e-10


def residuals(A, B, lam: np.ndarray, X: np.ndarray, shift: float) -> np.ndarray:
    """Relative residuals ‖A f − λ B f‖ / (max(|λ|, |σ|, 1e-8 max|λ|) ‖B f‖) of each column.

    The floor keeps the residual of a zero eigenvalue meaningful when σ = 0.
    """
    return residual_norms(A @ X, B @ X, lam, shift)


def residual_norms(AX, BX, lam, shift) -> np.ndarray:
    """:func:`residuals` from the products ``A X`` and ``B X``."""
    # Row block by row block: the residual's block stays in cache, and there is no n x k
    # temporary, whose fresh pages would cost more than the arithmetic
    n, k = BX.shape
    step = panel_sizes().residual_rows
    rr, bb = np.zeros(k), np.zeros(k)
    buf = np.empty((min(n, step), k), dtype=np.result_type(AX, BX, lam))
    for r0 in range(0, n, step):
        r1 = min(n, r0 + step)
        R, BXr = buf[: r1 - r0], BX[r0:r1]
        np.multiply(BXr, lam[None, :], out=R)
        np.subtract(AX[r0:r1], R, out=R)
        rr += column_dots(R, R)
        bb += column_dots(BXr, BXr)
    floor = max(abs(shift), 1e-8 * float(np.abs(lam).max(initial=0.0)))
    scale = np.maximum(np.abs(lam), floor) * np.sqrt(bb)
    return np.sqrt(rr) / np.where(scale > 0, scale, 1.0)


def polish(A, B, lam, X, shift, fac):
    """Residuals of the pairs, after one inverse-iteration step for those above the target.

    A Ritz vector of the shift-invert operator carries rounding in its high-frequency part,
    which ``A`` amplifies by up to λ_max; one more application of ``(A − σB)^{-1} B`` damps
    it by λ/λ_max. The polished vectors are made B-orthogonal to the others and put through
    Rayleigh–Ritz among themselves: their coupling to the others through A is those others'
    residuals (below the target), so leaving it out moves no residual above the target.

    Returns
    -------
    lam, X, res
        Sorted by eigenvalue.
    """
    # Each n x k product is as large as X: every one is released as soon as it has served,
    # so that the polishing, the last step of a solve, does not set the process's peak
    BX = B @ X
    res = residual_norms(A @ X, BX, lam, shift)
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
    del BX
    BY = B @ Y
    M = herm_dot(Y, BY)
    L = np.linalg.cholesky(0.5 * (M + conj_t(M)))
    Li = conj_t(sla.solve_triangular(L, np.eye(L.shape[0]), lower=True))
    Y, BY = Y @ Li, BY @ Li
    AY = A @ Y
    H = herm_dot(Y, AY)
    mu, U = eigh(0.5 * (H + conj_t(H)))
    X[:, bad], lam = Y @ U, lam.copy()
    del Y
    lam[bad] = mu
    res = res.copy()
    AY = AY @ U
    BY = BY @ U
    res[bad] = residual_norms(AY, BY, mu, shift)
    order = np.argsort(lam, kind="stable")
    log.debug("polished %d eigenpairs; max residual %.1e", bad.size, res.max())
    return lam[order], np.ascontiguousarray(permute_columns(X, order)), res[order]
