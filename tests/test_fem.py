"""Local matrices and bundle assembly (descriptors.discretization: lagrange_triangle, assembly)."""

from __future__ import annotations

import igl
import numpy as np
import pytest
import scipy.sparse as sp

from descriptors.discretization.assembly import discretize
from descriptors.discretization.lagrange_triangle import local_matrices
from descriptors.discretization.transition_signs import vertex_signs
from descriptors.mesh.measure import edge_lengths
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import validate_mesh
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from descriptors.topology.classes import transition_set
from descriptors.topology.edges import edge_topology
from descriptors.topology.generators import tree_cotree
from tests.conftest import shared_mesh


def rel(A, B):
    return abs(A - B).max() / abs(B).max()


@pytest.mark.parametrize("source", ["sphere", "kitten.off"])
def test_p1_trivial_equals_libigl(source):
    if source == "sphere":
        V, F = sphere(3)
    else:
        V, F = read_mesh(shared_mesh(source))
        V, F, _ = validate_mesh(V, F)
    d = discretize(F, edge_lengths(V, F), 1)
    A, B = d.matrices()
    assert rel(A, -igl.cotmatrix(V, F)) < 1e-12
    assert rel(B, igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_FULL)) < 1e-12


@pytest.mark.parametrize("order", [1, 2, 3])
def test_local_matrices_are_consistent(order):
    V, F = torus_of_revolution(1.0, 0.4, 12, 6)
    L = edge_lengths(V, F)
    K, M = local_matrices(L, order)
    nl = {1: 3, 2: 6, 3: 10}[order]
    assert K.shape == (len(F), nl, nl)
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    assert np.allclose(M.sum(axis=(1, 2)), area, rtol=1e-13)  # partition of unity
    assert np.abs(K.sum(axis=2)).max() < 1e-12 * np.abs(K).max()  # constants in the kernel
    assert np.allclose(K, K.transpose(0, 2, 1)) and np.allclose(M, M.transpose(0, 2, 1))
    # exactness: ∫|∇u|² of the linear function u = x on a flat triangle
    P = V[F]
    x = np.zeros((len(F), nl))
    bary = {1: [], 2: [(1, 2), (2, 0), (0, 1)]}.get(order)
    if order == 1:
        x[:] = P[:, :, 0]
    elif order == 2:
        x[:, :3] = P[:, :, 0]
        x[:, 3:] = np.stack([(P[:, a, 0] + P[:, b, 0]) / 2 for a, b in bary], axis=1)
    else:
        x[:, :3] = P[:, :, 0]
        cols = []
        for k in range(3):
            p, q = (k + 1) % 3, (k + 2) % 3
            cols += [(2 * P[:, p, 0] + P[:, q, 0]) / 3, (P[:, p, 0] + 2 * P[:, q, 0]) / 3]
        x[:, 3:9] = np.stack(cols, axis=1)
        x[:, 9] = P[:, :, 0].mean(axis=1)
    energy = np.einsum("fp,fpq,fq->f", x, K, x)
    n = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    grad2 = 1 - n[:, 0] ** 2  # |tangential gradient of x|²
    assert np.allclose(energy, grad2 * area, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_signed_assembly_equals_facewise_signed_sum(order):
    """The re-signed trivial matrix equals the literal Σ_f diag(σ_f) K_f diag(σ_f) scatter."""
    V, F = torus_of_revolution(1.0, 0.4, 10, 6)
    L = edge_lengths(V, F)
    topo = edge_topology(F)
    d = discretize(F, L, order, topo)
    S = transition_set(tree_cotree(F, L, topo), "11")
    A, B = d.matrices(S)
    sig = d.node_signs(S)
    K, M = local_matrices(L, order)
    Ks = sig[:, :, None] * K * sig[:, None, :]
    Ms = sig[:, :, None] * M * sig[:, None, :]
    r = np.repeat(d.dofs, d.dofs.shape[1], axis=1).ravel()
    c = np.tile(d.dofs, (1, d.dofs.shape[1])).ravel()
    A2 = sp.coo_matrix((Ks.ravel(), (r, c)), shape=A.shape).tocsc()
    B2 = sp.coo_matrix((Ms.ravel(), (r, c)), shape=A.shape).tocsc()
    assert rel(A, A2) < 1e-14 and rel(B, B2) < 1e-14
    assert np.array_equal(sig[:, :3], vertex_signs(F, topo, S))
    # a nontrivial bundle really changes the matrix
    assert rel(A, d.matrices()[0]) > 0.1


@pytest.mark.parametrize("chi", ["10", "01", "11"])
def test_vertex_signs_near_the_transition_set_equal_the_whole_mesh(chi):
    """Joining corners only across the edges at S's vertices gives the same gauge."""
    V, F = torus_of_revolution(1.0, 0.4, 24, 10)
    L = edge_lengths(V, F)
    topo = edge_topology(F)
    S = transition_set(tree_cotree(F, L, topo), chi)
    sig = vertex_signs(F, topo, S)
    assert (sig < 0).any()
    assert np.array_equal(vertex_signs(F, topo, S, only_near_s=True), sig)
