"""Spectra of the solid torus of revolution by separation of variables: a 2-D spectral reference.

The solid torus ``{((R + ρ cos φ) cos θ, (R + ρ cos φ) sin θ, ρ sin φ) : ρ ≤ a}`` is invariant
under rotation about the ``z`` axis, so the Laplacian's eigenfunctions are ``e^{imθ} u(r, z)``
with ``u`` an eigenfunction of the meridian problem on the disk ``(r − R)² + z² ≤ a²``,

    −(1/r) ∂_r (r ∂_r u) − ∂_zz u + (m² / r²) u = λ u,

with ``∂_n u = 0`` (Neumann: the natural condition of the weighted form ``∫ ∇u·∇v r``) or
``u = 0`` (Dirichlet) on the circle. ``m`` runs over the integers for the trivial bundle and
over ``ℤ + 1/2`` for the twisted one (a section changes sign once around the core loop). The
3-D spectrum is the union of the meridian spectra over ``m ≥ 0``, those of ``m > 0`` twice
(``cos mθ u`` and ``sin mθ u``).

The meridian problem is solved by Chebyshev–Fourier collocation in polar coordinates
``r = R + ρ cos φ``, ``z = ρ sin φ`` of the disk (Trefethen, *Spectral Methods in MATLAB*,
ch. 11): ``ρ/a`` on the Chebyshev points of ``[−1, 1]`` (an even count, so the centre is no
node), ``φ`` on an equispaced periodic grid, and the double covering ``(ρ, φ) ~ (−ρ, φ + π)``
folded so that only ``ρ > 0`` is kept. In these coordinates the operator reads

    −u_ρρ − u_ρ/ρ − u_φφ/ρ² − (cos φ u_ρ − sin φ u_φ / ρ) / r + (m² / r²) u,

whose coefficients are analytic on the closed disk when ``a < R``: the eigenvalues converge
spectrally (to rounding, about 1e-11 relative, with the default grid). The Dirichlet condition
removes the boundary nodes; the Neumann condition ``u_ρ = 0`` is solved for them. The method
uses numpy and scipy only; the low eigenvalues come from shift-invert Arnoldi on a dense LU.
"""

from __future__ import annotations

from itertools import count

import numpy as np
import scipy.linalg
import scipy.sparse.linalg
from threadpoolctl import threadpool_limits

__all__ = ["meridian_eigenvalues", "solid_torus_eigenvalues"]

# Default grid: Chebyshev points in ρ over [-1, 1] (even) and Fourier points in φ (even)
RADIAL = 32
ANGULAR = 40

_J01 = 2.404825557695773  # the first zero of the Bessel function J_0


def _chebyshev(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev points ``x_j = cos(jπ/n)`` and the differentiation matrix (Trefethen's cheb)."""
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1 / c) / (dx + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    return x, D


def _fourier(m: int) -> tuple[np.ndarray, np.ndarray]:
    """First and second periodic spectral differentiation matrices on ``m`` (even) points."""
    h = 2 * np.pi / m
    j = np.arange(m)
    d = (j[:, None] - j[None, :]) % m
    with np.errstate(divide="ignore"):
        first = np.where(d == 0, 0.0, 0.5 * (-1.0) ** d / np.tan(d * h / 2))
        second = np.where(
            d == 0, -(np.pi**2) / (3 * h**2) - 1 / 6, -0.5 * (-1.0) ** d / np.sin(d * h / 2) ** 2
        )
    return first, second


def _meridian_operator(
    major: float, minor: float, m: float, bc: str, radial: int, angular: int
) -> np.ndarray:
    """The collocation matrix of the meridian operator on the unknown nodes (dense)."""
    if radial % 2 or angular % 2:
        raise ValueError(f"radial and angular must be even, got {radial}, {angular}")
    x, D = _chebyshev(radial - 1)  # radial points, an even count: none at the centre
    half = radial // 2  # the nodes with x > 0, x[0] = 1 the boundary
    D2 = D @ D
    # columns for x < 0 fold onto x > 0 at φ + π: node j <-> radial - 1 - j
    E1, E2 = D[:half, :half], D[:half, ::-1][:, :half]
    F1, F2 = D2[:half, :half], D2[:half, ::-1][:, :half]
    Dphi, D2phi = _fourier(angular)
    P = np.roll(np.eye(angular), angular // 2, axis=1)  # (P u)(φ) = u(φ + π)
    eye = np.eye(angular)
    Dr = (np.kron(E1, eye) + np.kron(E2, P)) / minor
    Drr = (np.kron(F1, eye) + np.kron(F2, P)) / minor**2
    Dp = np.kron(np.eye(half), Dphi)
    Dpp = np.kron(np.eye(half), D2phi)
    phi = 2 * np.pi * np.arange(angular) / angular
    rho = np.repeat(minor * x[:half], angular)
    cos, sin = np.tile(np.cos(phi), half), np.tile(np.sin(phi), half)
    r = major + rho * cos
    L = (
        -Drr
        - Dr / rho[:, None]
        - Dpp / rho[:, None] ** 2
        - (cos / r)[:, None] * Dr
        + (sin / (r * rho))[:, None] * Dp
    )
    L[np.diag_indices_from(L)] += m**2 / r**2
    inner = np.arange(angular, half * angular)
    bound = np.arange(angular)
    if bc == "dirichlet":
        return L[np.ix_(inner, inner)]
    # Neumann: the rows of u_ρ at the boundary nodes give them in terms of the others
    G = Dr[np.ix_(bound, bound)]
    C = Dr[np.ix_(bound, inner)]
    elim = -np.linalg.solve(G, C)
    return L[np.ix_(inner, inner)] + L[np.ix_(inner, bound)] @ elim


def meridian_eigenvalues(
    major: float,
    minor: float,
    m: float,
    k: int,
    bc: str = "neumann",
    radial: int = RADIAL,
    angular: int = ANGULAR,
) -> np.ndarray:
    """The ``k`` smallest eigenvalues of the meridian problem of angular frequency ``m``.

    Parameters
    ----------
    major, minor : float
        ``R`` and ``a``, ``0 < a < R``.
    m : float
        Angular frequency (an integer, or a half-integer for the twisted bundle).
    k : int
        How many eigenvalues (well below the grid's ``radial · angular / 2`` unknowns: the upper
        part of a collocation spectrum is not resolved).
    bc : {"neumann", "dirichlet"}
    radial, angular : int
        Chebyshev points over the diameter and Fourier points around the circle (both even).

    Returns
    -------
    (k,) array, ascending
    """
    if not 0 < minor < major:
        raise ValueError(f"need 0 < minor < major, got {minor}, {major}")
    if bc not in ("neumann", "dirichlet"):
        raise ValueError(f"bc must be 'neumann' or 'dirichlet', got {bc!r}")
    # matrices of a few hundred rows: threaded BLAS only adds contention (10x slower on a
    # loaded machine)
    with threadpool_limits(1):
        return _lowest(_meridian_operator(major, minor, m, bc, radial, angular), k, minor, m)


def _lowest(L: np.ndarray, k: int, minor: float, m: float) -> np.ndarray:
    """The ``k`` eigenvalues of smallest real part of a collocation matrix, checked real."""
    if k > L.shape[0] // 4:
        raise ValueError(f"k = {k} is too many for a grid of {L.shape[0]} unknowns")
    # shift-invert about a point below the (non-negative) spectrum: one dense LU and a few
    # solves, instead of the full dense eigenvalue problem (seconds, not milliseconds)
    sigma = -1.0 / minor**2
    lu = scipy.linalg.lu_factor(L - sigma * np.eye(len(L)))
    op = scipy.sparse.linalg.LinearOperator(
        L.shape, matvec=lambda x: scipy.linalg.lu_solve(lu, x), dtype=np.complex128
    )
    w = scipy.sparse.linalg.eigs(op, k=k, which="LM", return_eigenvectors=False, tol=1e-13)
    w = sigma + 1.0 / w
    w = w[np.argsort(w.real)][:k]
    # the operator is self-adjoint: the low eigenvalues come out real to rounding
    scale = max(1.0, float(np.abs(w.real).max()))
    if np.abs(w.imag).max() > 1e-8 * scale:
        raise RuntimeError(f"collocation gave complex eigenvalues for m = {m}: {w[:4]}")
    return np.sort(w.real)


def _lower_bound(major: float, minor: float, m: float, bc: str) -> float:
    """A lower bound of the meridian eigenvalues of frequency ``m``: past the ``k``-th, stop.

    The weighted Rayleigh quotient is at least ``m² / (R + a)²``. With Dirichlet conditions
    ``u = v / √r`` turns the operator into ``−Δ v + (m² − 1/4) v / r²`` on the disk, so for
    ``m ≥ 1/2`` it is also at least the disk's first eigenvalue ``j₀₁² / a²`` plus the least
    potential, a bound that stops the sum over ``m`` about twice as early.
    """
    bound = m**2 / (major + minor) ** 2
    if bc == "dirichlet" and m >= 0.5:
        bound = max(bound, _J01**2 / minor**2 + (m**2 - 0.25) / (major + minor) ** 2)
    return bound


def solid_torus_eigenvalues(
    major: float,
    minor: float,
    k: int,
    twisted: bool = False,
    bc: str = "neumann",
    radial: int = RADIAL,
    angular: int = ANGULAR,
) -> np.ndarray:
    """The ``k`` smallest Laplacian eigenvalues of a line bundle on the solid torus.

    The union of :func:`meridian_eigenvalues` over ``m = 0, 1, 2, …`` (trivial bundle) or
    ``m = 1/2, 3/2, …`` (``twisted``), each ``m > 0`` twice, with multiplicity.

    Returns
    -------
    (k,) array, ascending
    """
    per_m = k  # the meridian eigenvalues needed per frequency (at most all k)
    values: list[np.ndarray] = []
    for j in count():
        m = j + 0.5 if twisted else float(j)
        if len(values) and sum(map(len, values)) >= k:
            kth = np.sort(np.concatenate(values))[k - 1]
            if _lower_bound(major, minor, m, bc) > kth:
                break
        lam = meridian_eigenvalues(major, minor, m, per_m, bc, radial, angular)
        values.append(np.repeat(lam, 2) if m > 0 else lam)
    return np.sort(np.concatenate(values))[:k]
