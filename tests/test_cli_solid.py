"""`bundledna spectrum SOLID` and `bundledna hks SOLID` end to end: a Gmsh file of a solid
torus, the JSON contract with the mesh block of a solid, and the one-line errors."""

from __future__ import annotations

import importlib.util
import json

import igl
import meshio
import numpy as np
import pytest

from bundledna.cli import main
from descriptors.surfaces.solids import solid_torus
from descriptors.surfaces.sphere import sphere


@pytest.fixture
def solid_file(tmp_path):
    V, T = solid_torus(1.0, 0.4, 10, 1)
    path = tmp_path / "solid-torus.msh"
    meshio.write(str(path), meshio.Mesh(V, [("tetra", T)]), file_format="gmsh22", binary=False)
    return path


def test_spectrum_of_a_solid(solid_file, tmp_path, capsys):
    out = tmp_path / "out.json"
    assert main(["spectrum", str(solid_file), "--k", "6", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert set(doc) >= {"mesh", "order", "k", "boundary_condition", "generators", "bundles"}
    mesh = doc["mesh"]
    assert mesh["cells"] == "tetrahedra" and mesh["beta"] == 1
    assert mesh["boundary_components"] == 1 and mesh["boundary_genus"] == [1]
    assert mesh["tetrahedra"] > 0 and mesh["vertices"] > 0 and mesh["volume"] > 0
    assert [b["chi"] for b in doc["bundles"]] == ["0", "1"]
    assert len(doc["generators"]) == 1 and doc["generators"][0]["kind"] == "loop"
    for b in doc["bundles"]:
        lam = b["eigenvalues"]
        assert len(lam) == 6 and lam == sorted(lam)
    trivial, twisted = doc["bundles"]
    assert abs(trivial["eigenvalues"][0]) < 1e-8 and twisted["eigenvalues"][0] > 1e-3
    assert "tetrahedra" in capsys.readouterr().err


def test_spectrum_of_a_solid_p2_dirichlet(solid_file, capsys):
    args = ["spectrum", str(solid_file), "--k", "4", "--order", "2", "--bc", "dirichlet"]
    assert main(args + ["--bundles", "1"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["order"] == 2 and doc["boundary_condition"] == "dirichlet"
    assert [b["chi"] for b in doc["bundles"]] == ["1"]


# options of triangle meshes, and the error line each gives on a solid
NOT_ON_SOLIDS = [
    (["--order", "3"], "tetrahedral element order"),
    (["--holonomy", "0.25"], "triangle meshes"),
    (["--weld"], "triangle meshes"),
    (["--tangent", "1"], "triangle meshes"),
    (["--degree", "2"], "triangle meshes"),
]


@pytest.mark.parametrize("extra, message", NOT_ON_SOLIDS)
def test_solid_options_that_do_not_apply(solid_file, capsys, extra, message):
    assert main(["spectrum", str(solid_file), "--k", "3"] + extra) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error:") and message in err[-1]


def test_malformed_solid_gives_one_error_line(tmp_path, capsys):
    path = tmp_path / "broken.msh"
    path.write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0\n")
    assert main(["spectrum", str(path), "--k", "3"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("error:") and str(path) in last
    assert np.isfinite(1.0)


def _volume(V, T):
    a, b, c, d = (V[T[:, i]] for i in range(4))
    return float(np.abs(np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a))).sum() / 6)


def test_hks_of_a_solid(solid_file, tmp_path, capsys):
    V, T = solid_torus(1.0, 0.4, 10, 1)
    volume = _volume(V, T)
    out, npz, ply, js = (tmp_path / f"h.{e}" for e in ("csv", "npz", "ply", "json"))
    args = ["hks", str(solid_file), "--k", "12", "--times", "0.05,1,40"]
    assert main(args + ["--out", str(out), "--ply", str(ply), "--json", str(js)]) == 0
    assert main(args + ["--out", str(npz)]) == 0
    assert "tetrahedra" in capsys.readouterr().err
    doc = json.loads(js.read_text())
    assert doc["mesh"]["cells"] == "tetrahedra" and doc["mesh"]["vertices"] == len(V)
    assert doc["chis"] == ["0", "1"]
    rows = np.loadtxt(out, delimiter=",", skiprows=1)
    assert rows.shape == (len(V), 1 + 2 * 3)  # every vertex of the solid, interior ones too
    with np.load(npz, allow_pickle=False) as z:
        H, trace = z["hks"], z["trace"]
    assert H.shape == (2, len(V), 3)
    np.testing.assert_allclose(rows[:, 1:].reshape(len(V), 2, 3).transpose(1, 0, 2), H)
    # long times: the trivial bundle keeps its constant mode 1/sqrt(V) (volume by numpy), so
    # its HKS tends to 1/V and its trace to 1; the twisted one decays
    np.testing.assert_allclose(H[0, :, 2], 1 / volume, rtol=1e-6)
    assert np.all(H[1, :, 2] < 1e-3 * H[0, :, 2])
    assert np.all(H[0, :, 1:] > H[1, :, 1:])  # converged times: a twisted section cools faster
    np.testing.assert_allclose(trace[0, 2], 1.0, rtol=1e-6)
    # the PLY is the boundary surface, oriented outwards: its divergence volume is the solid's
    Vp, Fp = igl.read_triangle_mesh(str(ply))
    assert Vp.shape == (len(V), 3) and len(Fp) == doc["mesh"]["boundary_triangles"]
    enclosed = np.einsum("ij,ij->i", Vp[Fp[:, 0]], np.cross(Vp[Fp[:, 1]], Vp[Fp[:, 2]])).sum() / 6
    np.testing.assert_allclose(enclosed, volume, rtol=1e-9)


@pytest.mark.parametrize(
    "extra, message",
    [*NOT_ON_SOLIDS, (["--bundle", "01"], "beta = 1")],
)
def test_hks_options_that_do_not_apply_to_a_solid(solid_file, tmp_path, capsys, extra, message):
    args = ["hks", str(solid_file), "--k", "4", "--out", str(tmp_path / "h.csv")]
    assert main(args + extra) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error:") and message in err[-1], err[-1]


@pytest.mark.skipif(importlib.util.find_spec("wildmeshing") is None, reason="no wildmeshing")
def test_hks_tetrahedralize_fills_a_closed_surface(tmp_path, capsys):
    ball = tmp_path / "ball.obj"
    igl.write_triangle_mesh(str(ball), *sphere(2))
    js, out = tmp_path / "h.json", tmp_path / "h.npz"
    args = ["hks", str(ball), "--k", "8", "--times", "50", "--out", str(out)]
    assert main(args + ["--tetrahedralize", "0.2", "--json", str(js)]) == 0
    doc = json.loads(js.read_text())
    assert doc["mesh"]["cells"] == "tetrahedra" and doc["mesh"]["beta"] == 0
    with np.load(out, allow_pickle=False) as z:
        H = z["hks"]
    assert H.shape[1] == doc["mesh"]["vertices"]
    np.testing.assert_allclose(H[0, :, 0], 1 / doc["mesh"]["volume"], rtol=1e-4)
    capsys.readouterr()
    # a solid file has nothing to fill
    assert main(["hks", str(tmp_path / "x.msh"), "--tetrahedralize", "--out", str(out)]) == 1
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("error:") and "tetrahedral mesh already" in last
