"""Validation of the bundle spectra against analytic, 1-D and peer references.

Bundles are identified by their holonomy along known reference loops, so the tests do not
depend on which generators the tree–cotree picked.
"""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.bundles.solve import bundle_spectra, solve_bundles
from descriptors.discretization.transition_signs import holonomy, vertex_signs
from descriptors.linalg.eigen import eigensolve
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
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.sturm_liouville import torus_of_revolution_eigenvalues
from descriptors.surfaces.torus_of_revolution import torus_loops, torus_of_revolution
from descriptors.topology.classes import format_chi, homology_class, transition_set
from tests.conftest import shared_mesh


def labels(spectra, loops):
    """Holonomy bits of every computed bundle along the reference loops."""
    p = spectra.problem
    out = {}
    for b in spectra.bundles:
        sig = vertex_signs(p.F, p.discretization.topo, b.transition)
        bits = tuple(int(holonomy(p.F, p.discretization.topo, sig, lp) < 0) for lp in loops)
        out[bits] = b
    assert len(out) == len(spectra.bundles), "two bundles with the same holonomy"
    return out


def max_rel_error(lam, ref):
    return float(np.max(np.abs(lam - ref) / np.maximum(np.abs(ref), 1.0)))


A_T, B_T = 1.0, 1.3


def flat_torus_errors(n, order, k=20):
    nx, ny = n, int(round(n * B_T))
    V, F, L = flat_torus(A_T, B_T, nx, ny)
    s = bundle_spectra(V, F, k=k, order=order, lengths=L)
    lab = labels(s, seam_loops("torus", nx, ny))
    return {
        chi: max_rel_error(b.eigenvalues, flat_torus_eigenvalues(A_T, B_T, chi, k))
        for chi, b in lab.items()
    }, 1.0 / n


@pytest.mark.parametrize(
    "order, levels, expected",
    [
        (1, (8, 16, 32), 2.0),
        (2, (6, 12, 24), 4.0),
        (3, (4, 8, 16), 6.0),
    ],
)
def test_flat_torus_all_bundles_converge_at_the_right_order(order, levels, expected):
    errs, hs = zip(*(flat_torus_errors(n, order) for n in levels), strict=True)
    for chi in errs[0]:
        e = np.array([x[chi] for x in errs])
        rate = np.polyfit(np.log(hs), np.log(e), 1)[0]
        # measured: P1 2.0, P2 3.8-3.9, P3 5.7-5.8 (pre-asymptotic at the coarsest level)
        assert abs(rate - expected) < 0.35, (chi, e, rate)
    assert max(errs[-1].values()) < {1: 5e-2, 2: 6e-4, 3: 2e-5}[order]


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_flat_cylinder(bc):
    a, h, nx, ny = 1.0, 0.5, 40, 20
    V, F, L = flat_cylinder(a, h, nx, ny)
    p = prepare(V, F, order=2, lengths=L, bc=bc)
    assert p.beta == 1 and p.generators.generators[0].kind == "path"
    s = solve_bundles(p, k=15)
    lab = labels(s, seam_loops("cylinder", nx, ny))
    for (chi,), b in lab.items():
        ref = flat_cylinder_eigenvalues(a, h, chi, 15, bc)
        assert max_rel_error(b.eigenvalues, ref) < 3e-4
    assert lab[(0,)].trivial is True and lab[(1,)].trivial is False


def test_flat_cylinder_mixed_boundary_conditions():
    a, h, nx, ny = 1.0, 0.5, 40, 20
    V, F, L = flat_cylinder(a, h, nx, ny)
    # loop 0 contains vertex 0, the row y = 0
    s = bundle_spectra(V, F, k=12, order=2, lengths=L, bc="dirichlet,neumann")
    for (chi,), b in labels(s, seam_loops("cylinder", nx, ny)).items():
        ref = flat_cylinder_eigenvalues(a, h, chi, 12, ("dirichlet", "neumann"))
        assert max_rel_error(b.eigenvalues, ref) < 3e-4


def test_flat_klein_bottle_all_bundles():
    a, b_, nx, ny = 1.0, 1.0, 32, 32
    V, F, L = flat_klein_bottle(a, b_, nx, ny)
    s = bundle_spectra(V, F, k=20, order=2, lengths=L)
    lab = labels(s, seam_loops("klein", nx, ny))
    assert len(lab) == 4
    for chi, b in lab.items():
        assert max_rel_error(b.eigenvalues, flat_klein_bottle_eigenvalues(a, b_, chi, 20)) < 3e-4


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_flat_moebius_strip_all_bundles(bc):
    a, h, nx, ny = 2.0, 1.0, 48, 24
    V, F, L = flat_moebius_strip(a, h, nx, ny)
    s = bundle_spectra(V, F, k=15, order=2, lengths=L, bc=bc)
    for (chi,), b in labels(s, seam_loops("moebius", nx, ny)).items():
        ref = flat_moebius_eigenvalues(a, h, chi, 15, bc)
        assert max_rel_error(b.eigenvalues, ref) < 3e-4


def torus_errors(nu, nv, order, R=1.0, r=0.4, k=20):
    V, F = torus_of_revolution(R, r, nu, nv)
    lab = labels(bundle_spectra(V, F, k=k, order=order), torus_loops(nu, nv))
    return {
        chi: max_rel_error(
            b.eigenvalues, torus_of_revolution_eigenvalues(R, r, chi, k, n_elements=400, order=3)
        )
        for chi, b in lab.items()
    }


def test_torus_of_revolution_against_sturm_liouville():
    coarse, fine = torus_errors(60, 24, 2), torus_errors(120, 48, 2)
    assert len(fine) == 4
    for chi in fine:
        # the polyhedral torus differs from the smooth one at O(h²): measured 2.1e-3 on the
        # fine mesh, and halving h divides the error by ≈ 4
        assert fine[chi] < 4e-3, chi
        assert coarse[chi] / fine[chi] > 3.0, (chi, coarse[chi], fine[chi])


def test_zero_eigenvalue_iff_trivial():
    V, F = torus_of_revolution(1.0, 0.4, 40, 16)
    s = bundle_spectra(V, F, k=5)
    for b in s.bundles:
        if b.trivial:
            assert abs(b.eigenvalues[0]) < 1e-9 and b.eigenvalues[1] > 0.1
        else:
            assert b.eigenvalues[0] > 0.05


def test_invariance_under_generators_roots_and_gauge():
    V, F = torus_of_revolution(1.0, 0.4, 40, 16)
    ref = prepare(V, F, generators="shortest")
    base = {b.chi: b.eigenvalues for b in solve_bundles(ref, k=12).bundles}
    for kw in ({"generators": "bfs"}, {"root": 123}, {"generators": "bfs", "root": 321}):
        p = prepare(V, F, **kw)
        for b in solve_bundles(p, k=12).bundles:
            chi_ref = format_chi(homology_class(ref.generators, b.transition))
            assert np.allclose(b.eigenvalues, base[chi_ref], rtol=1e-8, atol=1e-10), kw
    # adding the boundary of a random face set to the transition set changes nothing
    rng = np.random.default_rng(1)
    topo = ref.discretization.topo
    chosen = rng.random(len(F)) < 0.3
    ef = topo.edge_faces
    cut = topo.interior & (chosen[ef[:, 0]] != chosen[np.maximum(ef[:, 1], 0)])
    for chi in ("10", "01", "11"):
        S = solve_bundles(ref, k=1, bundles=[chi]).bundles[0].transition ^ cut
        A, B = ref.discretization.matrices(S)
        lam = eigensolve(A, B, 12, -0.01).eigenvalues
        assert np.allclose(lam, base[chi], rtol=1e-8)


def test_trivial_spectrum_equals_lapy_on_sphere():
    lapy = pytest.importorskip("lapy")
    V, F = sphere(4)
    ours = bundle_spectra(V, F, k=30, bundles="trivial").bundles[0].eigenvalues
    theirs, _ = lapy.Solver(lapy.TriaMesh(V, F), lump=False).eigs(k=30)
    assert np.allclose(ours, theirs, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("name", ["kitten.off", "bunny.obj"])
def test_trivial_spectrum_equals_lapy_on_real_mesh(name):
    lapy = pytest.importorskip("lapy")
    V, F = load_mesh(shared_mesh(name))
    ours = bundle_spectra(V, F, k=30, bundles="trivial").bundles[0].eigenvalues
    # LaPy's own readers round to float32: build its mesh from the float64 arrays
    theirs, _ = lapy.Solver(lapy.TriaMesh(V, F), lump=False).eigs(k=30)
    assert np.allclose(ours[1:], theirs[1:], rtol=1e-8)
    assert abs(ours[0]) < 1e-9 and abs(theirs[0]) < 1e-9


@pytest.mark.parametrize("name, beta", [("eight.off", 4), ("chipped-torus.obj", 2)])
def test_real_meshes_all_bundles_small_residuals(name, beta):
    V, F = load_mesh(shared_mesh(name))
    s = bundle_spectra(V, F, k=20)
    assert len(s.bundles) == 2**beta
    for b in s.bundles:
        assert b.residuals.max() < 1e-8
        assert (b.eigenvalues[0] < 1e-9) == b.trivial


@pytest.mark.parametrize("order", [1, 2, 3])
def test_gauge_of_a_bundle_is_the_product_of_the_generators_gauges(order):
    from descriptors.bundles.solve import _bundle_signs, generator_signs
    from descriptors.surfaces.genus_surface import genus_surface
    from descriptors.topology.classes import all_chis

    V, F = genus_surface(2, 6, seed=0)
    p = prepare(V, F, order)
    basis = generator_signs(p)
    for chi in all_chis(p.beta)[1:]:
        ref = p.discretization.node_signs(transition_set(p.generators, chi))
        assert np.array_equal(_bundle_signs(basis, chi), ref)
