"""Spectra of connection Laplacians known without a mesh: references for complex line bundles.

- The unit sphere: a line bundle of degree ``d`` (``TM^{⊗N} ⊗ L_D`` has ``d = 2N + D``) with
  its rotation-invariant connection has the monopole harmonics, ``l(l+1) − (d/2)²`` for
  ``l = |d|/2, |d|/2 + 1, …``, each ``2l + 1`` times (Wu and Yang's monopole harmonics; TM gives
  ``l(l+1) − 1``, ``l ≥ 1``).
- A flat torus of area ``A`` with a uniform field of total flux ``2πD``: the Landau levels
  ``(2j + 1) 2π|D| / A``, each ``|D|`` times, whatever the flat holonomy.
- A torus of revolution: ``TM^{⊗N}`` (times a flat bundle) by separation of variables
  (:func:`revolution_connection_eigenvalues`), a 1-D problem per angular frequency solved in a
  Fourier basis.

numpy and scipy only.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["sphere_bundle_eigenvalues", "landau_levels", "revolution_connection_eigenvalues"]


def sphere_bundle_eigenvalues(d: int, k: int) -> np.ndarray:
    """The first ``k`` eigenvalues of the degree-``d`` bundle of the unit sphere.

    Parameters
    ----------
    d : int
        Total degree (``2N + D`` for ``TM^{⊗N} ⊗ L_D``).
    k : int

    Returns
    -------
    (k,) float array
        ``l(l+1) − (d/2)²`` for ``l = |d|/2, |d|/2 + 1, …``, each ``2l + 1`` times.
    """
    out: list[float] = []
    l2 = abs(d)  # 2l
    while len(out) < k:
        lam = (l2 / 2) * (l2 / 2 + 1) - (d / 2) ** 2
        out += [lam] * (l2 + 1)
        l2 += 2
    return np.array(out[:k])


def landau_levels(D: int, area: float, k: int) -> np.ndarray:
    """The first ``k`` Landau levels ``(2j + 1) 2π|D| / area``, each ``|D|`` times.

    Parameters
    ----------
    D : int
        Degree (the flux over ``2π``), nonzero.
    area : float
        The flat torus's area.
    k : int

    Returns
    -------
    (k,) float array
    """
    j = np.repeat(np.arange(k), abs(D))[:k]
    return (2 * j + 1) * 2 * np.pi * abs(D) / area


def revolution_connection_eigenvalues(
    R: float, r: float, N: int, k: int, modes: int = 48, h: tuple[float, float] = (0.0, 0.0)
) -> np.ndarray:
    """``TM^{⊗N}`` (times a flat bundle) of the torus of revolution by separation of variables.

    With the arc length ``s`` of the profile circle, ``ρ(s) = R + r cos(s/r)`` and the frame
    ``(∂s, ∂φ/ρ)``, a section ``g(s) e^{imφ}`` has energy ``∫ (|g′|² + ((m + Nρ′)/ρ)² |g|²) ρ``,
    so ``−(ρ g′)′ + ρ ((m + Nρ′)/ρ)² g = λ ρ g``; it is solved with a Fourier basis of
    ``2 modes + 1`` terms (spectral accuracy) for every ``m`` that can contribute. A flat factor
    of holonomy ``e^{2πi h1}`` along the parallel and ``e^{2πi h2}`` along the meridian shifts
    ``m ∈ Z + h1`` and the Fourier exponents to ``Z + h2``.

    Parameters
    ----------
    R, r : float
        Major and minor radius (``r < R``).
    N : int
        Power of the tangent bundle.
    k : int
        Eigenvalues wanted.
    modes : int
        Fourier modes on each side of zero.
    h : (float, float)
        Flat holonomy phases along the parallel and the meridian, in turns.

    Returns
    -------
    (k,) float array
    """
    Ls = 2 * np.pi * r
    s = np.arange(8 * modes) * Ls / (8 * modes)
    w = np.full(len(s), Ls / len(s))  # the trapezoid rule is exact for these trigonometric terms
    rho = R + r * np.cos(s / r)
    drho = -np.sin(s / r)
    n = np.arange(-modes, modes + 1) + h[1]
    E = np.exp(2j * np.pi * np.outer(s, n) / Ls)
    dE = E * (2j * np.pi * n / Ls)
    B = (E.conj().T * (w * rho)) @ E
    K0 = (dE.conj().T * (w * rho)) @ dE
    out = []
    for m in range(-k - 4 * abs(N) - 2, k + 4 * abs(N) + 3):
        V = ((m + h[0] + N * drho) / rho) ** 2
        A = K0 + (E.conj().T * (w * rho * V)) @ E
        out.append(sla.eigh(A, B, eigvals_only=True, subset_by_index=[0, k - 1]))
    return np.sort(np.concatenate(out))[:k]
