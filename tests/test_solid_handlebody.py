"""The genus-2 handlebody (``eight.off`` filled by fTetWild, kept in
``data/solids/eight-handlebody.msh``: fTetWild's fill differs from run to run, and the orders
below from fill to fill, 1.41 to 1.69 over four fills): β = 2 and four bundles, each
nontrivial bundle's spectrum checked against the double cover along its transition set (a mesh
of its own, built by :mod:`descriptors.topology.solid_double_cover` without the bundle
machinery, solved as a scalar problem: by LaPy for P1), and the P1 and P2 spectra under uniform
refinement of the fTetWild mesh (nested meshes of one polyhedron, so no geometric error)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from descriptors.bundles.solid_problem import prepare_solid
from descriptors.bundles.solid_solve import solve_solid_bundle, solve_solid_bundles
from descriptors.mesh.solid_readers import read_solid
from descriptors.topology.solid_double_cover import solid_double_cover

SOLIDS = Path(__file__).resolve().parents[1] / "data" / "solids"

K = 8
NONTRIVIAL = ("10", "01", "11")

# the cell's ten nodes: corners 0-3, then the midpoints of edges 01 02 03 12 13 23 (4-9)
_CORNER_CELLS = [[0, 4, 5, 6], [4, 1, 7, 8], [5, 7, 2, 9], [6, 8, 9, 3]]
# a diagonal of the inner octahedron and the cycle of the other four midpoints around it
_OCTAHEDRON = (((5, 8), (4, 7, 9, 6)), ((4, 9), (5, 7, 8, 6)), ((6, 7), (4, 5, 9, 8)))


def red_refine(V: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split every cell into eight (Bey's red refinement): four at the corners and the inner
    octahedron cut along its shortest diagonal. The refined mesh fills the same polyhedron."""
    n = len(V)
    pairs = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])
    edges, inverse = np.unique(np.sort(T[:, pairs], axis=2).reshape(-1, 2), axis=0,
                               return_inverse=True)  # fmt: skip
    Vr = np.vstack([V, 0.5 * (V[edges[:, 0]] + V[edges[:, 1]])])
    N = np.hstack([T, n + inverse.reshape(-1, 6)])
    length = np.column_stack(
        [np.linalg.norm(Vr[N[:, a]] - Vr[N[:, b]], axis=1) for (a, b), _ in _OCTAHEDRON]
    )
    pick = np.argmin(length, axis=1)
    cells = [N[:, c] for c in _CORNER_CELLS]
    for j, ((a, b), ring) in enumerate(_OCTAHEDRON):
        sel = N[pick == j]
        cells += [sel[:, [a, b, ring[i], ring[(i + 1) % 4]]] for i in range(4)]
    return Vr, np.concatenate(cells).astype(np.int64)


@pytest.fixture(scope="module")
def handlebody() -> tuple[np.ndarray, np.ndarray]:
    """``eight.off`` filled with tetrahedra (1 313 vertices, 3 189 cells)."""
    return read_solid(SOLIDS / "eight-handlebody.msh")


def _lapy(V, T, k):
    from lapy import Solver, TetMesh

    evals, _ = Solver(TetMesh(np.asarray(V, float), np.asarray(T, np.int64)), lump=False).eigs(k=k)
    return np.sort(evals)


def test_four_bundles(handlebody):
    problem = prepare_solid(*handlebody)
    assert problem.beta == 2 and problem.info.boundary_genus == (2,)
    spectra = solve_solid_bundles(problem, K, "all", workers=1)
    assert [b.chi for b in spectra.bundles] == ["00", *NONTRIVIAL]
    assert abs(spectra.bundle("00").eigenvalues[0]) < 1e-8
    assert min(spectra.bundle(c).eigenvalues[0] for c in NONTRIVIAL) > 0.5


@pytest.mark.parametrize("order", [1, 2])
def test_double_covers(handlebody, order):
    """The cover along bundle χ is a genus-3 handlebody (Euler characteristic −2, twice the
    base's), connected, and its trivial spectrum is the base's trivial one ∪ that of χ."""
    problem = prepare_solid(*handlebody, order=order)
    spectra = solve_solid_bundles(problem, K, "all", workers=1)
    trivial = spectra.bundle("00").eigenvalues
    triangles = problem.discretization.topo.triangles
    for chi in NONTRIVIAL:
        Vc, Tc, parts = solid_double_cover(
            problem.V, problem.T, triangles[problem.transition_set(chi)]
        )
        assert parts == 1
        cover = prepare_solid(Vc, Tc, order=order)
        assert cover.beta == 3 and cover.info.boundary_genus == (3,)
        assert cover.info.euler_characteristic == -2
        union = np.sort(np.concatenate([trivial, spectra.bundle(chi).eigenvalues]))[:K]
        if order == 1:
            ref = _lapy(Vc, Tc, K)
        else:
            ref = solve_solid_bundle(cover, "000", K).eigenvalues
        np.testing.assert_allclose(union[1:], ref[1:], rtol=1e-10)
        assert abs(union[0]) < 1e-8 and abs(ref[0]) < 1e-8


def test_dirichlet_double_cover(handlebody):
    """On the once refined mesh: a coarse fill of the thin handlebody has few interior
    vertices (7 in one fill), so few Dirichlet eigenvalues."""
    problem = prepare_solid(*red_refine(*handlebody), bc="dirichlet")
    triangles = problem.discretization.topo.triangles
    a = solve_solid_bundle(problem, "00", K).eigenvalues
    b = solve_solid_bundle(problem, "11", K).eigenvalues
    Vc, Tc, _ = solid_double_cover(problem.V, problem.T, triangles[problem.transition_set("11")])
    ref = solve_solid_bundle(prepare_solid(Vc, Tc, bc="dirichlet"), "000", K).eigenvalues
    np.testing.assert_allclose(np.sort(np.concatenate([a, b]))[:K], ref, rtol=1e-10)


def test_trivial_cut_gives_two_copies(handlebody):
    problem = prepare_solid(*handlebody)
    Vc, Tc, parts = solid_double_cover(problem.V, problem.T, np.zeros((0, 3), np.int64))
    assert parts == 2 and len(Vc) == 2 * len(problem.V)


def test_a_cut_that_is_no_cocycle_is_refused(handlebody):
    problem = prepare_solid(*handlebody)
    topo = problem.discretization.topo
    with pytest.raises(ValueError, match="no cocycle"):
        solid_double_cover(problem.V, problem.T, topo.triangles[topo.interior][:1])
    with pytest.raises(ValueError, match="not an interior face"):
        solid_double_cover(problem.V, problem.T, topo.triangles[topo.boundary][:1])


@pytest.mark.slow
def test_orders_under_refinement(handlebody):
    """P1 on three nested meshes and P2 on two, every bundle, against the P2 spectrum of the
    finest P2 mesh (25 512 cells).

    Measured: P1 errors 0.093, 0.038, 0.012 (largest relative, 23 eigenvalues), order 1.28
    then 1.65 against that reference, rising towards 2; Richardson's three-mesh estimate, free
    of any reference, lags at 1.23 (median) because the coarse fTetWild mesh is far from the
    asymptotic range. P2 on the coarsest mesh is within 3.8e-3, closer than P1 on the finest.
    A P2 order needs a third P2 mesh (about 280 000 nodes), beyond a test."""
    meshes = [handlebody]
    for _ in range(2):
        meshes.append(red_refine(*meshes[-1]))
    lam = {}
    for order, levels in ((1, (0, 1, 2)), (2, (0, 1))):
        for level in levels:
            problem = prepare_solid(*meshes[level], order=order)
            assert problem.beta == 2
            spectra = solve_solid_bundles(problem, 6, "all", workers=1, keep_eigenvectors=False)
            lam[order, level] = np.concatenate(
                [b.eigenvalues[b.trivial :] for b in spectra.bundles]
            )
    ref = lam[2, 1]
    err = {key: np.max(np.abs(v - ref) / ref) for key, v in lam.items() if key != (2, 1)}
    p1 = [err[1, level] for level in (0, 1, 2)]
    assert p1[0] > p1[1] > p1[2]
    rate = np.log2(p1[1] / p1[2])
    assert 1.5 < rate < 2.1, (p1, rate)
    # Richardson: the ratio of successive differences, free of any reference
    d01, d12 = np.abs(lam[1, 0] - lam[1, 1]), np.abs(lam[1, 1] - lam[1, 2])
    assert 0.9 < np.log2(np.median(d01 / d12)) < 1.6
    assert err[2, 0] < p1[2]
    assert np.max(np.abs(lam[2, 0] - ref) / ref) < 5e-3
