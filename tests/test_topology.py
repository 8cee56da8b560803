"""Edges and orientation, tree–cotree generators and bundle classes (descriptors.topology)."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.mesh.measure import edge_lengths
from descriptors.surfaces.flat_nonorientable import flat_klein_bottle, flat_moebius_strip
from descriptors.surfaces.flat_orientable import flat_cylinder, flat_torus
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from descriptors.topology.classes import all_chis, homology_class, parse_chi, transition_set
from descriptors.topology.edges import edge_topology, orientation
from descriptors.topology.generators import tree_cotree


def shapes():
    V, F = torus_of_revolution(1.0, 0.4, 24, 10)
    yield "torus", F, edge_lengths(V, F), 2, 0
    for name, (_, F, L), beta, paths in [
        ("flat_torus", flat_torus(1.0, 1.3, 8, 10), 2, 0),
        ("klein", flat_klein_bottle(1.0, 1.0, 8, 8), 2, 0),
        ("moebius", flat_moebius_strip(2.0, 1.0, 12, 6), 1, 1),
        ("cylinder", flat_cylinder(1.0, 0.5, 10, 4), 1, 1),
    ]:
        yield name, F, L, beta, paths


@pytest.mark.parametrize("method", ["shortest", "bfs"])
@pytest.mark.parametrize("case", list(shapes()), ids=lambda c: c[0])
def test_generators_are_a_dual_basis_of_relative_cycles(case, method):
    name, F, L, beta, n_paths = case
    topo = edge_topology(F)
    gens = tree_cotree(F, L, topo, method=method)
    assert gens.beta == beta
    assert sum(g.kind == "path" for g in gens.generators) == n_paths
    nv = F.max() + 1
    on_boundary = np.zeros(nv, bool)
    on_boundary[topo.edges[topo.boundary].ravel()] = True
    for g in gens.generators:
        # a relative Z2 cycle: even degree at every interior vertex
        deg = np.bincount(topo.edges[g.edges].ravel(), minlength=nv)
        assert np.all(deg[~on_boundary] % 2 == 0)
        # consecutive vertices of the sequence are joined by the generator's edges
        seq = g.vertices if g.kind == "path" else np.append(g.vertices, g.vertices[0])
        pairs = {tuple(sorted(p)) for p in zip(seq[:-1], seq[1:], strict=True)}
        assert pairs == {tuple(e) for e in topo.edges[g.edges]}
        if g.kind == "path":
            assert on_boundary[g.vertices[0]] and on_boundary[g.vertices[-1]]
    pairing = (gens.edge_sets @ gens.dual_cycles).toarray() % 2
    assert np.array_equal(pairing, np.eye(beta, dtype=pairing.dtype))


def test_transition_set_is_xor_and_classes_round_trip():
    V, F = torus_of_revolution(1.0, 0.4, 24, 10)
    L = edge_lengths(V, F)
    topo = edge_topology(F)
    g1 = tree_cotree(F, L, topo, "shortest")
    g2 = tree_cotree(F, L, topo, "bfs")
    s10, s01, s11 = (transition_set(g1, c) for c in ("10", "01", "11"))
    assert np.array_equal(s11, s10 ^ s01)
    for chi in all_chis(2):
        assert "".join(map(str, homology_class(g1, transition_set(g1, chi)))) == chi
    # the bfs basis is another basis: the class map is invertible over Z2
    Mx = np.array([homology_class(g2, transition_set(g1, c)) for c in ("10", "01")])
    assert round(abs(np.linalg.det(Mx))) % 2 == 1


def test_roots_and_orientation():
    V, F = torus_of_revolution(1.0, 0.4, 24, 10)
    L = edge_lengths(V, F)
    topo = edge_topology(F)
    for root in (0, 17, 100):
        assert tree_cotree(F, L, topo, root=root).beta == 2
    ok, flip = orientation(F, topo)
    assert ok and not flip.any()
    F2 = F.copy()
    F2[::3] = F2[::3, ::-1]
    ok, flip = orientation(F2, edge_topology(F2))
    reversed_faces = np.arange(len(F)) % 3 == 0
    # relative to face 0, which is itself one of the reversed ones
    assert ok and np.array_equal(flip, ~reversed_faces)
    _, Fk, _ = flat_klein_bottle(1.0, 1.0, 8, 8)
    assert orientation(Fk, edge_topology(Fk))[0] is False


def test_parse_chi_errors():
    with pytest.raises(ValueError, match="expected a string of 2"):
        parse_chi("101", 2)
    with pytest.raises(ValueError):
        parse_chi("2x", 2)


@pytest.mark.parametrize("method", ["shortest", "bfs"])
def test_large_mesh_index_keys_do_not_overflow(method):
    # more than 46341 vertices and faces: node-pair keys exceed int32 (csgraph returns int32)
    V, F = torus_of_revolution(1.0, 0.4, 320, 150)
    gens = tree_cotree(F, edge_lengths(V, F), method=method)
    assert gens.beta == 2


def test_known_zero_beta_skips_the_trees_and_gives_the_empty_basis():
    from descriptors.bundles.problem import prepare
    from descriptors.mesh.validate import validate_mesh
    from descriptors.surfaces.sphere import sphere

    V, F = sphere(3)
    keep = V[F].mean(axis=1)[:, 2] > 0.1
    Vc, Fc, _ = validate_mesh(V, F[keep])  # a cap: one boundary loop, relative beta 0
    for V_, F_ in ((V, F), (Vc, Fc)):
        p = prepare(V_, F_, 1)
        full = tree_cotree(p.F, p.L, p.discretization.topo)
        assert p.beta == full.beta == p.generators.beta == 0
        assert p.generators.root == full.root
        assert p.generators.edge_sets.shape == full.edge_sets.shape
        assert p.generators.dual_cycles.shape == full.dual_cycles.shape
