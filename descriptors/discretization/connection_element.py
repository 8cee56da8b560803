"""The Lagrange P1–P3 element of a line bundle whose connection has curvature.

Inside a face the connection is taken with constant curvature, its flux ``Ω`` spread evenly
over the face (Knöppel, Crane, Pinkall, Schröder, *Globally optimal direction fields*, 2013,
do the same for P1). In the radial gauge about the barycentre ``c`` its 1-form is
``A = Ω Σ_a (λ × c)_a dλ_a`` (barycentric coordinates ``λ``), which vanishes along every ray
from ``c`` and has ``∮ A = −Ω`` around the face, so that transport ``dz = −iA z`` once around
turns a value by ``e^{iΩ}``. The basis function of local node ``p`` at ``ν_p`` is its Lagrange
polynomial times the transport from the node along the straight segment,
``b_p = φ_p e^{iθ_p}`` with ``θ_p(λ) = Ω det(c, ν_p, λ) = Ω λ · (c × ν_p)``: a section is
interpolated from its nodal values carried to each point by the connection, and the element
stays conforming across edges (:mod:`~descriptors.discretization.connection`).

Local matrices, with the covariant derivative ``∇ = d + iA``::

    K[p, q] = ∫ ⟨∇b_p, ∇b_q⟩ dA,    M[p, q] = ∫ conj(b_p) b_q dA,

where ``∇b_p = e^{iθ_p} (dφ_p + i φ_p Ω Σ_a ((c × ν_p)_a + (λ × c)_a) dλ_a)``. Both are
entire functions of ``Ω``: their power series ``Σ_n Ω^n (G : R_n)`` (``G`` the face's metric)
has reference tensors ``R_n`` integrated once, exactly, by a Gauss rule; it is summed to
rounding (``|θ_q − θ_p| ≤ 2|Ω|/3``, so the terms fall like ``(2|Ω|/3)^n / n!``). With ``Ω = 0``
they are the element's real matrices
(:func:`~descriptors.discretization.lagrange_triangle.local_matrices`).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from descriptors.discretization.lagrange_triangle import (
    lagrange_basis,
    local_matrices,
    node_barycentrics,
)
from descriptors.mesh.measure import face_areas_from_lengths

# Terms of the power series are kept until (2|Ω|/3)^n / n! falls below this.
SERIES_TOL = 1e-17

# Largest flux through one face: beyond it the series' largest term exceeds 1e7 (cancellation
# would cost more than 8 digits), and the section's phase would turn more than four times
# across the face, far from resolved.
MAX_FACE_FLUX = 8 * np.pi

_CENTRE = np.full(3, 1.0 / 3.0)


@cache
def triangle_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A collapsed (Duffy) Gauss–Legendre rule with ``n × n`` points on the triangle.

    Returns
    -------
    lam : (n², 3) array
        Barycentric coordinates of the points.
    w : (n²,) array
        Weights, summing to 1 (integrals are divided by the area).
    """
    t, wt = np.polynomial.legendre.leggauss(n)
    x, wx = (t + 1) / 2, wt / 2
    X, Y = np.meshgrid(x, x, indexing="ij")
    W = np.outer(wx, wx) * (1 - X)
    l1, l2 = X.ravel(), ((1 - X) * Y).ravel()
    lam = np.column_stack([1 - l1 - l2, l1, l2])
    w = W.ravel() / W.sum()
    lam.setflags(write=False)
    w.setflags(write=False)
    return lam, w


@cache
def basis_at(order: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The element's basis at the points of the ``n × n`` rule of :func:`triangle_rule`.

    Returns
    -------
    lam : (Q, 3) array
        Quadrature points (barycentric).
    w : (Q,) array
        Weights summing to 1.
    phi : (Q, nl) array
        ``φ_p`` at the points.
    dphi : (Q, nl, 3) array
        ``∂φ_p / ∂λ_a``.
    """
    lam, w = triangle_rule(n)
    basis = lagrange_basis(order)
    nl = len(basis)
    phi = np.zeros((len(lam), nl))
    dphi = np.zeros((len(lam), nl, 3))
    for p, poly in enumerate(basis):
        for e, coef in poly.items():
            phi[:, p] += coef * np.prod(lam ** np.array(e), axis=1)
            for a in range(3):
                if e[a]:
                    d = np.array(e)
                    d[a] -= 1
                    dphi[:, p, a] += coef * e[a] * np.prod(lam**d, axis=1)
    for arr in (phi, dphi):
        arr.setflags(write=False)
    return lam, w, phi, dphi


def _metric(L: np.ndarray, area: np.ndarray) -> np.ndarray:
    """``area · ∇λ_a · ∇λ_b`` of every face, (m, 3, 3), from its edge lengths."""
    l2 = L**2
    G = np.empty((len(L), 3, 3))
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        G[:, a, a] = l2[:, a] / (4 * area)
        G[:, a, b] = G[:, b, a] = (l2[:, c] - l2[:, a] - l2[:, b]) / (8 * area)
    return G


def series_terms(max_flux: float) -> int:
    """Highest power of the series needed for faces of flux at most ``max_flux``."""
    x = 2.0 * abs(max_flux) / 3.0
    n, term = 0, 1.0
    while term > SERIES_TOL or n < x:
        n += 1
        term *= x / n
    return n


@cache
def reference_series(order: int, terms: int) -> tuple[np.ndarray, np.ndarray]:
    """Reference tensors of the power series of the local matrices in the flux ``Ω``.

    Returns
    -------
    R : (terms + 1, 3, 3, nl, nl) complex array
        ``K(Ω)[p, q] = Σ_n Ω^n Σ_ab G[a, b] R[n, a, b, p, q]``, ``G = area ∇λ_a · ∇λ_b``.
    S : (terms + 1, nl, nl) complex array
        ``M(Ω) = area Σ_n Ω^n S[n]``.
    """
    # exact for the polynomial degree terms + 2 order of the highest term
    lam, w, phi, dphi = basis_at(order, (terms + 2 * order + 3) // 2 + 1)
    nu = node_barycentrics(order)
    C = np.cross(_CENTRE, nu)  # (nl, 3): θ_p = Ω λ · C_p
    T = lam @ C.T  # (Q, nl)
    sh = phi[..., None] * (C[None] + np.cross(lam, _CENTRE)[:, None, :])  # (Q, nl, 3)
    delta = T[:, None, :] - T[:, :, None]  # (Q, p, q): θ_q − θ_p per unit flux
    nl = len(nu)
    # (iΔ)^j / j! at the points, j = 0..terms
    pw = np.ones((terms + 1,) + delta.shape, dtype=np.complex128)
    for j in range(1, terms + 1):
        pw[j] = pw[j - 1] * (1j * delta) / j
    # conj(U_p^a) U_q^b = e^{iΩΔ} (dφ_p^a − iΩ sh_p^a)(dφ_q^b + iΩ sh_q^b): coefficients of Ω^0..2
    c0 = np.einsum("xpa,xqb->xabpq", dphi, dphi)
    c1 = 1j * (np.einsum("xpa,xqb->xabpq", dphi, sh) - np.einsum("xpa,xqb->xabpq", sh, dphi))
    c2 = np.einsum("xpa,xqb->xabpq", sh, sh)
    R = np.zeros((terms + 1, 3, 3, nl, nl), dtype=np.complex128)
    S = np.zeros((terms + 1, nl, nl), dtype=np.complex128)
    mass = phi[:, :, None] * phi[:, None, :]
    for n in range(terms + 1):
        S[n] = np.einsum("x,xpq,xpq->pq", w, pw[n], mass)
        for k, ck in enumerate((c0, c1, c2)):
            if n - k >= 0:
                R[n] += np.einsum("x,xpq,xabpq->abpq", w, pw[n - k], ck)
    R.setflags(write=False)
    S.setflags(write=False)
    return R, S


def connection_local_matrices(
    L: np.ndarray, curvature: np.ndarray, order: int, area: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and mass of every face for a connection of flux ``curvature[f]``.

    Parameters
    ----------
    L : (m, 3) array
        Edge lengths, ``L[f, i]`` opposite corner ``i``.
    curvature : (m,) array
        ``Ω_f`` in the order of the face's row (counterclockwise for the local coordinates).
    order : {1, 2, 3}
    area : (m,) array, optional

    Returns
    -------
    K, M : (m, nl, nl) arrays
        Hermitian; real (those of
        :func:`~descriptors.discretization.lagrange_triangle.local_matrices`) when every
        ``Ω_f`` is 0.

    Raises
    ------
    ValueError
        A face's ``|Ω_f|`` above :data:`MAX_FACE_FLUX` (or not finite).
    """
    if area is None:
        area = face_areas_from_lengths(L)
    om = np.asarray(curvature, dtype=np.float64)
    if not np.any(om):
        return local_matrices(L, order, area)
    top = float(np.abs(om).max())
    if not top <= MAX_FACE_FLUX:
        raise ValueError(
            f"the curvature through one face is {top:.3g} rad (at most {MAX_FACE_FLUX:.3g}): "
            "refine the mesh or lower the degree or tangent power"
        )
    R, S = reference_series(order, series_terms(top))
    terms, nl = len(S) - 1, S.shape[1]
    Rk = R.reshape(terms + 1, 9, nl * nl)
    G = _metric(L, area).reshape(len(L), 9)
    # Horner in Ω, one (m, 9) × (9, nl²) product per power
    K = (G @ Rk[terms]).astype(np.complex128)
    M = np.broadcast_to(S[terms].ravel(), (len(L), nl * nl)).astype(np.complex128)
    w = om[:, None]
    for n in range(terms - 1, -1, -1):
        K = K * w + G @ Rk[n]
        M = M * w + S[n].ravel()
    return K.reshape(-1, nl, nl), area[:, None, None] * M.reshape(-1, nl, nl)
