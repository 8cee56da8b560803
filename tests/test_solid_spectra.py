"""Spectra of the real line bundles of solids, each against a value not computed with the code
under test: the flat 3-torus in closed form (all eight bundles, P1 and P2 orders), LaPy's
tetrahedral solver for the trivial bundle, and the double cover of a solid torus (a mesh of its
own, solved by LaPy) for the twisted bundle."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.solid_problem import prepare_solid
from descriptors.bundles.solid_solve import solve_solid_bundle, solve_solid_bundles
from descriptors.surfaces.solids import flat_three_torus, solid_torus, three_torus_eigenvalues

LENGTHS = (1.0, 1.25, 1.6)
K = 12


def _axis_holonomy(problem, chi: str) -> tuple[int, int, int]:
    """Holonomy bits of bundle χ along the three axes, from the generators' windings.

    Generator ``i`` winds ``w_i`` times around the axes (its displacement in the box, over the
    side lengths); the bundle's bit along the loop is ``χ_i``, so its bits along the axes
    solve ``W h = χ`` mod 2.
    """
    V = problem.V
    W = []
    for g in problem.generators.generators:
        v = g.vertices
        d = V[np.roll(v, -1)] - V[v]
        box = np.array(LENGTHS)
        d -= box * np.round(d / box)  # the unwrapped step along each edge
        W.append(np.round(d.sum(axis=0) / box).astype(int) % 2)
    W = np.array(W)
    chi_v = np.array([int(c) for c in chi])
    for h in np.ndindex(2, 2, 2):
        if np.array_equal(W @ np.array(h) % 2, chi_v):
            return tuple(int(x) for x in h)
    raise AssertionError(f"no axis holonomy for {chi} with windings {W.tolist()}")


def _relative_errors(problem, order_k=K):
    spectra = solve_solid_bundles(problem, order_k, "all", workers=1)
    out = {}
    for b in spectra.bundles:
        h = _axis_holonomy(problem, b.chi)
        exact = three_torus_eigenvalues(LENGTHS, h, order_k)
        lam = b.eigenvalues
        nz = exact > 0
        err = np.max(np.abs(lam[nz] - exact[nz]) / exact[nz])
        if not nz.all():
            assert np.all(np.abs(lam[~nz]) < 1e-8)
        out[b.chi] = err
    return out


def test_three_torus_all_eight_bundles_p2():
    V, T, L = flat_three_torus(LENGTHS, (6, 6, 8))
    problem = prepare_solid(V, T, order=2, lengths=L)
    assert problem.beta == 3
    errors = _relative_errors(problem)
    assert len(errors) == 8
    assert max(errors.values()) < 1.5e-2, errors


@pytest.mark.parametrize("order, sizes, expected", [(1, (4, 8), 2.0), (2, (4, 8), 4.0)])
def test_three_torus_convergence_orders(order, sizes, expected):
    errs = []
    for n in sizes:
        V, T, L = flat_three_torus(LENGTHS, (n, n, n))
        problem = prepare_solid(V, T, order=order, lengths=L)
        e = _relative_errors(problem, 6)
        errs.append(max(e.values()))
    rate = np.log2(errs[0] / errs[1]) / np.log2(sizes[1] / sizes[0])
    assert rate > expected - 0.3, (errs, rate)


def _lapy_eigenvalues(V, T, k):
    from lapy import Solver, TetMesh

    tet = TetMesh(np.asarray(V, float), np.asarray(T, np.int64))
    evals, _ = Solver(tet, lump=False).eigs(k=k)
    return np.sort(evals)


def test_trivial_bundle_equals_lapy():
    V, T = solid_torus(1.0, 0.4, 16, 2)
    problem = prepare_solid(V, T)
    mine = solve_solid_bundle(problem, "0", K).eigenvalues
    ref = _lapy_eigenvalues(problem.V, problem.T, K)
    np.testing.assert_allclose(mine[1:], ref[1:], rtol=1e-8)
    assert abs(mine[0]) < 1e-8 and abs(ref[0]) < 1e-8


def test_twisted_bundle_is_the_double_cover():
    V, T = solid_torus(1.0, 0.4, 10, 2)
    problem = prepare_solid(V, T)
    assert problem.beta == 1 and problem.info.boundary_genus == (1,)
    both = solve_solid_bundles(problem, K, "all", workers=1)
    union = np.sort(np.concatenate([b.eigenvalues for b in both.bundles]))[:K]
    Vc, Tc = solid_torus(1.0, 0.4, 10, 2, cover=2)
    cover = _lapy_eigenvalues(Vc, Tc, K)
    np.testing.assert_allclose(union[1:], cover[1:], rtol=1e-8)
    assert both.bundle("1").eigenvalues[0] > 1e-3  # the twisted bundle has no constant section


def test_dirichlet_twisted_bundle_is_the_double_cover():
    V, T = solid_torus(1.0, 0.4, 10, 2)
    problem = prepare_solid(V, T, bc="dirichlet")
    both = solve_solid_bundles(problem, 8, "all", workers=1)
    union = np.sort(np.concatenate([b.eigenvalues for b in both.bundles]))[:8]
    Vc, Tc = solid_torus(1.0, 0.4, 10, 2, cover=2)
    cover = prepare_solid(Vc, Tc, bc="dirichlet")
    assert cover.beta == 1
    ref = solve_solid_bundle(cover, "0", 8).eigenvalues  # the trivial bundle of the cover
    np.testing.assert_allclose(union, ref, rtol=1e-8)
