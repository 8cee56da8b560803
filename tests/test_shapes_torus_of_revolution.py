"""The torus of revolution: mesh, loops, and its bundle spectra against the Sturm–Liouville
reference."""

from __future__ import annotations

import igl
import numpy as np

from descriptors.surfaces.manifold import check_closed_manifold
from descriptors.surfaces.sturm_liouville import torus_of_revolution_eigenvalues
from descriptors.surfaces.torus_of_revolution import torus_loops, torus_of_revolution
from tests.surface_reference import bundle_eigs, holonomy, signed_volume


def test_torus_of_revolution_mesh():
    R, r, nu, nv = 1.0, 0.4, 30, 12
    V, F = torus_of_revolution(R, r, nu, nv)
    assert V.shape == (nu * nv, 3) and F.shape == (2 * nu * nv, 3) and F.dtype == np.int64
    check_closed_manifold(F, 0)
    vol = 2 * np.pi**2 * R * r**2
    assert 0.9 * vol < signed_volume(V, F) < vol
    i, j = 3, 5
    u, v = 2 * np.pi * i / nu, 2 * np.pi * j / nv
    assert np.allclose(
        V[i * nv + j],
        [(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)],
    )
    par, mer = torus_loops(nu, nv)
    assert np.allclose(np.hypot(V[par, 0], V[par, 1]), R + r) and np.allclose(V[par, 2], 0)
    assert np.allclose(V[mer, 1], 0) and np.allclose(np.hypot(V[mer, 0] - R, V[mer, 2]), r)


def test_torus_of_revolution_bundles_match_sturm_liouville():
    R, r, nu, nv = 1.0, 0.4, 90, 36
    V, F = torus_of_revolution(R, r, nu, nv)
    L = igl.edge_lengths(V, F)
    par, mer = torus_loops(nu, nv)
    # Transition sets: the meridian circle is crossed by the parallel, and vice versa.
    S_par = np.column_stack([mer, np.roll(mer, -1)])
    S_mer = np.column_stack([par, np.roll(par, -1)])
    k = 10
    for chi in [(0, 0), (1, 0), (0, 1), (1, 1)]:
        S = np.concatenate(
            [s for s, c in zip((S_par, S_mer), chi, strict=True) if c]
            or [np.zeros((0, 2), np.int64)]
        )
        fem, sigma = bundle_eigs(F, L, S, k)
        assert [holonomy(F, sigma, par), holonomy(F, sigma, mer)] == list(chi)
        ref = torus_of_revolution_eigenvalues(R, r, chi, k, n_elements=64, order=3)
        assert np.allclose(fem, ref, rtol=0.02, atol=1e-6), (chi, fem, ref)
