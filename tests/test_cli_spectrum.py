"""`bundledna spectrum` end to end: the JSON contract and the exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bundledna.cli import main
from tests.conftest import shared_mesh, torus_mesh_file


@pytest.fixture
def torus_file(tmp_path):
    return torus_mesh_file(tmp_path, 30, 12)


def check_contract(doc, k, beta, n_bundles):
    assert set(doc) >= {"mesh", "order", "k", "boundary_condition", "generators", "bundles"}
    assert set(doc["mesh"]) >= {
        "path",
        "vertices",
        "faces",
        "components",
        "boundary_loops",
        "euler_characteristic",
        "orientable",
        "genus",
        "beta",
        "area",
    }
    assert doc["mesh"]["beta"] == beta and doc["k"] == k
    assert len(doc["generators"]) == beta
    for g in doc["generators"]:
        assert set(g) >= {"index", "kind", "vertices"} and g["kind"] in ("loop", "path")
    assert len(doc["bundles"]) == n_bundles
    for b in doc["bundles"]:
        lam = b["eigenvalues"]
        assert len(b["chi"]) == beta and len(lam) == k and lam == sorted(lam)
        assert b["trivial"] == ("1" not in b["chi"])


def test_spectrum_json_contract(torus_file, tmp_path, capsys):
    out = tmp_path / "out.json"
    assert main(["spectrum", str(torus_file), "--k", "8", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    check_contract(doc, 8, 2, 4)
    assert doc["mesh"]["genus"] == 1 and doc["order"] == 1
    assert capsys.readouterr().out == ""  # results only in the file, progress on stderr


def test_spectrum_selected_bundles_to_stdout(torus_file, capsys):
    assert main(["spectrum", str(torus_file), "--k", "5", "--bundles", "trivial,11"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [b["chi"] for b in doc["bundles"]] == ["00", "11"]


def test_kitten_order_2(tmp_path):
    out = tmp_path / "kitten.json"
    mesh = shared_mesh("kitten.off")
    assert main(["spectrum", str(mesh), "--k", "30", "--order", "2", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    check_contract(doc, 30, 2, 4)
    assert max(max(b["residuals"]) for b in doc["bundles"]) < 1e-8


@pytest.mark.parametrize(
    "args, message",
    [
        (["--k", "0"], "--k must be positive"),
        (["--bundles", "1"], "expected a string of 2 characters"),
        (["--bc", "robin"], "unknown boundary condition"),
        (["--order", "4"], "invalid choice"),
        (["--k", "100000"], "degrees of freedom"),
    ],
)
def test_user_errors_exit_1_with_one_line(torus_file, capsys, args, message):
    assert main(["spectrum", str(torus_file), *args]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: ") and message in err[-1]
    assert not any("Traceback" in line for line in err)


def test_bad_files_exit_1(tmp_path, capsys):
    assert main(["spectrum", str(tmp_path / "nope.obj")]) == 1
    (tmp_path / "bad.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n")
    assert main(["spectrum", str(tmp_path / "bad.off")]) == 1
    err = capsys.readouterr().err
    assert "no such file" in err and "error:" in err


def test_wallplate_all_refused_with_advice(capsys):
    assert main(["spectrum", str(shared_mesh("wallplate.obj")), "--k", "3"]) == 1
    err = capsys.readouterr().err
    assert "beta = 48" in err and "choose bundles explicitly" in err


def test_process_exit_code(torus_file):
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "bundledna.cli", "spectrum", str(torus_file), "--k", "0"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1 and r.stderr.startswith("error:") and r.stdout == ""
    assert np.isfinite(1.0)


def test_json_to_a_device_writes_in_place(torus_file, tmp_path):
    import os
    import stat

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    import threading

    got = {}
    reader = threading.Thread(target=lambda: got.setdefault("text", fifo.read_text()))
    reader.start()
    assert main(["spectrum", str(torus_file), "--k", "3", "--json", str(fifo)]) == 0
    reader.join(timeout=30)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # still a pipe, not replaced by a file
    assert json.loads(got["text"])["k"] == 3


def test_interrupted_extension_import_is_an_interrupt(torus_file, monkeypatch, capsys):
    # Ctrl-C during a pybind11 module's import surfaces as ImportError("initialization
    # failed") raised from the KeyboardInterrupt: still an interruption, exit 130
    import bundledna.commands.spectrum as command

    def run(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc

    monkeypatch.setattr(command, "run", run)
    assert main(["spectrum", str(torus_file)]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["error: interrupted"]
