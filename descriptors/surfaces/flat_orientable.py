"""The flat torus and the flat cylinder (intrinsic lengths) with their exact bundle spectra.

Both are an ``nx × ny`` grid of a rectangle with sides identified
(:mod:`descriptors.surfaces.grid`), given as ``(V, F, L)``: an *abstract* triangulation with
``L[f, i]`` the length of the edge opposite corner ``i`` of face ``f`` measured in the rectangle.
``V`` holds the rectangle coordinates of the vertices for display only (it cannot give the right
lengths of edges that cross a glued side).

Bundle labels χ are holonomy bits along the reference loops of
:func:`descriptors.surfaces.seams.seam_loops` (χ[i] = 1 when a section changes sign once
transported along loop i); :func:`descriptors.surfaces.seams.seam_edges` gives a transition set
for each label.
"""

from __future__ import annotations

import numpy as np

from descriptors.surfaces.grid import glued_grid
from descriptors.surfaces.lattice_spectra import chi_bits, first_k

__all__ = [
    "flat_torus",
    "flat_cylinder",
    "flat_torus_eigenvalues",
    "flat_cylinder_eigenvalues",
]


def flat_torus(a: float, b: float, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat torus ``[0, a] × [0, b]`` with ``(0, y) ~ (a, y)`` and ``(x, 0) ~ (x, b)``.

    Vertex ``(i, j)`` (``i < nx`` along x, ``j < ny`` along y) has index ``i*ny + j``.

    Parameters
    ----------
    a, b : float
        Side lengths (circumferences of the two loops).
    nx, ny : int
        Cells along x and y (at least 3).

    Returns
    -------
    V : numpy.ndarray
        (nx·ny, 3) rectangle coordinates ``(i a/nx, j b/ny, 0)``, for display only.
    F : numpy.ndarray
        (2·nx·ny, 3) int64 faces.
    L : numpy.ndarray
        (2·nx·ny, 3) intrinsic edge lengths (opposite each corner).

    Notes
    -----
    Spectrum of the bundle χ = (χ1, χ2) (holonomy χ1 along x, χ2 along y, see
    :func:`~descriptors.surfaces.seams.seam_loops`):
    ``λ = 4π²((m + χ1/2)²/a² + (n + χ2/2)²/b²)``, ``m, n ∈ Z``
    (see :func:`flat_torus_eigenvalues`).
    """
    return glued_grid(a, b, nx, ny, ny, lambda I, J: (I % nx) * ny + (J % ny))


def flat_cylinder(
    a: float, h: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat cylinder ``[0, a] × [0, h]`` with ``(0, y) ~ (a, y)``; boundary circles y = 0, y = h.

    Vertex ``(i, j)`` (``i < nx``, ``j ≤ ny``; ny+1 rows) has index ``i*(ny+1) + j``.

    Parameters
    ----------
    a : float
        Circumference.
    h : float
        Height.
    nx, ny : int
        Cells around and along (at least 3).

    Returns
    -------
    V, F, L : numpy.ndarray
        Display coordinates (nx·(ny+1), 3), faces (2·nx·ny, 3), intrinsic lengths (2·nx·ny, 3).

    Notes
    -----
    Spectrum of the bundle χ (holonomy along the circle x ↦ x + a):
    ``λ = (2π(m + χ/2)/a)² + (π n/h)²``, ``m ∈ Z``, with ``n ≥ 0`` for Neumann and ``n ≥ 1``
    for Dirichlet at both circles; mixed conditions give ``(π(n + 1/2)/h)²``, ``n ≥ 0``.
    """
    return glued_grid(a, h, nx, ny, ny + 1, lambda I, J: (I % nx) * (ny + 1) + J)


def flat_torus_eigenvalues(a: float, b: float, chi: tuple[int, int], k: int) -> np.ndarray:
    """First ``k`` eigenvalues of the flat torus bundle χ (holonomy χ1 along x, χ2 along y).

    ``λ = 4π²((m + χ1/2)²/a² + (n + χ2/2)²/b²)``, ``m, n ∈ Z``.

    Parameters
    ----------
    a, b : float
        Side lengths.
    chi : tuple of int
        (χ1, χ2) bits.
    k : int
        Number of eigenvalues.

    Returns
    -------
    numpy.ndarray
        (k,) ascending, with multiplicity.
    """
    c1, c2 = chi_bits(chi, 2)

    def spectrum(M: int) -> tuple[np.ndarray, np.ndarray, float]:
        m = np.arange(-M, M + 1) + 0.5 * c1
        n = np.arange(-M, M + 1) + 0.5 * c2
        lam = 4 * np.pi**2 * (m[:, None] ** 2 / a**2 + n[None, :] ** 2 / b**2)
        bound = 4 * np.pi**2 * (M + 0.5) ** 2 / max(a, b) ** 2
        return lam.ravel(), np.ones(lam.size, dtype=int), bound

    return first_k(k, spectrum)


def _bc_pair(bc: str | tuple[str, str]) -> tuple[str, str]:
    pair = (bc, bc) if isinstance(bc, str) else tuple(bc)
    pair = tuple(s.lower() for s in pair)
    if len(pair) != 2 or any(s not in ("neumann", "dirichlet") for s in pair):
        raise ValueError(f"bc must be 'neumann', 'dirichlet' or a pair of them, got {bc!r}")
    return pair  # type: ignore[return-value]


def flat_cylinder_eigenvalues(
    a: float, h: float, chi: int, k: int, bc: str | tuple[str, str] = "neumann"
) -> np.ndarray:
    """First ``k`` eigenvalues of the flat cylinder bundle χ (holonomy around the circle).

    ``λ = (2π(m + χ/2)/a)² + (π (n + s)/h)²``, ``m ∈ Z``, where ``n ≥ 0, s = 0`` for Neumann
    at both circles, ``n ≥ 1, s = 0`` for Dirichlet at both, ``n ≥ 0, s = 1/2`` for mixed.

    Parameters
    ----------
    a, h : float
        Circumference and height.
    chi : int
        Holonomy bit along the circle x ↦ x + a.
    k : int
        Number of eigenvalues.
    bc : str or (str, str), optional
        "neumann"/"dirichlet" for both circles, or (condition at y = 0, condition at y = h).

    Returns
    -------
    numpy.ndarray
        (k,) ascending, with multiplicity.
    """
    (c,) = chi_bits(chi, 1)
    bottom, top = _bc_pair(bc)
    n_dirichlet = (bottom == "dirichlet") + (top == "dirichlet")

    def spectrum(M: int) -> tuple[np.ndarray, np.ndarray, float]:
        m = np.arange(-M, M + 1) + 0.5 * c
        n = np.arange(M + 1) + {0: 0.0, 1: 0.5, 2: 1.0}[n_dirichlet]
        lam = (2 * np.pi * m[:, None] / a) ** 2 + (np.pi * n[None, :] / h) ** 2
        bound = min((2 * np.pi * (M + 0.5) / a) ** 2, (np.pi * (M + 1) / h) ** 2)
        return lam.ravel(), np.ones(lam.size, dtype=int), bound

    return first_k(k, spectrum)
