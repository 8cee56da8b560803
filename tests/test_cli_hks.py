"""``bundledna hks`` end to end through bundledna.cli.main."""

from __future__ import annotations

import csv
import json

import igl
import numpy as np
import pytest

from bundledna.cli import main
from tests.conftest import shared_mesh, torus_mesh_file


@pytest.fixture(scope="module")
def torus_off(tmp_path_factory):
    return torus_mesh_file(tmp_path_factory.mktemp("mesh"), 24, 10)


def test_csv_and_ply(torus_off, tmp_path, capsys):
    out, ply, js = tmp_path / "h.csv", tmp_path / "h.ply", tmp_path / "h.json"
    rc = main(
        [
            "hks",
            str(torus_off),
            "--k",
            "40",
            "--auto",
            "5",
            "--out",
            str(out),
            "--ply",
            str(ply),
            "--time-index",
            "1",
            "--json",
            str(js),
        ]
    )
    cap = capsys.readouterr()
    assert rc == 0 and cap.out == ""  # results in files, summary on stderr
    assert "done in" in cap.err
    rows = list(csv.reader(out.open()))
    assert rows[0][0] == "vertex" and len(rows[0]) == 1 + 4 * 5
    assert rows[0][1].startswith("00@t=") and rows[0][-1].startswith("11@t=")
    assert len(rows) == 1 + 240
    data = np.array(rows[1:], dtype=float)
    assert np.all(data[:, 1:] > 0)
    # trivial >= nontrivial at the last (long, converged) time
    assert np.all(data[:, 5] >= data[:, 10])
    doc = json.loads(js.read_text())
    assert doc["chis"] == ["00", "10", "01", "11"] and len(doc["times"]) == 5
    # the PLY is read back by libigl, with the mesh's vertices
    V, F = igl.read_triangle_mesh(str(ply))
    assert V.shape == (240, 3) and F.shape == (480, 3)
    header = ply.read_text().split("end_header")[0]
    assert "property uchar red" in header and "element vertex 240" in header


def test_npz_matches_csv_and_times(torus_off, tmp_path):
    npz, out = tmp_path / "h.npz", tmp_path / "h.csv"
    args = ["hks", str(torus_off), "--k", "30", "--bundle", "00,11", "--times", "0.1,0.5,2"]
    assert main(args + ["--out", str(npz)]) == 0
    assert main(args + ["--out", str(out), "--scaled"]) == 0
    with np.load(npz, allow_pickle=False) as z:
        H, t, chis, Z = z["hks"], z["times"], z["chis"], z["trace"]
    assert H.shape == (2, 240, 3) and list(chis) == ["00", "11"]
    np.testing.assert_allclose(t, [0.1, 0.5, 2.0])
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    scaled = data[:, 1:].reshape(240, 2, 3).transpose(1, 0, 2)
    np.testing.assert_allclose(scaled * Z[:, None, :], H, rtol=1e-8)


@pytest.mark.parametrize(
    "extra",
    [
        ["--out", "x.txt"],
        ["--out", "x.csv", "--k", "0"],
        ["--out", "x.csv", "--times", "1,abc"],
        ["--out", "x.csv", "--times", "0"],
        ["--out", "x.csv", "--auto", "0"],
        ["--out", "x.csv", "--bundle", "012"],
        ["--out", "x.csv", "--k", "10", "--auto", "3", "--time-index", "7"],
        ["--out", "x.csv", "--times", "1", "--auto", "3"],
        ["--out", "x.csv", "--k", "10", "--ply", "x.obj"],
        ["--out", "x.csv", "--k", "10", "--ply-bundle", "11", "--bundle", "00"],
    ],
)
def test_bad_options_exit_1(torus_off, tmp_path, capsys, extra):
    extra = [str(tmp_path / e) if e.startswith("x.") else e for e in extra]
    rc = main(["hks", str(torus_off)] + extra)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1
    assert err[-1].startswith("error: ") and "Traceback" not in "".join(err)


def test_missing_mesh_exit_1(tmp_path, capsys):
    assert main(["hks", str(tmp_path / "none.off"), "--out", str(tmp_path / "a.csv")]) == 1
    assert capsys.readouterr().err.startswith("error: ")


def test_kitten_end_to_end(tmp_path, capsys):
    mesh = shared_mesh("kitten.off")
    npz, ply = tmp_path / "k.npz", tmp_path / "k.ply"
    rc = main(
        [
            "hks",
            str(mesh),
            "--k",
            "60",
            "--auto",
            "8",
            "--out",
            str(npz),
            "--ply",
            str(ply),
            "--ply-bundle",
            "10",
        ]
    )
    assert rc == 0
    with np.load(npz, allow_pickle=False) as z:
        H, t = z["hks"], z["times"]
    assert H.shape == (4, 10000, 8) and np.all(np.diff(t) > 0)
    assert np.all(H[0, :, -1] >= H[1:, :, -1])  # trivial dominates at the longest time
    V, _ = igl.read_triangle_mesh(str(ply))
    assert V.shape == (10000, 3)
    assert "beta 2" in capsys.readouterr().err
