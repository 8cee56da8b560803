"""`bundledna spectrum/hks --tangent N --degree D`: the JSON entry, the numbers, the errors."""

from __future__ import annotations

import json

import igl
import numpy as np
import pytest

from bundledna.cli import main
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from tests.connection_reference import moebius_band, rel_err, sphere_eigenvalues


@pytest.fixture
def sphere_file(tmp_path):
    V, F = sphere(3)
    path = tmp_path / "sphere.off"
    igl.write_triangle_mesh(str(path), V, F)
    return path


@pytest.fixture
def torus_file(tmp_path):
    V, F = torus_of_revolution(1.0, 0.4, 30, 12)
    path = tmp_path / "torus.off"
    igl.write_triangle_mesh(str(path), V, F)
    return path


def spectrum_doc(capsys, *args) -> dict:
    assert main(["spectrum", *map(str, args)]) == 0
    return json.loads(capsys.readouterr().out)


def test_tangent_bundle_json(sphere_file, capsys):
    doc = spectrum_doc(capsys, sphere_file, "--tangent", 1, "--k", 8)
    (b,) = doc["bundles"]
    assert b["tangent_power"] == 1 and b["degree"] == 0 and b["total_degree"] == 2
    assert b["holonomy"] == [] and b["chi"] is None and b["trivial"] is False
    assert len(b["eigenvalues"]) == 8 and b["eigenvalues"] == sorted(b["eigenvalues"])
    # the 642-vertex icosphere: l(l+1) − 1 to about 3 %
    assert rel_err(np.array(b["eigenvalues"]), sphere_eigenvalues(2, 8)) < 0.04
    assert set(doc) >= {"mesh", "order", "k", "boundary_condition", "generators", "bundles"}


def test_degree_and_tangent_combine(sphere_file, capsys):
    doc = spectrum_doc(capsys, sphere_file, "--tangent", 1, "--degree", -2, "--k", 4)
    (b,) = doc["bundles"]
    assert b["total_degree"] == 0
    # total degree 0: the scalar spectrum 0, 2, 2, 2
    assert rel_err(np.array(b["eigenvalues"]), sphere_eigenvalues(0, 4)) < 0.02


def test_no_curvature_equals_holonomy(torus_file, capsys):
    hol = spectrum_doc(capsys, torus_file, "--holonomy", "0.2,0.35", "--k", 8)["bundles"][0]
    doc = spectrum_doc(
        capsys, torus_file, "--tangent", 0, "--degree", 0, "--holonomy", "0.2,0.35", "--k", 8
    )
    (b,) = doc["bundles"]
    assert b["holonomy"] == hol["holonomy"] and b["total_degree"] == 0
    assert np.abs(np.array(b["eigenvalues"]) - hol["eigenvalues"]).max() < 1e-10


def test_hks_of_a_bundle_with_curvature(sphere_file, tmp_path, capsys):
    out = tmp_path / "hks.npz"
    args = ["hks", str(sphere_file), "--tangent", "1", "--k", "10", "--auto", "3"]
    assert main([*args, "--out", str(out)]) == 0
    with np.load(out) as z:
        assert z["hks"].shape == (1, 642, 3)
        assert np.all(z["hks"] > 0)
        assert str(z["chis"][0]) == "tangent=1;degree=0"
        assert z["eigenvalues"][0, 0] == pytest.approx(1.0, rel=0.03)
    csv = tmp_path / "hks.csv"
    assert main([*args, "--out", str(csv)]) == 0
    assert csv.read_text().splitlines()[0].startswith("vertex,tangent=1;degree=0@t=")


@pytest.mark.parametrize(
    "option, value", [("--tangent", "1.5"), ("--degree", "nan"), ("--tangent", "two")]
)
def test_bad_values_are_one_line_errors(sphere_file, capsys, option, value):
    assert main(["spectrum", str(sphere_file), option, value, "--k", "3"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "integer" in err[0]


@pytest.mark.parametrize("command", ["spectrum", "hks"])
def test_non_orientable_mesh_is_a_one_line_error(tmp_path, capsys, command):
    V, F = moebius_band()
    path = tmp_path / "moebius.off"
    igl.write_triangle_mesh(str(path), V, F)
    args = [command, str(path), "--degree", "1", "--k", "3"]
    if command == "hks":
        args += ["--out", str(tmp_path / "h.npz")]
    assert main(args) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error:") and "orientable" in err[-1]
    assert not any(line.startswith("Traceback") for line in err)
