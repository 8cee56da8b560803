"""Mesh validation and invariants (descriptors.mesh.validate)."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.mesh.errors import MeshError
from descriptors.mesh.measure import edge_lengths
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import _one_fan_each, mesh_info, nonmanifold_vertices, validate_mesh
from descriptors.surfaces.flat_nonorientable import flat_klein_bottle, flat_moebius_strip
from descriptors.surfaces.flat_orientable import flat_cylinder, flat_torus
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from descriptors.topology.edges import edge_topology
from tests.conftest import shared_mesh

TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def info_of(V, F, L=None):
    V, F, L2 = validate_mesh(V, F, lengths=L)
    return mesh_info(F, edge_lengths(V, F) if L2 is None else L2)


def test_closed_surfaces_invariants():
    i = info_of(*sphere(2))
    assert (i.euler_characteristic, i.genus, i.beta, i.boundary_loops) == (2, 0, 0, 0)
    assert abs(i.area - 4 * np.pi) < 0.05 * 4 * np.pi
    i = info_of(*torus_of_revolution(1.0, 0.4, 30, 12))
    assert (i.euler_characteristic, i.genus, i.beta, i.orientable) == (0, 1, 2, True)
    i = info_of(*flat_torus(1.0, 1.3, 8, 10))
    assert (i.genus, i.beta, i.area) == (1, 2, pytest.approx(1.3))


def test_non_orientable_and_bounded_invariants():
    i = info_of(*flat_klein_bottle(1.0, 1.0, 8, 8))
    assert (i.orientable, i.genus, i.beta, i.euler_characteristic) == (False, None, 2, 0)
    i = info_of(*flat_moebius_strip(2.0, 1.0, 12, 6))
    assert (i.orientable, i.boundary_loops, i.beta) == (False, 1, 1)
    i = info_of(*flat_cylinder(1.0, 0.5, 10, 4))
    assert (i.orientable, i.boundary_loops, i.beta, i.genus) == (True, 2, 1, 0)


@pytest.mark.parametrize(
    "name, genus, loops, beta",
    [
        ("kitten.off", 1, 0, 2),
        ("eight.off", 2, 0, 4),
        ("chipped-torus.obj", 1, 1, 2),
        ("train-station.off", 0, 2, 1),
        ("spot.obj", 0, 0, 0),
        ("fertility.obj", 4, 0, 8),
    ],
)
def test_shared_mesh_invariants(name, genus, loops, beta):
    V, F = read_mesh(shared_mesh(name))
    i = info_of(V, F)
    assert (i.genus, i.boundary_loops, i.beta) == (genus, loops, beta)


def test_unreferenced_vertices_dropped():
    V = np.vstack([TET_V, [[5, 5, 5]]])
    V2, F2, _ = validate_mesh(V, TET_F)
    assert len(V2) == 4 and F2.max() == 3


@pytest.mark.parametrize(
    "V, F, message",
    [
        (TET_V, np.zeros((0, 3), int), "no faces"),
        (np.where(np.arange(12).reshape(4, 3) == 4, np.nan, TET_V), TET_F, "vertex 1 has a NaN"),
        (TET_V, np.vstack([TET_F[:3], [1, 2, 7]]), "face 3 indexes vertex 7"),
        (TET_V, np.vstack([TET_F, [1, 1, 2]]), "face 4 repeats a vertex"),
        (TET_V, np.vstack([TET_F, TET_F[1]]), "appears more than once"),
        (np.vstack([TET_V, [[0.5, 0.5, 0]]]), np.vstack([TET_F, [1, 2, 4]]), "non-manifold edge"),
    ],
)
def test_refused(V, F, message):
    with pytest.raises(MeshError, match=message):
        validate_mesh(V, F)


def test_zero_area_face_refused():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], float)
    with pytest.raises(MeshError, match="zero area"):
        validate_mesh(V, np.array([[0, 1, 2], [0, 1, 3]]))


def test_nonmanifold_vertex_refused():
    # two tetrahedra touching at a single vertex
    V = np.vstack([TET_V, TET_V[1:] + [0, 0, -2] * np.array([1, 1, 1]) - [0, 0, 0]])
    V[4:] = -TET_V[1:]
    F = np.vstack([TET_F, np.where(TET_F == 0, 0, TET_F + 3)])
    with pytest.raises(MeshError, match="non-manifold vertex 0"):
        validate_mesh(V, F)


def test_components_refused_or_largest_kept():
    V = np.vstack([TET_V, TET_V + 10, *sphere(1)[:1]])
    Vs, Fs = sphere(1)
    F = np.vstack([TET_F, TET_F + 4, Fs + 8])
    with pytest.raises(MeshError, match="3 connected components"):
        validate_mesh(V, F)
    V2, F2, _ = validate_mesh(V, F, largest_component=True)
    assert len(F2) == len(Fs) and np.allclose(V2, Vs)


def _glue(F, a, b):
    """``F`` with vertex ``b`` replaced by ``a``, renumbered to close the gap."""
    F = np.where(F == b, a, F)
    return np.unique(F, return_inverse=True)[1].reshape(F.shape)


def test_fan_shortcut_agrees_with_fan_components():
    _, Fs = sphere(2)
    _, Fc, _ = flat_cylinder(1.0, 1.0, 6, 4)
    cases = {
        "sphere": (Fs, True),
        "cylinder": (Fc, True),
        "two spheres at a vertex": (np.vstack([Fs, np.where(Fs == 0, 0, Fs + Fs.max())]), False),
        "sphere pinched": (_glue(Fs, 0, int(Fs.max())), False),
        "cylinder ends pinched": (_glue(Fc, 0, int(Fc.max())), False),
        "moebius": (flat_moebius_strip(1.0, 1.0, 6, 4)[1], True),
    }
    for name, (F, manifold) in cases.items():
        topo = edge_topology(F)
        exact = nonmanifold_vertices(F, topo).size == 0
        assert exact is manifold, name
        # the shortcut may only decline, never certify a non-manifold mesh
        assert not (_one_fan_each(F, topo) and not exact), name
    assert _one_fan_each(Fs, edge_topology(Fs))
