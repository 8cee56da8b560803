"""`--tetrahedralize`: a closed surface filled with tetrahedra (fTetWild) is a solid whose β is
the genus of the surface: the genus-2 handlebody bounded by ``eight.off`` has four bundles."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bundledna.cli import main
from tests.conftest import shared_mesh

pytest.importorskip("wildmeshing")


def test_genus_two_handlebody(capsys):
    mesh = shared_mesh("eight.off")
    args = ["spectrum", str(mesh), "--tetrahedralize", "0.15", "--k", "4", "--jobs", "1"]
    assert main(args) == 0
    doc = json.loads(capsys.readouterr().out)  # fTetWild's progress stays off stdout
    info = doc["mesh"]
    assert info["cells"] == "tetrahedra" and info["beta"] == 2
    assert info["boundary_components"] == 1 and info["boundary_genus"] == [2]
    assert info["euler_characteristic"] == -1  # a handlebody of genus g: 1 - g
    assert [b["chi"] for b in doc["bundles"]] == ["00", "10", "01", "11"]
    lowest = [b["eigenvalues"][0] for b in doc["bundles"]]
    assert abs(lowest[0]) < 1e-8 and min(lowest[1:]) > 1e-3


@pytest.mark.parametrize("ext", [".msh", ".vtu"])
def test_save_solid_reproduces_the_spectra(tmp_path, capsys, ext):
    """The kept fill read again gives the same spectra (a new fill would not: fTetWild varies)."""
    kept = tmp_path / f"torus{ext}"
    common = ["--k", "4", "--jobs", "1"]
    args = ["spectrum", str(shared_mesh("torus.obj")), "--tetrahedralize", "0.2", *common]
    assert main([*args, "--save-solid", str(kept)]) == 0
    filled = json.loads(capsys.readouterr().out)
    assert main(["spectrum", str(kept), *common]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["mesh"]["vertices"] == filled["mesh"]["vertices"]
    for a, b in zip(filled["bundles"], again["bundles"], strict=True):
        assert a["chi"] == b["chi"] and a["eigenvalues"] == pytest.approx(b["eigenvalues"], 1e-12)


def test_save_solid_refuses_an_unknown_format_before_the_fill(capsys):
    args = ["spectrum", str(shared_mesh("torus.obj")), "--tetrahedralize", "--save-solid", "x.stl"]
    assert main(args) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error:") and "cannot write a tetrahedral mesh as 'x.stl'" in err[-1]
    assert not any("tetwild" in line for line in err)


def test_save_solid_needs_tetrahedralize(tmp_path, capsys):
    args = ["spectrum", str(shared_mesh("torus.obj")), "--save-solid", str(tmp_path / "x.msh")]
    assert main(args) == 1
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("error:") and "--save-solid" in last


def test_hks_save_solid_reproduces_the_signature(tmp_path):
    kept, a, b = tmp_path / "torus.vtu", tmp_path / "a.npz", tmp_path / "b.npz"
    common = ["--k", "8", "--times", "1", "--jobs", "1"]
    mesh = str(shared_mesh("torus.obj"))
    assert main(["hks", mesh, "--tetrahedralize", "0.2", "--save-solid", str(kept), *common,
                 "--out", str(a)]) == 0  # fmt: skip
    assert main(["hks", str(kept), *common, "--out", str(b)]) == 0
    with np.load(a, allow_pickle=False) as za, np.load(b, allow_pickle=False) as zb:
        np.testing.assert_allclose(za["hks"], zb["hks"], rtol=1e-12)
