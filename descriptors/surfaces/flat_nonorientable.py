"""The flat Klein bottle and the flat Möbius strip (intrinsic lengths) with their exact spectra.

Both are an ``nx × ny`` grid of a rectangle with one pair of sides glued with a flip
(:mod:`descriptors.surfaces.grid`), given as ``(V, F, L)`` like the orientable flat shapes of
:mod:`descriptors.surfaces.flat_orientable`: ``L`` holds the intrinsic edge lengths, ``V`` the
rectangle coordinates for display only (wrong across the flipped seam). The exact spectra come
from the orientable double cover (a torus, a cylinder) and the parity of its eigenfunctions
under the deck map.

Bundle labels χ are holonomy bits along the reference loops of
:func:`descriptors.surfaces.seams.seam_loops`; :func:`descriptors.surfaces.seams.seam_edges`
gives a transition set for each label.
"""

from __future__ import annotations

import numpy as np

from descriptors.surfaces.grid import glued_grid
from descriptors.surfaces.lattice_spectra import chi_bits, first_k

__all__ = [
    "flat_klein_bottle",
    "flat_moebius_strip",
    "flat_klein_bottle_eigenvalues",
    "flat_moebius_eigenvalues",
]


def flat_klein_bottle(
    a: float, b: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat Klein bottle: ``[0, a] × [0, b]`` with ``(x, 0) ~ (x, b)`` and ``(0, y) ~ (a, b − y)``.

    The y sides are glued ordinarily, the x sides with a flip. Vertex ``(i, j)`` (``i < nx``,
    ``j < ny``) has index ``i*ny + j``; the grid node ``(nx, j)`` of the rectangle is the vertex
    ``(0, (ny − j) mod ny)``. ``ny`` must be even so that the core loop y = b/2 is a grid row.

    Parameters
    ----------
    a, b : float
        Side lengths.
    nx, ny : int
        Cells along x (≥ 3) and y (≥ 4, even).

    Returns
    -------
    V, F, L : numpy.ndarray
        Display coordinates (nx·ny, 3), faces (2·nx·ny, 3), intrinsic lengths (2·nx·ny, 3).

    Notes
    -----
    Labels (see :func:`~descriptors.surfaces.seams.seam_loops`): χ[0] is the holonomy along
    the core loop y = b/2, x: 0 → a (it closes because (a, b/2) ~ (0, b/2)); χ[1] is the
    holonomy along the loop x = const, y: 0 → b. H¹(K; Z2) = Z2², so these are the four
    bundles. (The other closed horizontal loop y = 0 has holonomy χ[0] + χ[1] mod 2.)

    Spectrum, from the double cover: the torus ``T = [0, 2a] × [0, b]`` with deck map
    ``g(x, y) = (x + a, b − y)``. A section is a function on T, antiperiodic in y iff
    χ[1] = 1, with ``f∘g = (−1)^{χ[0]} f``. On T the eigenfunctions are
    ``X_m(x) Y_n(y)`` with ``X_m ∈ span{cos, sin}(π m x / a)`` (shift by a multiplies by
    (−1)^m) and ``Y_n ∈ span{cos, sin}(2π(n + χ[1]/2) y / b)``; ``y ↦ b − y`` leaves one
    ``Y_n`` even and one odd, except for χ[1] = 0, n = 0 (only the constant, even). Hence

        λ = (π m / a)² + (2π (n + χ[1]/2) / b)²,   m, n ≥ 0,

    with multiplicity ``(1 if m = 0 else 2) × c``, where ``c = 1`` if χ[1] = 1 or n ≥ 1 and,
    for χ[1] = 0, n = 0, ``c = 1`` iff ``m + χ[0]`` is even (else 0). The two bundles with
    χ[1] = 1 are isospectral (the isometry y ↦ y + b/2 exchanges them).
    """

    def vertex(I: np.ndarray, J: np.ndarray) -> np.ndarray:
        # The flipped gluing maps the rectangle node (nx, j) onto the vertex (0, ny - j).
        return (I % nx) * ny + np.where(I == nx, ny - J, J) % ny

    return glued_grid(a, b, nx, ny, ny, vertex, even_ny=True)


def flat_moebius_strip(
    a: float, h: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat Möbius strip: ``[0, a] × [0, h]`` with ``(0, y) ~ (a, h − y)``.

    The lines y = 0 and y = h form ONE boundary loop of length 2a. Vertex ``(i, j)``
    (``i < nx``, ``j ≤ ny``) has index ``i*(ny+1) + j``; the node ``(nx, j)`` is the vertex
    ``(0, ny − j)``. ``ny`` must be even so that the core loop y = h/2 is a grid row.

    Parameters
    ----------
    a : float
        Length of the core loop.
    h : float
        Width.
    nx, ny : int
        Cells along (≥ 3) and across (≥ 4, even).

    Returns
    -------
    V, F, L : numpy.ndarray
        Display coordinates (nx·(ny+1), 3), faces (2·nx·ny, 3), intrinsic lengths (2·nx·ny, 3).

    Notes
    -----
    Label: χ is the holonomy along the core loop y = h/2, x: 0 → a (H¹(M; Z2) = Z2).

    Spectrum, from the double cover: the cylinder of circumference 2a and height h with deck
    map ``g(x, y) = (x + a, h − y)``; a section satisfies ``f∘g = (−1)^χ f``. With
    ``X_m ∈ span{cos, sin}(π m x / a)`` and ``Y_n = cos(π n y / h)`` (Neumann, n ≥ 0, parity
    (−1)^n under y ↦ h − y) or ``sin(π n y / h)`` (Dirichlet, n ≥ 1, parity (−1)^{n+1}):

        λ = (π m / a)² + (π n / h)²,   m ≥ 0,

    with multiplicity ``1 if m = 0 else 2``, kept iff ``m + n + χ + δ`` is even
    (δ = 0 Neumann, 1 Dirichlet).
    """

    def vertex(I: np.ndarray, J: np.ndarray) -> np.ndarray:
        # the node (nx, j) is the vertex (0, ny - j); both boundary rows are kept
        return (I % nx) * (ny + 1) + np.where(I == nx, ny - J, J)

    return glued_grid(a, h, nx, ny, ny + 1, vertex, even_ny=True)


def flat_klein_bottle_eigenvalues(a: float, b: float, chi: tuple[int, int], k: int) -> np.ndarray:
    """First ``k`` eigenvalues of the flat Klein bottle bundle χ (see :func:`flat_klein_bottle`).

    Parameters
    ----------
    a, b : float
        Side lengths of the rectangle (flipped gluing of the x sides).
    chi : tuple of int
        χ[0]: holonomy along the core loop y = b/2; χ[1]: along x = const, y: 0 → b.
    k : int
        Number of eigenvalues.

    Returns
    -------
    numpy.ndarray
        (k,) ascending, with multiplicity.
    """
    c0, c1 = chi_bits(chi, 2)

    def spectrum(M: int) -> tuple[np.ndarray, np.ndarray, float]:
        m = np.arange(M + 1)[:, None]
        n = np.arange(M + 1)[None, :]
        lam = (np.pi * m / a) ** 2 + (2 * np.pi * (n + 0.5 * c1) / b) ** 2
        dim_x = np.where(m == 0, 1, 2)
        # Only the y-constant level (χ[1] = 0, n = 0) has a single, even, y factor.
        keep = np.where((c1 == 1) | (n >= 1), 1, ((m + c0) % 2 == 0).astype(int))
        mult = np.broadcast_to(dim_x * keep, lam.shape)
        bound = min((np.pi * (M + 1) / a) ** 2, (2 * np.pi * (M + 1) / b) ** 2)
        return lam.ravel(), mult.ravel(), bound

    return first_k(k, spectrum)


def flat_moebius_eigenvalues(
    a: float, h: float, chi: int, k: int, bc: str = "neumann"
) -> np.ndarray:
    """First ``k`` eigenvalues of the flat Möbius strip bundle χ (see :func:`flat_moebius_strip`).

    Parameters
    ----------
    a, h : float
        Core length and width.
    chi : int
        Holonomy bit along the core loop.
    k : int
        Number of eigenvalues.
    bc : {"neumann", "dirichlet"}, optional
        Condition on the (single) boundary loop.

    Returns
    -------
    numpy.ndarray
        (k,) ascending, with multiplicity.
    """
    (c,) = chi_bits(chi, 1)
    if bc not in ("neumann", "dirichlet"):
        raise ValueError(f"bc must be 'neumann' or 'dirichlet' (one boundary loop), got {bc!r}")
    delta = int(bc == "dirichlet")

    def spectrum(M: int) -> tuple[np.ndarray, np.ndarray, float]:
        m = np.arange(M + 1)[:, None]
        n = np.arange(delta, M + 1 + delta)[None, :]
        lam = (np.pi * m / a) ** 2 + (np.pi * n / h) ** 2
        mult = np.where(m == 0, 1, 2) * ((m + n + c + delta) % 2 == 0)
        bound = min((np.pi * (M + 1) / a) ** 2, (np.pi * (M + 1 + delta) / h) ** 2)
        return lam.ravel(), mult.ravel(), bound

    return first_k(k, spectrum)
