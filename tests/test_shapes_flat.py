"""Flat shapes (torus, cylinder, Klein bottle, Möbius strip): combinatorics, intrinsic lengths,
bundle labels, and the exact bundle spectra against a small self-contained P1 FEM."""

from __future__ import annotations

import igl
import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from descriptors.surfaces.flat_nonorientable import (
    flat_klein_bottle,
    flat_klein_bottle_eigenvalues,
    flat_moebius_eigenvalues,
    flat_moebius_strip,
)
from descriptors.surfaces.flat_orientable import (
    flat_cylinder,
    flat_cylinder_eigenvalues,
    flat_torus,
    flat_torus_eigenvalues,
)
from descriptors.surfaces.seams import seam_loops
from tests.surface_reference import bundle_eigs, gauge, holonomy, sides, transition_set

FLAT = {
    "torus": (flat_torus, 0, 0),
    "cylinder": (flat_cylinder, 0, 2),
    "klein": (flat_klein_bottle, 0, 0),
    "moebius": (flat_moebius_strip, 0, 1),
}


def _n_boundary_loops(F):
    E, counts = np.unique(np.sort(sides(F)[0].reshape(-1, 2), axis=1), axis=0, return_counts=True)
    B = E[counts == 1]
    if len(B) == 0:
        return 0
    n = F.max() + 1
    G = sp.coo_matrix((np.ones(len(B)), (B[:, 0], B[:, 1])), shape=(n, n))
    ncomp, lab = connected_components(G, directed=False)
    return len(np.unique(lab[np.unique(B)]))


@pytest.mark.parametrize("kind", list(FLAT))
@pytest.mark.parametrize("nx,ny", [(3, 4), (4, 6), (7, 10), (5, 8)])
def test_flat_combinatorics_and_lengths(kind, nx, ny):
    make, euler, nbnd = FLAT[kind]
    V, F, L = make(1.3, 0.9, nx, ny)
    assert F.dtype == np.int64 and V.dtype == np.float64 and F.shape == L.shape
    rows = ny if kind in ("torus", "klein") else ny + 1
    assert len(V) == nx * rows == F.max() + 1 and len(F) == 2 * nx * ny
    assert len(np.unique(F.ravel())) == len(V)
    # No two faces on the same vertex triple, no repeated vertex inside a face.
    assert len(np.unique(np.sort(F, axis=1), axis=0)) == len(F)
    assert np.all((F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2]))
    assert igl.is_edge_manifold(F)[0] and np.all(igl.is_vertex_manifold(F))
    ends, key = sides(F)
    _, cnt = np.unique(key, return_counts=True)
    assert cnt.max() == 2
    assert igl.euler_characteristic(F) == euler
    assert _n_boundary_loops(F) == nbnd
    # Every undirected edge gets a single length from all faces containing it.
    order = np.argsort(key.ravel())
    ks, ls = key.ravel()[order], L.ravel()[order]
    same = ks[1:] == ks[:-1]
    assert np.allclose(ls[1:][same], ls[:-1][same], rtol=0, atol=1e-12)
    assert np.all(L < np.roll(L, 1, axis=1) + np.roll(L, 2, axis=1) - 1e-9)
    # Display coordinates follow the documented index convention.
    i, j = 2, 1
    assert np.allclose(V[i * rows + j], [i * 1.3 / nx, j * 0.9 / ny, 0])


def test_flat_meshes_reject_bad_grids():
    with pytest.raises(ValueError):
        flat_torus(1, 1, 2, 5)
    with pytest.raises(ValueError):
        flat_klein_bottle(1, 1, 4, 5)
    with pytest.raises(ValueError):
        flat_moebius_strip(1, 1, 4, 7)


def test_klein_seam_lengths_unlike_display():
    # Across the flipped seam the display coordinates are wrong, the intrinsic lengths are not.
    V, F, L = flat_klein_bottle(1.0, 1.0, 4, 4)
    assert not np.allclose(igl.edge_lengths(V, F), L)
    assert np.allclose(np.sort(np.unique(np.round(L, 12))), [0.25, np.sqrt(2) / 4])


@pytest.mark.parametrize(
    "kind,chis",
    [
        ("torus", [(0, 0), (1, 0), (0, 1), (1, 1)]),
        ("cylinder", [(0,), (1,)]),
        ("klein", [(0, 0), (1, 0), (0, 1), (1, 1)]),
        ("moebius", [(0,), (1,)]),
    ],
)
def test_seam_loops_holonomy(kind, chis):
    nx, ny = 6, 8
    _, F, _ = FLAT[kind][0](1.0, 1.0, nx, ny)
    loops = seam_loops(kind, nx, ny)
    assert len(loops) == len(chis[0])
    for chi in chis:
        sigma = gauge(F, transition_set(kind, nx, ny, chi))
        assert [holonomy(F, sigma, lp) for lp in loops] == list(chi)


def test_klein_other_core_loop_holonomy():
    nx, ny = 6, 8
    _, F, _ = flat_klein_bottle(1.0, 1.0, nx, ny)
    row0 = np.arange(nx) * ny
    for chi in [(0, 0), (1, 0), (0, 1), (1, 1)]:
        sigma = gauge(F, transition_set("klein", nx, ny, chi))
        assert holonomy(F, sigma, row0) == (chi[0] + chi[1]) % 2


def test_gauge_rejects_non_cocycle():
    _, F, _ = flat_torus(1.0, 1.0, 5, 5)
    with pytest.raises(AssertionError):
        gauge(F, np.array([[0, 1]]))


# ------------------------------------------------------------------------------------------
# Analytic spectra against the P1 FEM
# ------------------------------------------------------------------------------------------

K_EIG = 12
RTOL = 0.02


def _check(fem, exact, wrong_list):
    assert np.allclose(fem, exact, rtol=RTOL, atol=1e-6), (fem, exact)
    # P1 on a flat mesh converges from above.
    assert np.all(fem >= exact - 1e-6)
    for wrong in wrong_list:
        if not np.allclose(wrong, exact, rtol=1e-9):
            assert not np.allclose(fem, wrong, rtol=RTOL, atol=1e-6)


@pytest.mark.parametrize(
    "kind, make, exact_spectrum, size",
    [
        ("torus", flat_torus, flat_torus_eigenvalues, (1.0, 0.7, 60, 42)),
        ("klein", flat_klein_bottle, flat_klein_bottle_eigenvalues, (1.0, 0.8, 60, 48)),
    ],
)
def test_flat_closed_spectra(kind, make, exact_spectrum, size):
    a, b, nx, ny = size
    _, F, L = make(a, b, nx, ny)
    chis = [(0, 0), (1, 0), (0, 1), (1, 1)]
    exact = {c: exact_spectrum(a, b, c, K_EIG) for c in chis}
    for c in chis:
        fem, _ = bundle_eigs(F, L, transition_set(kind, nx, ny, c), K_EIG)
        _check(fem, exact[c], [exact[d] for d in chis if d != c])


def test_flat_klein_is_not_the_torus():
    # Against the naive (wrong) guess "torus spectrum with the same labels".
    a, b = 1.0, 0.8
    klein = flat_klein_bottle_eigenvalues(a, b, (1, 0), K_EIG)
    assert not np.allclose(klein, flat_torus_eigenvalues(a, b, (1, 0), K_EIG))


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
@pytest.mark.parametrize(
    "kind, make, exact_spectrum, size",
    [
        ("cylinder", flat_cylinder, flat_cylinder_eigenvalues, (1.0, 0.6, 60, 36)),
        ("moebius", flat_moebius_strip, flat_moebius_eigenvalues, (1.5, 0.6, 75, 30)),
    ],
)
def test_flat_bounded_spectra(kind, make, exact_spectrum, size, bc):
    a, h, nx, ny = size
    _, F, L = make(a, h, nx, ny)
    exact = {c: exact_spectrum(a, h, c, K_EIG, bc) for c in (0, 1)}
    for c in (0, 1):
        fem, _ = bundle_eigs(
            F, L, transition_set(kind, nx, ny, (c,)), K_EIG, dirichlet=bc == "dirichlet"
        )
        _check(fem, exact[c], [exact[1 - c]])


def test_double_cover_identities():
    # The bundles of the Klein bottle with chi[1] fixed together give the torus 2a x b spectrum,
    # the Möbius bundles together give the cylinder of circumference 2a.
    a, b, k = 1.0, 0.8, 40
    for c1 in (0, 1):
        merged = np.sort(
            np.concatenate([flat_klein_bottle_eigenvalues(a, b, (c0, c1), k) for c0 in (0, 1)])
        )[:k]
        assert np.allclose(merged, flat_torus_eigenvalues(2 * a, b, (0, c1), k))
    for bc in ("neumann", "dirichlet"):
        merged = np.sort(
            np.concatenate([flat_moebius_eigenvalues(a, 0.6, c, k, bc) for c in (0, 1)])
        )[:k]
        assert np.allclose(merged, flat_cylinder_eigenvalues(2 * a, 0.6, 0, k, bc))


def test_analytic_formulas_small_cases():
    assert np.allclose(flat_torus_eigenvalues(1, 1, (0, 0), 5), [0] + [4 * np.pi**2] * 4)
    assert np.allclose(flat_torus_eigenvalues(1, 1, (1, 1), 4), [2 * np.pi**2] * 4)
    assert np.allclose(
        flat_cylinder_eigenvalues(1, 1, 0, 4, "dirichlet"), np.pi**2 * np.array([1, 4, 5, 5])
    )
    assert np.allclose(
        flat_cylinder_eigenvalues(2, 1, 1, 2, ("neumann", "dirichlet")),
        [(np.pi / 2) ** 2 + (np.pi / 2) ** 2] * 2,
    )
    # Trivial Klein bottle: constants, then x-only functions of period a.
    ev = flat_klein_bottle_eigenvalues(1.0, 0.1, (0, 0), 3)
    assert np.allclose(ev, [0, 4 * np.pi**2, 4 * np.pi**2])


@pytest.mark.parametrize(
    "kind,chi", [("klein", (1, 0)), ("klein", (0, 1)), ("moebius", (1,)), ("moebius", (0,))]
)
def test_flat_nonorientable_spectra_converge_quadratically(kind, chi):
    # A wrong formula would leave an error that does not shrink like h².
    make, ev = {
        "klein": (flat_klein_bottle, flat_klein_bottle_eigenvalues),
        "moebius": (flat_moebius_strip, flat_moebius_eigenvalues),
    }[kind]
    errs = []
    for n in (16, 32):
        _, F, L = make(1.0, 0.8, n, n)
        fem, _ = bundle_eigs(F, L, transition_set(kind, n, n, chi), 8)
        exact = ev(1.0, 0.8, chi if kind == "klein" else chi[0], 8)
        errs.append(np.max(np.abs(fem - exact) / np.maximum(exact, 1.0)))
    assert 3.0 < errs[0] / errs[1] < 5.0
