"""The solid torus of revolution by separation of variables: the 2-D spectral reference
(:mod:`descriptors.surfaces.solid_torus_reference`) checked against Bessel zeros, its thin limit
and its own grid, then the P1 and P2 spectra of the tetrahedral solid torus, both bundles and
both boundary conditions, against it, with the convergence order under refinement."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import jn_zeros, jnp_zeros

from descriptors.spectra import solid_bundle_spectra
from descriptors.surfaces.solid_torus_reference import (
    meridian_eigenvalues,
    solid_torus_eigenvalues,
)
from descriptors.surfaces.solids import solid_torus

MAJOR, MINOR = 1.0, 0.4
K = 12
BCS = ("neumann", "dirichlet")


def _disk_eigenvalues(radius: float, k: int, bc: str) -> np.ndarray:
    """The ``k`` lowest Laplacian eigenvalues of a disk: squared Bessel zeros over ``a²``.

    ``J_n(j) = 0`` (Dirichlet) or ``J_n'(j) = 0`` (Neumann, with the constant), ``n > 0`` twice.
    """
    values = [0.0] if bc == "neumann" else []
    for n in range(k + 1):
        zeros = jn_zeros(n, k) if bc == "dirichlet" else jnp_zeros(n, k)
        values += [z for z in zeros for _ in range(1 if n == 0 else 2)]
    return np.sort(np.array(values) ** 2 / radius**2)[:k]


@pytest.fixture(scope="module")
def reference() -> dict[tuple[bool, str], np.ndarray]:
    """The reference spectra of both bundles, both conditions (computed once: ~6 s)."""
    return {
        (twisted, bc): solid_torus_eigenvalues(MAJOR, MINOR, K, twisted=twisted, bc=bc)
        for twisted in (False, True)
        for bc in BCS
    }


# --------------------------------------------------------------------------------------------
# the reference itself
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("major, minor", [(1.0, 0.4), (3.0, 2.5)])
def test_half_frequency_dirichlet_is_the_disk(major, minor):
    """``u = v / √r`` turns the meridian operator into ``−Δv + (m² − 1/4) v / r²``: at
    ``m = 1/2`` (the twisted bundle's first frequency) with ``u = 0`` on the circle its
    eigenvalues are exactly the disk's, ``j_{n,k}² / a²``, however fat the torus."""
    lam = meridian_eigenvalues(major, minor, 0.5, 10, "dirichlet")
    np.testing.assert_allclose(lam, _disk_eigenvalues(minor, 10, "dirichlet"), rtol=1e-9)


def test_thin_limit():
    """As ``R → ∞`` the meridian problem tends to the disk's: Dirichlet at ``m = 0`` is off
    by the potential ``−1/(4R²)`` to leading order, Neumann by ``O(1/R²)`` (the Robin term of
    the transformed condition averages out to first order)."""
    for major in (25.0, 100.0):
        d = meridian_eigenvalues(major, 1.0, 0.0, 8, "dirichlet")
        shift = d - _disk_eigenvalues(1.0, 8, "dirichlet")
        np.testing.assert_allclose(shift * major**2, -0.25, atol=0.05 * 25 / major)
        n = meridian_eigenvalues(major, 1.0, 0.0, 8, "neumann")
        assert abs(n[0]) < 1e-9
        assert np.abs(n - _disk_eigenvalues(1.0, 8, "neumann")).max() < 1.0 / major**2


@pytest.mark.parametrize("m", [0.0, 0.5, 3.0])
@pytest.mark.parametrize("bc", BCS)
def test_grid_convergence(m, bc):
    """Spectral convergence: a coarser grid agrees with the default one to rounding."""
    coarse = meridian_eigenvalues(MAJOR, MINOR, m, 8, bc, radial=24, angular=32)
    fine = meridian_eigenvalues(MAJOR, MINOR, m, 8, bc)
    assert np.max(np.abs(coarse - fine) / np.maximum(fine, 1.0)) < 1e-9


def test_reference_structure(reference):
    """Neumann below Dirichlet (min–max), the constant only in the trivial Neumann spectrum,
    the twisted spectrum in pairs (``cos(mθ)``, ``sin(mθ)`` with ``m ∈ ℤ + 1/2``)."""
    for twisted in (False, True):
        assert np.all(reference[twisted, "neumann"] < reference[twisted, "dirichlet"])
    assert abs(reference[False, "neumann"][0]) < 1e-9
    assert reference[True, "neumann"][0] > 0.1
    for bc in BCS:
        pairs = reference[True, bc].reshape(-1, 2)
        np.testing.assert_allclose(pairs[:, 0], pairs[:, 1], rtol=1e-9)


# --------------------------------------------------------------------------------------------
# the tetrahedral solid torus against it
# --------------------------------------------------------------------------------------------


def _errors(reference, slices: int, rings: int, order: int, bc: str) -> dict[str, float]:
    """Largest relative eigenvalue error of each bundle (``"0"`` trivial, ``"1"`` twisted)."""
    V, T = solid_torus(MAJOR, MINOR, slices, rings)
    spectra = solid_bundle_spectra(V, T, k=K, order=order, bc=bc, workers=1)
    out = {}
    for b in spectra.bundles:
        exact = reference["1" in b.chi, bc]
        nz = exact > 1e-6
        if not nz.all():  # the trivial Neumann constant
            assert np.all(np.abs(b.eigenvalues[~nz]) < 1e-8)
        out[b.chi] = float(np.max(np.abs(b.eigenvalues[nz] - exact[nz]) / exact[nz]))
    return out


# (order, coarse and fine (slices, rings), largest error on the fine mesh): measured errors
# 0.030 (P1 Neumann), 0.126 (P1 Dirichlet), 0.049 (P2 Neumann), 0.067 (P2 Dirichlet)
CASES = [
    (1, (24, 2), (48, 4), {"neumann": 0.04, "dirichlet": 0.15}),
    (2, (12, 1), (24, 2), {"neumann": 0.06, "dirichlet": 0.08}),
]


@pytest.mark.parametrize("order, coarse, fine, tol", CASES, ids=["P1", "P2"])
@pytest.mark.parametrize("bc", BCS)
def test_fe_solid_torus_against_the_reference(reference, order, coarse, fine, tol, bc):
    """Both bundles within the measured error; halving h (twice the slices and rings) divides
    it by about 4: order 2 for P1, and for P2 too, which the polyhedral boundary limits (the
    inscribed polyhedron differs from the torus by O(h²) in volume and boundary)."""
    e0 = _errors(reference, *coarse, order, bc)
    e1 = _errors(reference, *fine, order, bc)
    assert set(e1) == {"0", "1"}
    for chi in e1:
        assert e1[chi] < tol[bc], (chi, e1)
        rate = np.log2(e0[chi] / e1[chi])
        assert 1.7 < rate < 2.8, (chi, e0, e1, rate)
