"""The robustness benchmark's transformations: valid meshes of the right kind."""

from __future__ import annotations

import logging

import igl
import numpy as np
import pytest

from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.mesh.readers import read_mesh
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments import surgery
from experiments import transforms as T
from tests.conftest import shared_mesh


@pytest.fixture(scope="module")
def torus():
    return torus_of_revolution(1.0, 0.4, 40, 16)


@pytest.fixture(scope="module")
def ball():
    return sphere(target_vertices=600)


@pytest.fixture(scope="module")
def eight_hole():
    # genus 2 with one boundary loop (765 vertices)
    return read_mesh(shared_mesh("eight-hole.off"))


def info(V, F):
    logging.getLogger("descriptors.mesh.validate").setLevel(logging.ERROR)
    return prepare(V, F).info


@pytest.mark.parametrize("name", T.TRANSFORMS)
@pytest.mark.parametrize("strength", [1, 5])
def test_every_transformation_gives_a_valid_mesh(name, strength, torus, eight_hole):
    for V, F in (torus, eight_hole):
        W, G = T.apply(name, V, F, strength, np.random.default_rng(7))
        assert W.dtype == np.float64 and G.dtype == np.int64 and W.shape[1] == 3
        assert np.isfinite(W).all()
        assert np.array_equal(np.unique(G), np.arange(len(W)))  # no unreferenced vertex
        i = info(W, G)  # validation and tree-cotree accept it
        assert i.components == 1 and i.orientable


def test_transformations_are_reproducible_under_the_generator(torus):
    V, F = torus
    for name in T.TRANSFORMS:
        a = T.apply(name, V, F, 3, np.random.default_rng(11))
        b = T.apply(name, V, F, 3, np.random.default_rng(11))
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]), name


def test_bad_strength_and_name_are_refused(torus):
    V, F = torus
    with pytest.raises(ValueError, match="strength"):
        T.noise(V, F, 0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="unknown transformation"):
        T.apply("melt", V, F, 1, np.random.default_rng(0))


def test_geometry_transformations_keep_the_connectivity_and_beta(torus):
    V, F = torus
    for name in ("isometry", "noise", "shot_noise", "scale", "local_scale"):
        W, G = T.apply(name, V, F, 4, np.random.default_rng(1))
        assert np.array_equal(G, F) and not np.allclose(W, V), name
        assert info(W, G).beta == 2


def test_remeshing_changes_the_vertex_count_with_the_strength(torus):
    V, F = torus
    counts = [len(T.remesh(V, F, s, np.random.default_rng(s))[1]) for s in T.STRENGTHS]
    assert abs(counts[0] - len(F)) <= 0.02 * len(F)  # strength 1: same size, new connectivity
    assert all(a > b for a, b in zip(counts, counts[1:], strict=False))
    assert counts[-1] == pytest.approx(T.REMESH_FRACTIONS[-1] * len(F), rel=0.05)
    W, G = T.remesh(V, F, 1, np.random.default_rng(0))
    assert len(W) != len(V) or not np.allclose(W, V)


def test_bending_is_near_isometric_and_grows_with_the_strength(torus):
    V, F = torus
    L0 = igl.edge_lengths(V, F)
    moves, stretch = [], []
    for s in (1, 3, 5):
        W, G = T.isometry(V, F, s, np.random.default_rng(2))
        moves.append(np.linalg.norm(W - V, axis=1).max())
        stretch.append(np.median(np.abs(igl.edge_lengths(W, G) / L0 - 1)))
    assert moves[0] < moves[1] < moves[2]
    assert moves[2] > 0.3 * np.ptp(V[:, 0])  # a large motion...
    assert max(stretch) < 0.05  # ...with edges kept to a few percent


def test_gaussian_noise_has_the_stated_standard_deviation(ball):
    V, F = ball
    h = T.mean_edge_length(V, F)
    W, _ = T.noise(V, F, 3, np.random.default_rng(5))
    N = igl.per_vertex_normals(V, F)
    d = np.einsum("ij,ij->i", W - V, N)
    assert np.abs(d).max() > 0
    assert np.allclose(W - V, d[:, None] * N, atol=1e-12)  # along the normals
    assert d.std() == pytest.approx(T.NOISE_SIGMA * 3 * h, rel=0.1)
    assert abs(d.mean()) < 0.2 * d.std()


def test_shot_noise_moves_the_stated_fraction_by_the_amplitude(ball):
    V, F = ball
    W, _ = T.shot_noise(V, F, 5, np.random.default_rng(3))
    moved = np.linalg.norm(W - V, axis=1)
    n = int((moved > 0).sum())
    assert n == max(1, round(T.SHOT_FRACTION * 5 * len(V)))
    h = T.mean_edge_length(V, F)
    assert np.allclose(moved[moved > 0], T.SHOT_AMPLITUDE * h)


def test_global_scaling_leaves_the_area_normalized_trivial_spectrum(torus):
    V, F = torus
    ref = prepare(V, F)
    lam0 = solve_bundles(ref, 12, "trivial").bundles[0].eigenvalues * ref.info.area
    for s in T.STRENGTHS:
        W, G = T.scale(V, F, s, np.random.default_rng(0))
        p = prepare(W, G)
        assert p.info.area == pytest.approx(ref.info.area * T.SCALE_FACTORS[s - 1] ** 2)
        lam = solve_bundles(p, 12, "trivial").bundles[0].eigenvalues * p.info.area
        assert np.max(np.abs(lam[1:] - lam0[1:]) / lam0[1:]) < 1e-10


def test_local_scaling_moves_only_a_neighbourhood(torus):
    V, F = torus
    W, _ = T.local_scale(V, F, 5, np.random.default_rng(4))
    moved = np.linalg.norm(W - V, axis=1) > 1e-12
    assert 0 < moved.mean() < 0.6


def test_holes_add_boundary_loops_and_change_beta(torus, eight_hole):
    for V, F in (torus, eight_hole):
        before = info(V, F)
        for s in (1, 3):
            W, G = T.holes(V, F, s, np.random.default_rng(s))
            after = info(W, G)
            assert after.boundary_loops == before.boundary_loops + s
            assert after.genus == before.genus
            # beta = 2g + b - 1 with boundary
            assert after.beta == 2 * after.genus + after.boundary_loops - 1
            assert len(G) < len(F)


def test_topology_closes_a_handle_or_opens_a_tunnel(torus, ball, eight_hole):
    for V, F in (torus, eight_hole):
        before = info(V, F)
        for s in (1, 5):
            after = info(*T.topology(V, F, s, np.random.default_rng(s)))
            assert after.genus == before.genus - 1
            assert after.boundary_loops == before.boundary_loops
            assert after.beta == before.beta - 2
    V, F = ball
    for s in (1, 5):
        after = info(*T.topology(V, F, s, np.random.default_rng(s)))
        assert (after.genus, after.beta, after.boundary_loops) == (1, 2, 0)


def test_close_handle_refuses_a_sphere(ball):
    with pytest.raises(T.TransformError, match="genus"):
        surgery.close_handle(*ball, 1, np.random.default_rng(0))


def test_simple_cycle_removes_the_tail_of_a_lasso():
    # root 0, tail 0-1-2, cycle 2-3-4-5, back along the tail
    walk = np.array([0, 1, 2, 3, 4, 5, 2, 1])
    assert sorted(surgery._simple_cycle(walk).tolist()) == [2, 3, 4, 5]
    assert surgery._simple_cycle(np.array([0, 1, 0])) is None
