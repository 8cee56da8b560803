"""Perturbations: remeshing keeps the topology and changes the connectivity; rigid motions,
scaling, noise and bending do what they say, deterministically per seed; soups and seam splits
keep every triangle in place and only cut the connectivity."""

from __future__ import annotations

import igl
import numpy as np

from descriptors.surfaces.genus_surface import genus_surface
from descriptors.surfaces.manifold import check_closed_manifold
from descriptors.surfaces.perturbations import (
    add_noise,
    bend,
    remesh,
    rigid_motion,
    scale,
    seam_split,
    soup,
)
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution


def _same_connectivity(F1, F2):
    return F1.shape == F2.shape and np.array_equal(
        np.unique(np.sort(F1, axis=1), axis=0), np.unique(np.sort(F2, axis=1), axis=0)
    )


def test_remesh_changes_connectivity_keeps_topology():
    V, F = genus_surface(2, 14)
    V1, F1 = remesh(V, F, seed=1)
    V2, F2 = remesh(V, F, seed=1)
    V3, F3 = remesh(V, F, seed=2)
    assert np.array_equal(F1, F2) and np.array_equal(V1, V2)
    check_closed_manifold(F1, -2)
    check_closed_manifold(F3, -2)
    assert not _same_connectivity(F1, F3)
    assert abs(len(F1) - len(F)) <= 0.05 * len(F)
    # Connectivity really differs from the input: most faces are new vertex triples.
    tree = {tuple(np.round(p, 9)) for p in V}
    kept = sum(tuple(np.round(p, 9)) in tree for p in V1)
    assert kept < 0.9 * len(V1)
    # Geometry preserved: area within 2 %.
    area = igl.doublearea(V, F).sum()
    assert abs(igl.doublearea(V1, F1).sum() - area) < 0.02 * area


def test_remesh_sphere_projection():
    V, F = sphere(2)
    V1, F1 = remesh(V, F, seed=3, project=lambda P: P / np.linalg.norm(P, axis=1)[:, None])
    check_closed_manifold(F1, 2)
    assert np.allclose(np.linalg.norm(V1, axis=1), 1)
    assert not _same_connectivity(F, F1)


def test_rigid_motion_scale_noise_bend():
    V, F = genus_surface(1, 14)
    W = rigid_motion(V, seed=4)
    assert np.allclose(W, rigid_motion(V, seed=4))
    assert not np.allclose(W, rigid_motion(V, seed=5))
    dV = np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1)
    dW = np.linalg.norm(W[F[:, 0]] - W[F[:, 1]], axis=1)
    assert np.allclose(dV, dW)
    assert not np.allclose(W.mean(axis=0), V.mean(axis=0))
    assert np.allclose(scale(V, 2.5), 2.5 * V)
    N1 = add_noise(V, F, 0.1, seed=1)
    assert np.array_equal(N1, add_noise(V, F, 0.1, seed=1))
    h = igl.edge_lengths(V, F).mean()
    disp = np.linalg.norm(N1 - V, axis=1)
    assert 0.05 * h < disp.mean() < 0.15 * h
    normals = igl.per_vertex_normals(V, F)
    assert np.allclose(np.abs(np.einsum("ij,ij->i", N1 - V, normals)), disp)


def test_bend_is_near_isometric():
    V, F = genus_surface(3, 14)
    B = bend(V, 0.3)
    assert np.array_equal(bend(V, 0.0), V)
    # Far from rigid, yet edge lengths change by at most ~amount * thickness.
    assert np.abs(B - V).max() > 0.3
    l0, l1 = igl.edge_lengths(V, F), igl.edge_lengths(B, F)
    assert np.abs(l1 / l0 - 1).max() < 0.3 * 0.4
    a0, a1 = igl.doublearea(V, F).sum(), igl.doublearea(B, F).sum()
    assert abs(a1 - a0) < 0.01 * a0


def test_soup_gives_every_face_its_own_vertices():
    V, F = torus_of_revolution(1.0, 0.4, 16, 8)
    S, G = soup(V, F)
    assert S.shape == (3 * len(F), 3) and G.shape == F.shape and G.dtype == np.int64
    np.testing.assert_array_equal(S[G], V[F])  # the same triangles, in the same order
    assert len(np.unique(G)) == G.size  # no two faces share a vertex


def test_seam_split_duplicates_the_vertices_on_the_median_plane():
    V, F = torus_of_revolution(1.0, 0.4, 16, 8)
    S, G = seam_split(V, F)
    np.testing.assert_array_equal(S[: len(V)], V)  # the original vertices keep their numbers
    np.testing.assert_array_equal(S[G], V[F])
    beyond = V[F, 0].mean(axis=1) > np.median(V[:, 0])
    np.testing.assert_array_equal(G[~beyond], F[~beyond])
    shared = np.intersect1d(F[beyond], F[~beyond])
    assert len(S) - len(V) == len(shared) > 0  # one copy per vertex used on both sides
    assert not np.intersect1d(G[beyond], G[~beyond]).size  # the two sides are cut apart
