"""Heat kernel signatures on tetrahedral solids (descriptors.signatures.heat with solid spectra).

References: the flat 3-torus's closed-form spectra (every vertex of the periodic cube carries
HKS = Z(t) / V, Z summed over the analytic eigenvalues), the double cover of a solid torus (its
trivial HKS is the mean of the base's two bundles', a different mesh solved without any bundle),
and the three-dimensional local Weyl law against the 3-torus's exact eigenvalue tail.
"""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.solid_solve import solid_bundle_spectra
from descriptors.signatures.heat import heat_kernel_signature, spectra_hks, weyl_tail
from descriptors.signatures.shape_dna import normalize
from descriptors.surfaces.solids import flat_three_torus, solid_torus, three_torus_eigenvalues

CUBE = (1.0, 1.0, 1.0)
# eigenpairs that end at a gap of the cube's spectrum: the trivial bundle's clusters
# 1 + 6 + 12 + 8 (up to 12π²), the bundle with holonomy -1 along x 2 + 8 + 10 (up to 9π²)
CLUSTERS = {"000": 27, "100": 20}
TIMES = np.array([0.1, 0.3])


def _analytic_hks(chi: str, times: np.ndarray) -> np.ndarray:
    lam = three_torus_eigenvalues(CUBE, tuple(int(c) for c in chi), 4000)
    return np.exp(-np.outer(times, lam)).sum(axis=1) / np.prod(CUBE)


def _cube_hks(chi: str, cells: int) -> np.ndarray:
    V, T, L = flat_three_torus(CUBE, (cells,) * 3)
    spectra = solid_bundle_spectra(
        V, T, k=CLUSTERS[chi], order=2, lengths=L, bundles=[chi], workers=1
    )
    (h,) = spectra_hks(spectra, TIMES)
    assert h.values.shape == (len(V), len(TIMES))
    return h.values


@pytest.mark.parametrize("chi", sorted(CLUSTERS))
def test_flat_three_torus_hks_is_the_analytic_constant(chi):
    H = _cube_hks(chi, 5)
    # every vertex is the same under the grid's translations: a constant up to rounding
    spread = (H.max(axis=0) - H.min(axis=0)) / H.max(axis=0)
    assert spread.max() < 1e-9
    exact = _analytic_hks(chi, TIMES)
    # P2 on 5 cells a side: the eigenvalues' discretization error, seen through e^{-tλ}
    np.testing.assert_allclose(H.mean(axis=0), exact, rtol=1e-3)


def test_flat_three_torus_hks_converges_at_the_p2_order():
    exact = _analytic_hks("100", TIMES)
    err = [np.abs(_cube_hks("100", n).mean(axis=0) - exact).max() / exact.max() for n in (4, 6)]
    # O(h^4): (4/6)^4 = 0.20
    assert err[0] < 2e-3
    assert err[1] / err[0] < 0.3


def test_solid_torus_hks_equals_its_double_covers():
    V, T = solid_torus(1.0, 0.4, 12, 2)
    base = solid_bundle_spectra(V, T, k=20, workers=1)
    Vc, Tc = solid_torus(1.0, 0.4, 12, 2, cover=2)
    cover = solid_bundle_spectra(Vc, Tc, k=40, bundles="trivial", workers=1)
    times = np.array([0.5, 1.0, 2.0])
    trivial, twisted = spectra_hks(base, times)
    assert [trivial.chi, twisted.chi] == ["0", "1"]
    (lifted,) = spectra_hks(cover, times)
    # the cover's first sheet holds the base's vertices in the base's order; the lifts of the
    # base's eigenfunctions, normalized on twice the volume, give half of each bundle's HKS
    mean = 0.5 * (trivial.values + twisted.values)
    assert max(trivial.tail.max(), twisted.tail.max()) < 1e-7  # truncation below the check
    np.testing.assert_allclose(lifted.values[: len(V)], mean, rtol=1e-9)
    # HKS_trivial - HKS_twisted = 2 k(x, σx) on the cover: positive once the heat has gone
    # around the core (at t = 0.5 the discrete kernel between the sheets is still ~1e-7 and
    # may dip below zero)
    assert np.all(trivial.values[:, 1:] > twisted.values[:, 1:])


def test_solid_trace_tail_follows_the_three_dimensional_weyl_law():
    lengths = (1.0, 1.3, 0.8)
    volume = float(np.prod(lengths))
    lam = three_torus_eigenvalues(lengths, (0, 0, 0), 20000)
    for K in (200, 1000):
        for t in (0.002, 0.01):
            actual = np.exp(-t * lam[K:]).sum()
            estimate = weyl_tail(lam[:K], [t], volume, dimension=3)[0]
            assert 0.8 < estimate / actual < 1.25, (K, t)
    # at t -> 0 the whole trace is the tail of lambda_K = 0: V / (4 pi t)^(3/2)
    t = 1e-3
    np.testing.assert_allclose(
        weyl_tail(np.zeros(1), [t], volume, dimension=3)[0],
        np.exp(-t * lam).sum(),
        rtol=0.05,
    )


def test_hks_of_a_solid_uses_the_volume_estimates():
    V, T, L = flat_three_torus(CUBE, (4, 4, 4))
    spectra = solid_bundle_spectra(V, T, k=27, lengths=L, bundles="trivial", workers=1)
    b = spectra.bundles[0]
    (h,) = spectra_hks(spectra, TIMES)
    np.testing.assert_allclose(
        h.trace_tail, weyl_tail(b.eigenvalues, TIMES, 1.0, dimension=3) / h.trace
    )
    # the two-dimensional estimate of the same spectrum is another number
    surface_like = heat_kernel_signature(b, TIMES, len(V), area=1.0)
    assert np.all(np.abs(surface_like.trace_tail / h.trace_tail - 1) > 0.5)
    with pytest.raises(ValueError, match="not both"):
        heat_kernel_signature(b, TIMES, len(V), area=1.0, volume=1.0)
    with pytest.raises(ValueError, match="dimension"):
        weyl_tail(b.eigenvalues, TIMES, dimension=4)


def test_weyl_normalization_of_a_solid_counts_eigenvalues():
    # N(λ) = V λ^{3/2} / (6π²): on the exact spectrum of a 3-torus the k-th value is ≈ k
    lengths = (1.0, 1.3, 0.8)
    lam = three_torus_eigenvalues(lengths, (0, 0, 0), 3001)[1:]
    count = normalize(lam, float(np.prod(lengths)), "weyl", dimension=3)
    k = np.arange(1, len(lam) + 1)
    assert abs(np.mean(count[1000:] / k[1000:]) - 1) < 0.05
    # "area" on a solid is λ·V^{2/3}: invariant when the solid is scaled by s
    s = 1.7
    np.testing.assert_allclose(
        normalize(lam / s**2, np.prod(lengths) * s**3, "area", 3),
        normalize(lam, np.prod(lengths), "area", 3),
        rtol=1e-12,
    )
