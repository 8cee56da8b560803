"""Topology of tetrahedral meshes: validation, the boundary, β = rank H¹(M; Z2), generators and
transition sets, on solids whose topology is known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.discretization.solid_signs import (
    corner_signs_from_bits,
    solid_holonomy,
    solid_vertex_signs,
)
from descriptors.mesh.errors import MeshError
from descriptors.mesh.solid_validate import solid_info, validate_solid
from descriptors.surfaces.solids import flat_three_torus, solid_torus
from descriptors.topology.solid_generators import solid_transition_set, solid_tree_cotree
from descriptors.topology.z2_quotient import pack_bits, quotient_basis, unpack_bits

CUBE_V = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
# the six cells of the unit cube around its diagonal 0 -> 7
CUBE_T = np.array(
    [[0, 4, 6, 7], [0, 4, 5, 7], [0, 2, 6, 7], [0, 2, 3, 7], [0, 1, 5, 7], [0, 1, 3, 7]]
)


def _prepared(V, T, lengths=None):
    V, T, L, topo, vol = validate_solid(V, T, lengths)
    gens = solid_tree_cotree(T, L, topo)
    return V, T, L, topo, vol, gens


def _interior_edges_even(topo, S):
    """Every interior edge lies on an even number of the triangles of S."""
    count = np.bincount(topo.triangle_edges[S].ravel(), minlength=len(topo.edges))
    on_boundary = np.zeros(len(topo.edges), dtype=bool)
    on_boundary[topo.triangle_edges[topo.boundary].ravel()] = True
    return bool(np.all(count[~on_boundary] % 2 == 0))


def test_cube_is_a_ball():
    V, T, L, topo, vol, gens = _prepared(CUBE_V, CUBE_T)
    info = solid_info(T, L, topo, vol, gens.beta)
    assert gens.beta == 0 and info.euler_characteristic == 1
    assert info.boundary_components == 1 and info.boundary_genus == (0,)
    assert info.boundary_triangles == 12
    assert info.volume == pytest.approx(1.0) and info.boundary_area == pytest.approx(6.0)


@pytest.mark.parametrize("method", ["shortest", "bfs"])
def test_solid_torus_has_one_generator_around_the_hole(method):
    V, T = solid_torus(1.0, 0.35, 12, 2)
    V, T, L, topo, vol = validate_solid(V, T)
    gens = solid_tree_cotree(T, L, topo, method=method)
    info = solid_info(T, L, topo, vol, gens.beta)
    assert gens.beta == 1 and info.boundary_genus == (1,) and info.euler_characteristic == 0
    loop = gens.generators[0].vertices
    # it winds once around the z axis: the angles of its steps add up to ±2π
    ang = np.arctan2(V[loop, 1], V[loop, 0])
    steps = np.angle(np.exp(1j * (np.roll(ang, -1) - ang)))
    assert abs(abs(steps.sum()) - 2 * np.pi) < 1e-9
    S = solid_transition_set(gens, "1")
    assert S.any() and not S[topo.boundary].any() and _interior_edges_even(topo, S)
    sigma = solid_vertex_signs(T, topo, S)
    assert solid_holonomy(T, topo, sigma, loop) == -1
    # the packed gauge it came from gives the same holonomy
    bits = pack_bits(np.array([[True]]))[0]
    assert solid_holonomy(T, topo, corner_signs_from_bits(gens.corner_bits, bits), loop) == -1


def test_three_torus_generators_are_the_axes():
    lengths = (1.0, 1.3, 1.7)
    V, T, L = flat_three_torus(lengths, (3, 4, 5))
    V, T, L, topo, vol, gens = _prepared(V, T, L)
    info = solid_info(T, L, topo, vol, gens.beta)
    assert gens.beta == 3 and info.boundary_components == 0 and info.euler_characteristic == 0
    assert info.volume == pytest.approx(np.prod(lengths))
    for i, g in enumerate(gens.generators):
        # shortest first: the straight loops along x, y, z, of 3, 4 and 5 vertices
        assert len(g.vertices) == (3, 4, 5)[i], (i, g.vertices)
        steps = V[np.roll(g.vertices, -1)] - V[g.vertices]
        moved = np.abs(steps).max(axis=0) > 0
        assert moved.tolist() == [j == i for j in range(3)]
    for chi in ("100", "010", "001", "111"):
        S = solid_transition_set(gens, chi)
        assert _interior_edges_even(topo, S)
        sigma = solid_vertex_signs(T, topo, S)
        holo = [solid_holonomy(T, topo, sigma, g.vertices) for g in gens.generators]
        assert holo == [-1 if c == "1" else 1 for c in chi]


def test_quotient_basis_on_a_small_system():
    # x0 = x1 (with x2 = 0 in the same relation), x3 + x4 + x5 = 0, x5 = x6
    rel = np.array([[0, 1, -1], [2, -1, -1], [3, 4, 5], [5, 6, -1]])
    w = np.array([5.0, 1.0, 1.0, 4.0, 2.0, 3.0, 1.0])
    basis, classes = quotient_basis(rel, 7, w)
    assert len(basis) == 3  # 7 unknowns, 4 independent relations
    bits = unpack_bits(classes, 3)
    assert not bits[2].any()
    assert (bits[0] == bits[1]).all() and (bits[5] == bits[6]).all()
    assert ((bits[3] ^ bits[4] ^ bits[5]) == 0).all()
    # the lightest classes are free: x1 (or x0), x4, x6 (not the heavy x3)
    assert set(basis.tolist()) == {1, 4, 6}


@pytest.mark.parametrize(
    "T, message",
    [
        (CUBE_T[:, [0, 0, 2, 3]], "repeats a vertex"),
        (np.vstack([CUBE_T, CUBE_T[:1]]), "appears more than once"),
        (CUBE_T + 10, "out of range"),
    ],
)
def test_bad_cells_are_refused(T, message):
    with pytest.raises(MeshError, match=message):
        validate_solid(CUBE_V, T)


def test_zero_volume_and_folds_are_refused():
    flat = CUBE_V.copy()
    flat[:, 2] = 0.0
    with pytest.raises(MeshError, match="zero volume"):
        validate_solid(flat, CUBE_T)
    # two right-handed cells on the same side of their shared triangle (0, 4, 6) overlap
    V = np.vstack([CUBE_V, [[0.8, 0.5, 0.6]]])
    with pytest.raises(MeshError, match="folds over itself"):
        validate_solid(V, np.array([[0, 4, 6, 7], [0, 4, 6, 8]]))


def test_non_manifold_and_disconnected_are_refused():
    # two cubes sharing only the edge 7-3 / vertex 7: the vertex's cells form two fans
    V2 = np.vstack([CUBE_V, CUBE_V + [1, 1, 1]])
    T2 = np.vstack([CUBE_T, CUBE_T + 8])
    T2[T2 == 8] = 7
    with pytest.raises(MeshError, match="non-manifold vertex|connected components"):
        validate_solid(V2, T2)
    far = np.vstack([CUBE_V, CUBE_V + 5])
    with pytest.raises(MeshError, match="2 connected components"):
        validate_solid(far, np.vstack([CUBE_T, CUBE_T + 8]))
    V, T, *_ = validate_solid(far, np.vstack([CUBE_T, CUBE_T + 8]), largest_component=True)
    assert len(T) == 6 and len(V) == 8
    # three cells on one triangle
    V3 = np.vstack([np.eye(3), [[0, 0, 0]], [[1, 1, 1]], [[-1, -1, 2]]])
    T3 = np.array([[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 2, 5]])
    with pytest.raises(MeshError, match="non-manifold triangle"):
        validate_solid(V3, T3)


def test_left_handed_cells_are_reversed():
    T = CUBE_T.copy()
    T[::2] = T[::2][:, [1, 0, 2, 3]]
    V, T2, L, topo, vol = validate_solid(CUBE_V, T)
    assert vol.sum() == pytest.approx(1.0)


def test_intrinsic_lengths_must_agree():
    V, T, L = flat_three_torus((1.0, 1.0, 1.0), (3, 3, 3))
    L = L.copy()
    L[0, 0] *= 1.01
    with pytest.raises(MeshError, match="different lengths"):
        validate_solid(V, T, L)
