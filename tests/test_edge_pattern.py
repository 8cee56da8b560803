"""The P1 matrices read off the edges equal the element-by-element assembly, gauged or not."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from descriptors.discretization import lagrange_tetrahedron, lagrange_triangle
from descriptors.discretization.assembly import discretize
from descriptors.discretization.edge_pattern import edge_pattern
from descriptors.discretization.solid_assembly import discretize_solid
from descriptors.mesh.measure import edge_lengths
from descriptors.mesh.solid_measure import cell_edge_lengths, signed_volumes
from descriptors.surfaces.solids import solid_torus
from descriptors.surfaces.torus_of_revolution import torus_of_revolution


def _reference(cells: np.ndarray, K: np.ndarray, M: np.ndarray, g: np.ndarray, n: int):
    """Σ over cells of g_p g_q times the local matrices, by COO summation."""
    w = g[:, :, None] * g[:, None, :]
    rows = np.broadcast_to(cells[:, :, None], K.shape).ravel()
    cols = np.broadcast_to(cells[:, None, :], K.shape).ravel()
    A = sp.coo_matrix(((K * w).ravel(), (rows, cols)), shape=(n, n)).tocsc()
    B = sp.coo_matrix(((M * w).ravel(), (rows, cols)), shape=(n, n)).tocsc()
    return A, B


def _cases():
    V, F = torus_of_revolution(1.0, 0.4, 12, 6)
    L = edge_lengths(V, F)
    yield "surface", F, discretize(F, L, 1), lagrange_triangle.local_matrices(L, 1)
    V, T = solid_torus(1.0, 0.4, 8, 1)
    left = signed_volumes(V, T) < 0
    T[left] = T[left][:, [0, 1, 3, 2]]
    L = cell_edge_lengths(V, T)
    yield "solid", T, discretize_solid(T, L, 1), lagrange_tetrahedron.local_matrices(L, 1)


@pytest.mark.parametrize("case", list(_cases()), ids=lambda c: c[0])
def test_p1_matrices_equal_the_element_assembly(case):
    _, cells, disc, (K, M) = case
    n = disc.n_dofs
    rng = np.random.default_rng(3)
    # a gauge the same at a node in every cell (per-vertex signs): what the representatives
    # of the nonzeros can read in any one cell holding both nodes
    for g in (np.ones(cells.shape), rng.choice([-1.0, 1.0], size=n)[cells]):
        A, B = disc.matrices(gauge=None if (g == 1).all() else g)
        Ar, Br = _reference(cells, K, M, g, n)
        for got, want in ((A, Ar), (B, Br)):
            assert abs(got - want).max() <= 1e-13 * abs(want).max()
            assert got.nnz == want.nnz


def test_edge_pattern_layout():
    edges = np.array([[0, 1], [0, 2], [1, 2], [2, 3]])
    pat = edge_pattern(edges, 4)
    C = sp.csc_matrix((np.arange(pat.nnz, dtype=float), pat.indices, pat.indptr), shape=(4, 4))
    assert C.has_sorted_indices
    assert [C[j, j] for j in range(4)] == list(pat.diagonal.astype(float))
    assert [C[a, b] for a, b in edges] == list(pat.lo_hi.astype(float))
    assert [C[b, a] for a, b in edges] == list(pat.hi_lo.astype(float))
