"""Tests of descriptors.surfaces.sturm_liouville against analytic flat-torus spectra and by
refinement."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.surfaces.sturm_liouville import (
    sturm_liouville_eigenvalues,
    sturm_liouville_matrices,
    surface_of_revolution_eigenvalues,
    torus_of_revolution_eigenvalues,
)


def _flat_torus(a, b, chi, k):
    m = np.arange(-30, 31)
    lam = (
        4
        * np.pi**2
        * ((m[:, None] + chi[0] / 2) ** 2 / a**2 + (m[None, :] + chi[1] / 2) ** 2 / b**2)
    )
    return np.sort(lam.ravel())[:k]


def _const(c):
    return lambda t: np.full_like(t, c)


@pytest.mark.parametrize("antiperiodic", [False, True])
def test_circle_constant_weight(antiperiodic):
    L, beta, c = 2.0, 1.5, 0.7
    vals = sturm_liouville_eigenvalues(_const(c), L, beta, 7, 60, antiperiodic, order=3)
    m = np.arange(-10, 11) + 0.5 * antiperiodic
    exact = np.sort(beta**2 / c**2 + (2 * np.pi * m / L) ** 2)[:7]
    assert np.allclose(vals, exact, rtol=1e-6)


@pytest.mark.parametrize("chi", [(0, 0), (1, 0), (0, 1), (1, 1)])
def test_constant_weight_is_flat_torus(chi):
    c, L = 0.3, 1.7  # circumferences 2πc along φ and L along t
    vals = surface_of_revolution_eigenvalues(_const(c), L, chi, 25, n_elements=80, order=3)
    assert np.allclose(vals, _flat_torus(2 * np.pi * c, L, chi, 25), rtol=1e-7, atol=1e-9)


def test_periodic_matrices():
    A, B = sturm_liouville_matrices(_const(1.0), 1.0, 0.0, 10, order=2)
    one = np.ones(A.shape[0])
    assert A.shape == (20, 20)
    assert np.allclose(A @ one, 0)  # constants are in the kernel for β = 0, periodic
    assert np.isclose(one @ B @ one, 1.0)  # ∫ w = 1
    Aa, _ = sturm_liouville_matrices(_const(1.0), 1.0, 0.0, 10, antiperiodic=True, order=2)
    assert np.linalg.eigvalsh(Aa.toarray()).min() > 1e-6  # no kernel when antiperiodic


@pytest.mark.parametrize("order,expected", [(1, 2.0), (2, 4.0), (3, 6.0)])
@pytest.mark.parametrize("antiperiodic", [False, True])
def test_convergence_order_constant(order, expected, antiperiodic):
    L, beta, c = 2.0, 0.5, 0.7
    m = np.arange(-10, 11) + 0.5 * antiperiodic
    exact = np.sort(beta**2 / c**2 + (2 * np.pi * m / L) ** 2)[:5]
    errs = [
        np.abs(
            sturm_liouville_eigenvalues(_const(c), L, beta, 5, n, antiperiodic, order) - exact
        ).max()
        for n in (10, 20, 40)
    ]
    rates = np.log2(np.array(errs[:-1]) / errs[1:])
    assert np.all(np.abs(rates - expected) < 0.25), rates


@pytest.mark.parametrize("order,expected", [(1, 2.0), (2, 4.0)])
def test_convergence_order_torus(order, expected):
    R, r = 1.0, 0.4

    def w(t):
        return R + r * np.cos(t / r)

    L = 2 * np.pi * r
    ref = sturm_liouville_eigenvalues(w, L, 1.5, 6, 400, False, order=3)
    errs = [
        np.abs(sturm_liouville_eigenvalues(w, L, 1.5, 6, n, False, order) - ref).max()
        for n in (16, 32, 64)
    ]
    rates = np.log2(np.array(errs[:-1]) / errs[1:])
    assert np.all(np.abs(rates - expected) < 0.3), rates


@pytest.mark.parametrize("chi", [(0, 0), (1, 0), (0, 1), (1, 1)])
def test_torus_of_revolution_against_high_resolution(chi):
    k = 30
    coarse = torus_of_revolution_eigenvalues(1.0, 0.4, chi, k, n_elements=40, order=3)
    fine = torus_of_revolution_eigenvalues(1.0, 0.4, chi, k, n_elements=400, order=3)
    assert np.allclose(coarse, fine, rtol=1e-6)
    assert (fine[0] < 1e-10) == (chi == (0, 0))
    # Multiplicities: β > 0 eigenvalues come in pairs; only chi1 = 0 has simple ones (β = 0).
    _, counts = np.unique(np.round(fine, 8), return_counts=True)
    if chi[0] == 1:
        assert np.all(counts % 2 == 0)
    else:
        assert np.any(counts % 2 == 1)


def test_torus_bundles_differ_and_weyl():
    k = 200
    specs = {
        c: torus_of_revolution_eigenvalues(1.0, 0.4, c, k, n_elements=80)
        for c in [(0, 0), (1, 0), (0, 1), (1, 1)]
    }
    for c in specs:
        for d in specs:
            if c != d:
                assert not np.allclose(specs[c][:10], specs[d][:10], rtol=1e-3)
    area = 4 * np.pi**2 * 1.0 * 0.4
    for s in specs.values():
        assert abs(s[-1] * area / (4 * np.pi * k) - 1) < 0.1


def test_sturm_liouville_rejects_bad_input():
    with pytest.raises(ValueError):
        sturm_liouville_eigenvalues(_const(1.0), 1.0, 0.0, 3, 10, order=4)
    with pytest.raises(ValueError):
        sturm_liouville_eigenvalues(lambda t: np.cos(t), 4.0, 0.0, 3, 10)
    with pytest.raises(ValueError):
        torus_of_revolution_eigenvalues(0.3, 0.4, (0, 0), 3)
    with pytest.raises(ValueError):
        surface_of_revolution_eigenvalues(_const(1.0), 1.0, (2, 0), 3)
