"""`bundledna spectrum SOLID` end to end: a Gmsh file of a solid torus, the JSON contract with
the mesh block of a solid, and the one-line errors."""

from __future__ import annotations

import json

import meshio
import numpy as np
import pytest

from bundledna.cli import main
from descriptors.surfaces.solids import solid_torus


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


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--order", "3"], "tetrahedral element order"),
        (["--holonomy", "0.25"], "triangle meshes"),
        (["--weld"], "triangle meshes"),
        (["--tangent", "1"], "triangle meshes"),
        (["--degree", "2"], "triangle meshes"),
    ],
)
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
