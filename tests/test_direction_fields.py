"""Smoothest N-direction fields: Poincaré–Hopf on the shipped meshes, tangency, the command."""

from __future__ import annotations

import json

import igl
import numpy as np
import pytest

from bundledna.cli import main
from descriptors.bundles.connection_spectrum import BundleDegreeError, problem_connection
from descriptors.bundles.direction_fields import smoothest_field
from descriptors.bundles.problem import prepare, read_problem
from descriptors.discretization.connection import face_zero_counts
from descriptors.discretization.tangent_connection import tangent_frames
from descriptors.linalg.eigen import eigensolve
from descriptors.surfaces.sphere import sphere
from tests.conftest import MESHES
from tests.connection_reference import geometry_central_laplacian, moebius_band

CLOSED_MESHES = [
    "bob.obj",
    "bunny.obj",
    "casting.off",
    "cup.off",
    "eight.off",
    "fertility.obj",
    "genus3.off",
    "kitten.off",
    "knot.obj",
    "rocker-arm2500.obj",
    "spot.obj",
    "torus.obj",
    "wallplate.obj",
]


@pytest.mark.parametrize("name", CLOSED_MESHES)
def test_indices_sum_to_the_euler_characteristic(name):
    p = read_problem(MESHES / name)
    assert p.info.boundary_loops == 0
    for n in (1, 2, 4):
        f = smoothest_field(p, n)
        assert f.index_sum == p.info.euler_characteristic
        # indices are multiples of 1/n, and a smoothest field has only the simplest ones
        assert np.allclose(f.indices * n, np.rint(f.indices * n))
        assert np.all(np.abs(f.indices) <= 1)

        assert f.boundary.size == 0


OPEN_MESHES = ["chipped-torus.obj", "eight-hole.off", "lionstatue.obj", "train-station.off"]


def _punctured_sphere(name: str):
    """A subdivided icosahedron with faces removed: a disk, an annulus, a sphere with 3 holes."""
    V, F = sphere(4)
    c = V[F].mean(axis=1)
    keep = {
        "disk": c[:, 2] > -0.3,
        "annulus": np.abs(c[:, 2]) < 0.5,
        "three holes": (c[:, 2] > -0.7) & (np.abs(c[:, 0]) < 0.8),
    }[name]
    used = np.unique(F[keep])
    remap = np.full(len(V), -1)
    remap[used] = np.arange(len(used))
    return prepare(V[used], remap[F[keep]])


@pytest.mark.parametrize("name", OPEN_MESHES + ["disk", "annulus", "three holes"])
def test_indices_and_boundary_turns_sum_to_the_euler_characteristic(name):
    """Poincaré–Hopf with a boundary: the interior indices plus the turns of each boundary
    loop's tangent relative to the (free, Neumann) field give χ."""
    p = read_problem(MESHES / name) if "." in name else _punctured_sphere(name)
    assert p.info.boundary_loops >= 1
    for n in (1, 2, 4):
        f = smoothest_field(p, n)
        assert f.boundary.shape == (p.info.boundary_loops,)
        assert np.allclose(f.boundary * n, np.rint(f.boundary * n))
        assert f.index_sum + f.boundary.sum() == pytest.approx(p.info.euler_characteristic)
    # a vector field on a disk: the boundary's tangent turns once relative to the field when
    # the field has no singularity inside, and never when it has one of index 1
    if name == "disk":
        f = smoothest_field(p, 1)
        assert f.index_sum + f.boundary[0] == 1 and f.boundary[0] in (0.0, 1.0)


def test_dirichlet_field_vanishes_on_the_boundary():
    """With u = 0 on the boundary the turns there are undefined (NaN), and no face touching the
    boundary is counted as singular."""
    p = _punctured_sphere("disk")
    pd = prepare(p.V, p.F, bc="dirichlet")
    f = smoothest_field(pd, 1)
    assert np.isnan(f.boundary).all()
    on_boundary = np.zeros(len(p.V), dtype=bool)
    on_boundary[pd.discretization.topo.edges[pd.discretization.topo.boundary].ravel()] = True
    assert not on_boundary[p.F[f.singular_faces]].any()


def test_vectors_are_unit_tangents_turned_by_the_symmetry():
    V, F = sphere(3)
    f = smoothest_field(prepare(V, F), 4)
    assert f.vectors.shape == (len(V), 4, 3)
    assert np.allclose(np.linalg.norm(f.vectors, axis=2), 1.0)
    # tangent to the sphere up to the mesh's faceting, at every vertex
    assert np.abs(np.einsum("vjc,vc->vj", f.vectors, V)).max() < 0.1
    # the four directions of a cross: consecutive ones at right angles (within the faceting)
    dots = np.einsum("vc,vc->v", f.vectors[:, 0], f.vectors[:, 1])
    assert np.abs(dots).max() < 0.1
    # a cross field on the sphere: total index 2 in quarters, e.g. eight +1/4 singularities
    assert f.index_sum == 2 and len(f.singular_faces) >= 8
    # smooth: along almost every edge one of the directions at one end matches one at the other
    e = prepare(V, F).discretization.topo.edges
    for n in (1, 4):
        d = smoothest_field(prepare(V, F), n).vectors
        best = np.einsum("ejc,ekc->ejk", d[e[:, 0]], d[e[:, 1]]).max(axis=(1, 2))
        assert np.median(best) > 0.97 and np.percentile(best, 5) > 0.9


def test_refusals():
    V, F = moebius_band()
    with pytest.raises(BundleDegreeError, match="orientable"):
        smoothest_field(prepare(V, F), 1)
    V, F = sphere(1)
    with pytest.raises(BundleDegreeError):
        smoothest_field(prepare(V, F), 0)
    with pytest.raises(BundleDegreeError, match="P1"):
        smoothest_field(prepare(V, F, order=2), 1)


def test_fields_command(tmp_path, capsys):
    V, F = sphere(2)
    mesh = tmp_path / "sphere.off"
    igl.write_triangle_mesh(str(mesh), V, F)
    out = tmp_path / "out"
    assert main(["fields", str(mesh), "--n", "2", "--out", str(out)]) == 0
    doc = json.loads((out / "field.json").read_text())
    assert doc["n"] == 2 and doc["index_sum"] == 2.0
    assert sum(s["index"] for s in doc["singularities"]) == 2.0
    with np.load(out / "field.npz") as z:
        assert z["vectors"].shape == (len(V), 2, 3)
        assert len(z["singular_faces"]) == len(doc["singularities"])
    head = (out / "field.ply").read_text().split("end_header")[0]
    assert f"element vertex {len(V)}" in head and "property double d1z" in head
    assert "indices sum to 2" in capsys.readouterr().err
    assert main(["fields", str(mesh), "--n", "4", "--out", str(out), "--png"]) == 0
    assert (out / "field.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["fields", str(mesh), "--out", str(out), "--png", "--view", "x"]) == 1


def test_fields_command_errors(tmp_path, capsys):
    V, F = moebius_band()
    mesh = tmp_path / "m.off"
    igl.write_triangle_mesh(str(mesh), V, F)
    assert main(["fields", str(mesh), "--out", str(tmp_path / "o")]) == 1
    assert capsys.readouterr().err.strip().startswith("error:")
    assert main(["fields", str(mesh), "--n", "0", "--out", str(tmp_path / "o")]) == 1
    assert "positive" in capsys.readouterr().err


def frame_angles(V, F, frames, d):
    """Angles in the Levi-Civita vertex frames of 3-D tangent directions ``d`` (n, 3)."""
    m = len(F)
    corner = np.arange(3 * m)
    f, c = np.divmod(corner, 3)
    v = F.ravel()
    ahead = np.where(frames.flip[f], (c + 2) % 3, (c + 1) % 3)
    e1 = V[F[f, ahead]] - V[v]
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = V[F[f, 3 - c - ahead]] - V[v]
    e2 -= np.einsum("ij,ij->i", e2, e1)[:, None] * e1
    e2 /= np.linalg.norm(e2, axis=1, keepdims=True)
    t = np.arctan2(np.einsum("ij,ij->i", d[v], e2), np.einsum("ij,ij->i", d[v], e1))
    alpha = frames.angles.ravel()
    # the corner whose wedge holds the direction (or comes nearest to it)
    miss = np.where((t >= 0) & (t <= alpha), 0.0, np.minimum(np.abs(t), np.abs(t - alpha)))
    best = np.full(len(V), np.inf)
    np.minimum.at(best, v, miss)
    pick = np.zeros(len(V), dtype=np.int64)
    hit = miss == best[v]
    pick[v[hit]] = corner[hit]
    return frames.start.ravel()[pick] + frames.scale[v[pick]] * t[pick]


@pytest.mark.parametrize("name", ["bunny.obj", "bob.obj", "kitten.off"])
def test_singularities_agree_with_geometry_central(name):
    """geometry-central's smoothest field (its connection Laplacian, lumped mass), read in
    the same frames: the same singularity count to a pair, at the same places."""
    pp3d = pytest.importorskip("potpourri3d")
    p = read_problem(MESHES / name)
    V, F, topo = p.V, p.F, p.discretization.topo
    X, Y, _ = pp3d.MeshVectorHeatSolver(V, F).get_tangent_frames()
    frames = tangent_frames(F, p.L, topo)
    diag = np.linalg.norm(V.max(axis=0) - V.min(axis=0))
    for n in (1, 4):
        ours = smoothest_field(p, n)
        res = eigensolve(*geometry_central_laplacian(V, F, n), 1, -1e-3)
        theta = np.angle(res.eigenvectors[:, 0]) / n
        d = np.cos(theta)[:, None] * X + np.sin(theta)[:, None] * Y
        psi = np.exp(1j * n * frame_angles(V, F, frames, d))
        z = face_zero_counts(F, topo, problem_connection(p, n, 0), psi)
        z = np.where(frames.flip, -z, z)
        assert z.sum() == n * p.info.euler_characteristic
        assert abs(np.count_nonzero(z) - len(ours.singular_faces)) <= 4
        theirs = V[F[np.flatnonzero(z)]].mean(axis=1)
        dist = np.linalg.norm(ours.positions[:, None] - theirs[None], axis=2)
        assert max(dist.min(axis=1).max(), dist.min(axis=0).max()) < 0.06 * diag
        assert res.eigenvalues[0] == pytest.approx(ours.eigenvalue, rel=0.02)
