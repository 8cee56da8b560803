"""Edge lengths, areas, smallest angles and the edge graph (descriptors.mesh.measure)."""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import dijkstra

from descriptors.mesh.measure import (
    edge_graph,
    edge_lengths,
    face_areas_from_lengths,
    min_angles,
    sorted_rows,
)

TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def test_edge_lengths_are_opposite_their_corner():
    L = edge_lengths(TET_V, TET_F)
    # face [1, 2, 3]: every edge is a diagonal of a unit square
    assert np.allclose(L[3], np.sqrt(2))
    # face [0, 2, 1]: corner 0 (vertex 0) faces the diagonal from vertex 2 to vertex 1
    assert np.allclose(L[0], [np.sqrt(2), 1, 1])


def test_sorted_rows_is_the_row_sort():
    L = np.random.default_rng(0).random((500, 3))
    L[::7, 1] = L[::7, 0]  # ties
    assert np.array_equal(np.column_stack(sorted_rows(L)), np.sort(L, axis=1))


def test_areas_and_angles_agree_with_vectors_and_stay_accurate_on_slivers():
    rng = np.random.default_rng(1)
    V = rng.standard_normal((300, 3))
    F = np.arange(300).reshape(100, 3)
    P = V[F]
    cross = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    L = edge_lengths(V, F)
    assert np.allclose(face_areas_from_lengths(L), 0.5 * np.linalg.norm(cross, axis=1))
    cos = [
        np.einsum("ij,ij->i", P[:, (i + 1) % 3] - P[:, i], P[:, (i + 2) % 3] - P[:, i])
        / (L[:, (i + 2) % 3] * L[:, (i + 1) % 3])
        for i in range(3)
    ]
    assert np.allclose(min_angles(L), np.arccos(np.clip(cos, -1, 1)).min(axis=0))
    # a sliver of height 1e-4 over a unit base: area and smallest angle to near full accuracy
    eps = 1e-4
    sliver = edge_lengths(np.array([[0, 0, 0], [1, 0, 0], [0.5, eps, 0]]), np.array([[0, 1, 2]]))
    assert np.isclose(face_areas_from_lengths(sliver)[0], 0.5 * eps, rtol=1e-7, atol=0)
    assert np.isclose(min_angles(sliver)[0], np.arctan2(eps, 0.5), rtol=1e-7, atol=0)


def test_edge_graph_distances():
    G = edge_graph(TET_V, TET_F)
    assert G.shape == (4, 4) and G.nnz == 12
    assert np.allclose((G - G.T).toarray(), 0)
    d = dijkstra(G, indices=0)
    assert np.allclose(d, [0, 1, 1, 1])
