"""`--tetrahedralize`: a closed surface filled with tetrahedra (fTetWild) is a solid whose β is
the genus of the surface: the genus-2 handlebody bounded by ``eight.off`` has four bundles."""

from __future__ import annotations

import json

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
