"""Bad or unusual meshes (docs/robustness.md, "Meshes"): refused with a one-line MeshError, or
accepted as documented there; each through the API and the CLI."""

from __future__ import annotations

import logging
import re
import sys
import types

import numpy as np
import pytest

from descriptors.bundles.problem import prepare
from descriptors.bundles.selection import MAX_ALL_BETA, BundleSelectionError, select_bundles
from descriptors.bundles.solve import bundle_spectra, solve_bundles
from descriptors.mesh.errors import MeshError
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import validate_mesh
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from tests.conftest import shared_mesh
from tests.robustness.helpers import TET_F, TET_V, cli_error, cli_ok, grid, write_off


def refused_both(tmp_path, capsys, V, F, match, tokens=None):
    """validate_mesh(read_mesh(file)) raises MeshError(match); the CLI exits 1 with it."""
    p = write_off(tmp_path / "m.off", V, F, tokens)
    with pytest.raises(MeshError, match=match) as info:
        validate_mesh(*read_mesh(p))
    assert "\n" not in str(info.value)
    line = cli_error(["spectrum", str(p), "--k", "3"], capsys)
    assert re.search(match, line), line
    return str(info.value)


@pytest.mark.parametrize("token", ["nan", "inf", "-inf", "1e400"])
def test_nan_inf_coordinates(tmp_path, capsys, token):
    tokens = ["0 0 0", f"1 {token} 0", "0 1 0", "0 0 1"]
    refused_both(tmp_path, capsys, TET_V, TET_F, "vertex 1 has a NaN or Inf", tokens)


def test_faces_out_of_range_refused_without_libigl(tmp_path, capsys, monkeypatch):
    """libigl 2.6.3's cotmatrix segfaults on these: refused by the reader, no igl call."""
    poison = types.ModuleType("igl")

    def boom(name):
        raise AssertionError(f"libigl called: igl.{name}")

    poison.__getattr__ = boom
    monkeypatch.setitem(sys.modules, "igl", poison)
    F = np.vstack([TET_F[:3], [1, 2, 7]])
    msg = refused_both(tmp_path, capsys, TET_V, F, "face 3 indexes vertex 7, out of range")
    assert "for 4 vertices" in msg
    F = np.vstack([TET_F[:3], [1, 2, -1]])
    with pytest.raises(MeshError, match="out of range"):
        validate_mesh(TET_V, F)
    # and the whole pipeline on a good mesh never touches libigl either
    V, F = read_mesh(write_off(tmp_path / "s.off", *sphere(2)))
    assert len(bundle_spectra(V, F, k=4).bundles) == 1


def test_repeated_vertex_in_face(tmp_path, capsys):
    F = np.vstack([TET_F, [1, 1, 2]])
    refused_both(tmp_path, capsys, TET_V, F, "face 4 repeats a vertex")


def test_duplicate_faces(tmp_path, capsys):
    F = np.vstack([TET_F, TET_F[1][[1, 2, 0]]])  # same face, rotated
    refused_both(tmp_path, capsys, TET_V, F, "appears more than once")


def test_zero_area_face(tmp_path, capsys):
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], float)
    refused_both(tmp_path, capsys, V, np.array([[0, 1, 2], [0, 1, 3]]), "zero area")


def test_sliver_faces_accepted_with_warning(tmp_path, capsys, caplog):
    """Decision: faces above the zero-area threshold are accepted, a warning names the worst
    angle; eigenvalues stay finite, residuals small, close to the unperturbed grid."""
    V, F = grid(30, 30)
    ref = bundle_spectra(V, F, k=8).bundles[0].eigenvalues
    h = 1 / 30
    c = 15 * 31 + 15  # interior vertex (15, 15)
    V = V.copy()
    V[c, 0] += (1 - 1e-4) * h  # almost onto the edge (16,15)-(16,16): two slivers of 0.0029 deg
    with caplog.at_level(logging.WARNING, logger="descriptors.mesh.validate"):
        s = bundle_spectra(V, F, k=8)
    assert "2 sliver faces with an angle below 1 degrees" in caplog.text
    assert "the smallest is 0.00286 degrees" in caplog.text
    b = s.bundles[0]
    assert np.isfinite(b.eigenvalues).all()
    assert b.residuals.max() < 1e-6  # 1.0e-8 measured (clean grid 1.6e-11)
    assert b.solver.factorization != "dense"  # 961 unknowns: the sparse path
    assert np.allclose(b.eigenvalues[1:], ref[1:], rtol=1e-3)  # 7.5e-5 measured
    p = write_off(tmp_path / "sliver.off", V, F)
    out = cli_ok(["spectrum", str(p), "--k", "4"], capsys)
    assert '"eigenvalues"' in out


def test_nonmanifold_edge(tmp_path, capsys):
    V = np.vstack([TET_V, [[0.5, 0.5, -1]]])
    F = np.vstack([TET_F, [1, 2, 4]])
    refused_both(tmp_path, capsys, V, F, "non-manifold edge \\(1, 2\\) shared by 3 faces")


def test_nonmanifold_vertex(tmp_path, capsys):
    V = np.vstack([TET_V, -TET_V[1:]])  # two tetrahedra touching at vertex 0
    F = np.vstack([TET_F, np.where(TET_F == 0, 0, TET_F + 3)])
    refused_both(tmp_path, capsys, V, F, "non-manifold vertex 0")


def test_inconsistent_orientation_gives_same_spectrum(tmp_path, capsys):
    """Accepted: the FEM uses edge lengths only, so flipping faces changes nothing."""
    V, F = torus_of_revolution(1.0, 0.4, 30, 12)  # 360 vertices
    Ff = F.copy()
    flip = np.random.default_rng(3).random(len(F)) < 0.5
    Ff[flip] = Ff[flip][:, ::-1]
    a = bundle_spectra(V, F, k=8, order=2)  # P2: 1440 unknowns, sparse path
    b = bundle_spectra(V, Ff, k=8, order=2)
    assert b.problem.info.orientable and b.problem.info.genus == 1
    for x, y in zip(a.bundles, b.bundles, strict=True):
        assert x.chi == y.chi
        np.testing.assert_allclose(y.eigenvalues, x.eigenvalues, rtol=1e-9, atol=1e-10)
    cli_ok(["spectrum", str(write_off(tmp_path / "flip.off", V, Ff)), "--k", "3"], capsys)


def test_several_components(tmp_path, capsys):
    Vs, Fs = sphere(1)
    V = np.vstack([TET_V, TET_V + 10, Vs + 20])
    F = np.vstack([TET_F, TET_F + 4, Fs + 8])
    refused_both(
        tmp_path, capsys, V, F, "mesh has 3 connected components; pass --largest-component"
    )
    V2, F2, _ = validate_mesh(V, F, largest_component=True)
    assert len(F2) == len(Fs)
    cli_ok(["spectrum", str(tmp_path / "m.off"), "--k", "3", "--largest-component"], capsys)


def test_isolated_vertices_dropped(tmp_path, capsys, caplog):
    V = np.vstack([TET_V, [[5, 5, 5]], [[6, 6, 6]]])
    with caplog.at_level(logging.INFO, logger="descriptors.mesh.validate"):
        V2, F2, _ = validate_mesh(V, TET_F)
    assert "dropping 2 unreferenced vertices" in caplog.text
    assert len(V2) == 4
    p = write_off(tmp_path / "iso.off", V, TET_F)
    cli_ok(["-v", "spectrum", str(p), "--k", "3"], capsys)


def test_single_triangle(tmp_path, capsys):
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    F = np.array([[0, 1, 2]])
    p = prepare(V, F)
    assert (p.info.beta, p.info.boundary_loops, p.info.genus) == (0, 1, 0)
    s = solve_bundles(p, k=2)
    assert s.bundles[0].solver.factorization == "dense"
    assert abs(s.bundles[0].eigenvalues[0]) < 1e-12 and s.bundles[0].eigenvalues[1] > 0
    from descriptors.linalg.result import EigenSolverError

    with pytest.raises(
        EigenSolverError,
        match="k = 5 eigenpairs requested but the problem has only 3 degrees of freedom",
    ):
        solve_bundles(p, k=5)
    path = write_off(tmp_path / "tri.off", V, F)
    assert "only 3 degrees of freedom" in cli_error(["spectrum", str(path), "--k", "5"], capsys)
    cli_ok(["spectrum", str(path), "--k", "2"], capsys)


def test_open_disk_has_only_the_trivial_bundle(tmp_path, capsys):
    V, F = grid(6, 6)
    p = prepare(V, F)
    assert p.beta == 0
    assert select_bundles("all", 0) == [""]
    with pytest.raises(BundleSelectionError, match="this mesh has beta = 0"):
        select_bundles("1", 0)
    path = write_off(tmp_path / "disk.off", V, F)
    assert "beta = 0" in cli_error(["spectrum", str(path), "--bundles", "1"], capsys)
    out = cli_ok(["spectrum", str(path), "--k", "3"], capsys)
    assert out.count('"chi"') == 1


def test_very_large_beta_wallplate(capsys):
    path = shared_mesh("wallplate.obj")
    V, F = read_mesh(path)
    p = prepare(V, F)
    assert p.beta == 48 > MAX_ALL_BETA
    with pytest.raises(
        BundleSelectionError,
        match=r"beta = 48, i\.e\. 2\^48 bundles; 'all' is "
        r"limited to beta <= 12: choose bundles explicitly",
    ):
        solve_bundles(p, k=3, bundles="all")
    line = cli_error(["spectrum", str(path)], capsys)
    assert "2^48 bundles" in line and "choose bundles explicitly" in line
    out = cli_ok(["spectrum", str(path), "--bundles", "trivial", "--k", "3"], capsys)
    assert out.count('"chi"') == 1
