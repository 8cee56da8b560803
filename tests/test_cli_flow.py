"""`bundledna spectrum --holonomy`, `bundledna flow` and `bundledna hks --holonomy` end to end."""

from __future__ import annotations

import csv
import json

import igl
import numpy as np
import pytest

from bundledna.cli import main
from descriptors.surfaces.flat_nonorientable import flat_klein_bottle
from tests.conftest import torus_mesh_file


@pytest.fixture
def torus_file(tmp_path):
    return torus_mesh_file(tmp_path, 30, 12)


def spectrum_doc(capsys, *argv):
    assert main(["spectrum", *map(str, argv), "--json", "-"]) == 0
    return json.loads(capsys.readouterr().out)


def test_spectrum_holonomy_keeps_the_schema(torus_file, capsys):
    doc = spectrum_doc(capsys, torus_file, "--holonomy", "0.25,1.1", "--k", "6")
    assert set(doc) >= {"mesh", "order", "k", "boundary_condition", "generators", "bundles"}
    (b,) = doc["bundles"]
    assert np.allclose(b["holonomy"], [0.25, 0.1])
    assert len(b["eigenvalues"]) == 6 and b["eigenvalues"][0] > 0
    assert np.all(np.diff(b["eigenvalues"]) >= 0)


def test_spectrum_holonomy_at_real_phases_equals_the_real_bundle(torus_file, capsys):
    real = spectrum_doc(capsys, torus_file, "--bundles", "10", "--k", "6")["bundles"][0]
    u1 = spectrum_doc(capsys, torus_file, "--holonomy", "0.5,0", "--k", "6")["bundles"][0]
    assert u1["chi"] == "10" and u1["eigenvalues"] == real["eigenvalues"]


@pytest.mark.parametrize(
    "phases, match",
    [("0.25", "beta = 2"), ("0.1,nan", "finite"), ("0.1,x", "not a number"), ("1,2,3", "beta")],
)
def test_spectrum_holonomy_bad_input(torus_file, capsys, phases, match):
    assert main(["spectrum", str(torus_file), "--holonomy", phases, "--k", "4"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and match in err[0]


def test_non_orientable_refuses_complex_phases(tmp_path, capsys):
    V, F, _ = flat_klein_bottle(1.0, 1.2, 8, 10)
    path = tmp_path / "klein.obj"
    igl.write_triangle_mesh(str(path), V, F)
    assert main(["spectrum", str(path), "--holonomy", "0.25,0", "--k", "4"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "orientable" in err[0]
    # the real phases are the real bundles, accepted
    doc = spectrum_doc(capsys, path, "--holonomy", "0.5,0", "--k", "4")
    assert doc["bundles"][0]["chi"] == "10"


def test_flow_writes_csv_json_and_figure(torus_file, tmp_path, capsys):
    out = tmp_path / "flow"
    argv = ["flow", str(torus_file), "--generator", "1", "--steps", "4", "--k", "5"]
    assert main([*argv, "--out", str(out)]) == 0
    doc = json.loads((out / "flow.json").read_text())
    assert doc["phases"] == [0.0, 0.25, 0.5, 0.75, 1.0]
    lam = np.array(doc["eigenvalues"])
    assert lam.shape == (5, 5)
    # periodic and symmetric in the phase, and the real bundles at 0 and 1/2
    assert np.allclose(lam[0], lam[4]) and np.allclose(lam[1], lam[3])
    assert doc["real_bundles"] == {"0.0": "00", "0.5": "01"}
    real = spectrum_doc(capsys, torus_file, "--bundles", "00,01", "--k", "5")["bundles"]
    assert np.allclose(lam[0], real[0]["eigenvalues"], rtol=1e-10, atol=1e-12)
    assert np.allclose(lam[2], real[1]["eigenvalues"], rtol=1e-10)
    with open(out / "flow.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:2] == ["phase", "lambda_0"] and len(rows) == 6
    assert (out / "flow.png").stat().st_size > 10_000


def test_flow_bad_generator(torus_file, tmp_path, capsys):
    assert main(["flow", str(torus_file), "--generator", "2", "--out", str(tmp_path)]) == 1
    assert "out of range" in capsys.readouterr().err


def test_hks_with_holonomy(torus_file, tmp_path, capsys):
    out = tmp_path / "h.npz"
    argv = ["hks", str(torus_file), "--holonomy", "0.3,0.1", "--k", "20", "--auto", "3"]
    assert main([*argv, "--out", str(out)]) == 0
    z = np.load(out)
    assert z["hks"].shape == (1, 360, 3) and np.all(z["hks"] > 0)
    assert str(z["chis"][0]).startswith("holonomy=")
