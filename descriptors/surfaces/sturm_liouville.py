"""One-dimensional Sturm–Liouville reference for surfaces of revolution (the paper §4.2.2).

A surface of revolution with arc-length parametrized profile ``(x(t), z(t))``, ``t ∈ [0, L]``,
has the metric ``dt² + w(t)² dφ²`` with ``w = x``. Separating ``f = e^{iβφ} u(t)`` in the
Laplace–Beltrami eigenproblem gives, for every admissible ``β``,

    −(w u′)′ + (β² / w) u = λ w u,     u(0) = (−1)^{χ2} u(L),

where ``β = k + χ1/2`` (``k = 0, 1, 2, …``). The 2-D spectrum of the line bundle ``χ = (χ1, χ2)``
is the union of the 1-D spectra over all ``β`` (``β = 0`` counted once, ``β > 0`` twice since
``cos(βφ) u`` and ``sin(βφ) u`` are both eigenfunctions).

The 1-D problems are solved with Lagrange finite elements (P1, P2 or P3) on a uniform mesh of
``[0, L]``. The end nodes are identified; the antiperiodic condition is imposed, exactly as in the
paper, by flipping the sign of the basis function of the identified node on the last element.

The module depends on numpy and scipy only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from itertools import count

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = [
    "sturm_liouville_matrices",
    "sturm_liouville_eigenvalues",
    "surface_of_revolution_eigenvalues",
    "torus_of_revolution_eigenvalues",
    "quasi_periodic_sturm_liouville_eigenvalues",
    "torus_of_revolution_u1_eigenvalues",
]

# Below this many unknowns a dense generalized solver is faster and more robust than Lanczos.
_DENSE_LIMIT = 600


def _lagrange_reference(order: int, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Equispaced Lagrange basis on [0, 1] and its derivative, evaluated at ``xi``.

    Parameters
    ----------
    order : int
        Polynomial degree p (nodes at l/p, l = 0..p, in increasing order).
    xi : numpy.ndarray
        (q,) evaluation points in [0, 1].

    Returns
    -------
    phi, dphi : numpy.ndarray
        (q, p+1) values and derivatives with respect to ``xi``.
    """
    nodes = np.linspace(0.0, 1.0, order + 1)
    powers = np.arange(order + 1)
    # Column a of C holds the monomial coefficients of the basis function of node a.
    coeffs = np.linalg.inv(nodes[:, None] ** powers[None, :])
    phi = (xi[:, None] ** powers[None, :]) @ coeffs
    dpow = np.where(powers > 0, powers * xi[:, None] ** np.maximum(powers - 1, 0), 0.0)
    dphi = dpow @ coeffs
    return phi, dphi


def _check_count(k: int, ndof: int) -> None:
    """Raise ``ValueError`` unless a problem on ``ndof`` unknowns has ``k`` eigenvalues."""
    if k < 1 or k > ndof:
        raise ValueError(f"k must be in [1, {ndof}] for this discretization, got {k}")


def _union_over_betas(
    betas: Iterable[tuple[float, int]], solve: Callable[[float], np.ndarray], k: int
) -> np.ndarray:
    """The ``k`` smallest of the 1-D spectra ``solve(β)``, each repeated by its multiplicity.

    ``betas`` yields ``(β, multiplicity)`` with ``|β|`` increasing; the 1-D spectra increase
    with ``|β|`` (``β²/w`` grows), so once ``k`` values are in hand the first β whose lowest
    eigenvalue is above the ``k``-th of them ends the search.
    """
    collected: list[np.ndarray] = []
    found = 0
    for beta, mult in betas:
        vals = solve(beta)
        if found >= k and vals[0] > np.sort(np.concatenate(collected))[k - 1]:
            break
        collected.append(np.repeat(vals, mult))
        found += mult * len(vals)
    return np.sort(np.concatenate(collected))[:k]


def _torus_profile(R: float, r: float) -> tuple[Callable[[np.ndarray], np.ndarray], float]:
    """The torus's profile circle by arc length: ``w(t) = R + r cos(t / r)`` and ``L = 2π r``."""
    if not R > r > 0:
        raise ValueError("need R > r > 0")

    def weight(t: np.ndarray) -> np.ndarray:
        return R + r * np.cos(t / r)

    return weight, 2.0 * np.pi * r


def sturm_liouville_matrices(
    w: Callable[[np.ndarray], np.ndarray],
    L: float,
    beta: float,
    n_elements: int,
    antiperiodic: bool = False,
    order: int = 2,
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Assemble stiffness and mass matrices of the periodic 1-D Sturm–Liouville problem.

    Parameters
    ----------
    w : callable
        Vectorized positive weight ``w(t)`` (the profile radius ``x(t)``).
    L : float
        Length of the profile curve (period).
    beta : float
        Angular frequency β.
    n_elements : int
        Number of uniform elements (at least 2).
    antiperiodic : bool, optional
        Impose ``u(0) = −u(L)`` instead of ``u(0) = u(L)``.
    order : {1, 2, 3}, optional
        Lagrange element degree.

    Returns
    -------
    A, B : scipy.sparse.csr_matrix
        ``A = ∫ w u′v′ + β² ∫ u v / w`` and ``B = ∫ w u v`` on ``n_elements * order`` unknowns.
    """
    if order not in (1, 2, 3):
        raise ValueError(f"order must be 1, 2 or 3, got {order}")
    if n_elements < 2:
        raise ValueError("n_elements must be at least 2")
    n = int(n_elements)
    p = int(order)
    h = L / n
    # order + 3 Gauss points integrate the polynomial part exactly, with margin for w.
    xq, wq = np.polynomial.legendre.leggauss(p + 3)
    xq = 0.5 * (xq + 1.0)
    wq = 0.5 * wq
    phi, dphi = _lagrange_reference(p, xq)

    t = (np.arange(n)[:, None] + xq[None, :]) * h  # (n, q) quadrature points
    wt = np.asarray(w(t), dtype=float) * np.ones_like(t)
    if np.any(wt <= 0):
        raise ValueError("the weight w must be positive on [0, L]")
    stiff = np.einsum("eq,q,qa,qb->eab", wt, wq, dphi, dphi) / h
    stiff += beta**2 * h * np.einsum("eq,q,qa,qb->eab", 1.0 / wt, wq, phi, phi)
    mass = h * np.einsum("eq,q,qa,qb->eab", wt, wq, phi, phi)

    ndof = n * p
    glob = np.arange(n)[:, None] * p + np.arange(p + 1)[None, :]
    sign = np.ones(glob.shape)
    if antiperiodic:
        # The node t_n is the node t_0 seen from the last element; its basis function changes sign.
        sign[glob == ndof] = -1.0
    glob %= ndof
    ss = sign[:, :, None] * sign[:, None, :]
    rows = np.broadcast_to(glob[:, :, None], ss.shape).ravel()
    cols = np.broadcast_to(glob[:, None, :], ss.shape).ravel()
    A = sp.csr_matrix(((ss * stiff).ravel(), (rows, cols)), shape=(ndof, ndof))
    B = sp.csr_matrix(((ss * mass).ravel(), (rows, cols)), shape=(ndof, ndof))
    return A, B


def sturm_liouville_eigenvalues(
    w: Callable[[np.ndarray], np.ndarray],
    L: float,
    beta: float,
    k: int,
    n_elements: int,
    antiperiodic: bool = False,
    order: int = 2,
) -> np.ndarray:
    """Smallest eigenvalues of ``−(w u′)′ + (β²/w) u = λ w u`` with (anti)periodic conditions.

    Parameters
    ----------
    w : callable
        Vectorized positive weight ``w(t)``.
    L : float
        Period length.
    beta : float
        Angular frequency β.
    k : int
        Number of eigenvalues wanted.
    n_elements : int
        Number of uniform elements.
    antiperiodic : bool, optional
        ``u(0) = −u(L)`` when True, ``u(0) = u(L)`` otherwise.
    order : {1, 2, 3}, optional
        Lagrange element degree; the eigenvalue error is O(h^{2 order}).

    Returns
    -------
    numpy.ndarray
        (k,) ascending eigenvalues.
    """
    A, B = sturm_liouville_matrices(w, L, beta, n_elements, antiperiodic, order)
    ndof = A.shape[0]
    _check_count(k, ndof)
    if ndof <= _DENSE_LIMIT or k >= ndof - 1:
        vals = scipy.linalg.eigh(
            A.toarray(), B.toarray(), eigvals_only=True, subset_by_index=[0, k - 1]
        )
    else:
        # A is singular for β = 0 periodic; a negative shift keeps A − σB positive definite.
        sigma = -0.05 * (2.0 * np.pi / L) ** 2
        vals = spla.eigsh(
            A.tocsc(), k=k, M=B.tocsc(), sigma=sigma, which="LM", return_eigenvectors=False
        )
    return np.sort(np.asarray(vals, dtype=float))


def surface_of_revolution_eigenvalues(
    w: Callable[[np.ndarray], np.ndarray],
    L: float,
    chi: tuple[int, int],
    k: int,
    n_elements: int = 200,
    order: int = 3,
) -> np.ndarray:
    """First ``k`` Laplacian eigenvalues of a line bundle on a closed surface of revolution.

    Parameters
    ----------
    w : callable
        Vectorized profile radius ``x(t)`` (> 0) of the arc-length parametrized profile.
    L : float
        Length of the closed profile curve.
    chi : tuple of int
        ``(χ1, χ2)``: χ1 = 1 flips the sign along the parallel (the φ loop around the axis),
        χ2 = 1 along the profile (meridian, t loop).
    k : int
        Number of 2-D eigenvalues wanted (with multiplicity).
    n_elements : int, optional
        Elements of the 1-D mesh.
    order : {1, 2, 3}, optional
        Element degree.

    Returns
    -------
    numpy.ndarray
        (k,) ascending eigenvalues, with multiplicity.
    """
    chi1, chi2 = (int(c) for c in chi)
    if chi1 not in (0, 1) or chi2 not in (0, 1):
        raise ValueError(f"chi entries must be 0 or 1, got {chi}")
    # β = k + χ1/2: β = 0 once, β > 0 twice (cos βφ u and sin βφ u)
    betas = ((j + 0.5 * chi1, 1 if j + 0.5 * chi1 == 0 else 2) for j in count())
    return _union_over_betas(
        betas,
        lambda beta: sturm_liouville_eigenvalues(w, L, beta, k, n_elements, bool(chi2), order),
        k,
    )


def torus_of_revolution_eigenvalues(
    R: float,
    r: float,
    chi: tuple[int, int],
    k: int,
    n_elements: int = 200,
    order: int = 3,
) -> np.ndarray:
    """First ``k`` bundle Laplacian eigenvalues of the torus of revolution.

    The torus is ``X(u, v) = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)``; the profile
    is the circle of radius ``r`` about ``(R, 0)`` parametrized by arc length ``t = r v``,
    so ``w(t) = R + r cos(t / r)`` and ``L = 2π r``.

    Parameters
    ----------
    R, r : float
        Major and minor radius, ``R > r > 0``.
    chi : tuple of int
        ``(χ1, χ2)``: χ1 is the holonomy bit along the parallel (u loop, around the axis),
        χ2 along the meridian (v loop, around the tube).
    k : int
        Number of eigenvalues (with multiplicity).
    n_elements : int, optional
        Elements of the 1-D mesh.
    order : {1, 2, 3}, optional
        Element degree.

    Returns
    -------
    numpy.ndarray
        (k,) ascending eigenvalues.
    """
    weight, L = _torus_profile(R, r)
    return surface_of_revolution_eigenvalues(weight, L, chi, k, n_elements, order)


def quasi_periodic_sturm_liouville_eigenvalues(
    w: Callable[[np.ndarray], np.ndarray],
    L: float,
    beta: float,
    k: int,
    n_elements: int,
    phase: float,
    order: int = 2,
) -> np.ndarray:
    """Smallest eigenvalues of ``−(w u′)′ + (β²/w) u = λ w u`` with ``u(L) = e^{2πi a} u(0)``.

    The complex analogue of :func:`sturm_liouville_eigenvalues`: the basis function of the
    identified end node, seen from the last element, is multiplied by ``e^{2πi a}``, so the
    matrices are Hermitian (``a = phase``; 0 is periodic, ½ antiperiodic).

    Returns
    -------
    numpy.ndarray
        (k,) ascending eigenvalues.
    """
    if n_elements < 3:
        raise ValueError("n_elements must be at least 3")
    A, B = sturm_liouville_matrices(w, L, beta, n_elements, False, order)
    ndof = A.shape[0]
    _check_count(k, ndof)
    # Node 0 couples to the other nodes of the last element only through that element (with
    # at least 3 elements the first one shares no node with them), so re-phasing those
    # entries is the quasi-periodic assembly: H_pq = conj(g_p) g_q K_pq with g = e^{2πia}
    # on the end node.
    g = np.exp(2j * np.pi * phase)
    last = np.arange(ndof - order, ndof)
    out = []
    for M in (A, B):
        D = M.toarray().astype(complex)
        D[last, 0] *= g
        D[0, last] *= np.conj(g)
        out.append(D)
    vals = scipy.linalg.eigh(out[0], out[1], eigvals_only=True, subset_by_index=[0, k - 1])
    return np.sort(vals)


def torus_of_revolution_u1_eigenvalues(
    R: float,
    r: float,
    phases: tuple[float, float],
    k: int,
    n_elements: int = 200,
    order: int = 3,
) -> np.ndarray:
    """First ``k`` eigenvalues of the flat U(1) bundle of the torus of revolution.

    ``phases = (a1, a2)``: holonomy ``e^{2πi a1}`` along the parallel (around the axis) and
    ``e^{2πi a2}`` along the meridian. Separation gives ``e^{iβφ} u(t)`` with
    ``β ∈ Z + a1`` (each once) and ``u(L) = e^{2πi a2} u(0)``.
    """
    weight, L = _torus_profile(R, r)
    a1, a2 = (float(x) % 1.0 for x in phases)
    js = range(-k - 1, k + 2)
    # |β| in increasing order: a1, 1 - a1, 1 + a1, 2 - a1, ...; β and −β give the same 1-D
    # problem, and Z + a1 holds both only when a1 is 0 or ½
    betas = (
        (beta, sum(1 for j in js if np.isclose(abs(j + a1), beta)))
        for beta in sorted({abs(j + a1) for j in js})
    )
    return _union_over_betas(
        betas,
        lambda beta: quasi_periodic_sturm_liouville_eigenvalues(
            weight, L, beta, k, n_elements, a2, order
        ),
        k,
    )
