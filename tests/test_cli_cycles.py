"""``bundledna cycles`` end to end: JSON contract, OBJ polylines, errors."""

from __future__ import annotations

import json

import igl
import numpy as np
import pytest
from conftest import shared_mesh

from bundledna.cli import main
from descriptors.signatures.geometry_aware import independent_subset
from descriptors.surfaces.torus_of_revolution import torus_of_revolution


def _check_doc(doc, beta):
    assert set(doc) >= {"mesh", "generators", "bundles", "selected"}
    assert doc["mesh"]["beta"] == beta and isinstance(doc["mesh"]["vertices"], int)
    assert [g["index"] for g in doc["generators"]] == list(range(beta))
    assert all(
        g["kind"] in ("loop", "path") and isinstance(g["vertices"], list) for g in doc["generators"]
    )
    for b in doc["bundles"]:
        assert isinstance(b["chi"], str) and len(b["chi"]) == beta
        assert isinstance(b["eigenvalue"], float) and b["eigenvalue"] > 0
        assert isinstance(b["length"], float) and b["length"] > 0
        assert b["class"] == b["chi"]
        total = 0.0
        for c in b["components"]:
            assert isinstance(c["closed"], bool) and c["length"] > 0
            pts, edges = np.array(c["points"]), np.array(c["edges"])
            assert pts.shape[1] == 3 and edges.shape == (len(pts), 2)
            total += c["length"]
        assert total == pytest.approx(b["length"])
    sel = doc["selected"]
    assert len(sel) == beta and len(set(sel)) == beta
    classes = [np.array([int(ch) for ch in doc["bundles"][i]["class"]]) for i in sel]
    assert len(independent_subset(classes, range(beta))) == beta
    lengths = [doc["bundles"][i]["length"] for i in sel]
    assert lengths == sorted(lengths)


def _check_obj(path, doc):
    v, lines = 0, []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            assert len(line.split()) == 4
            v += 1
        elif line.startswith("l "):
            lines.append([int(t) for t in line.split()[1:]])
    n_comp = sum(len(b["components"]) for b in doc["bundles"])
    assert len(lines) == n_comp
    assert v == sum(len(c["points"]) for b in doc["bundles"] for c in b["components"])
    assert all(1 <= i <= v for ln in lines for i in ln)


def _run(tmp_path, mesh, *extra):
    out, obj = tmp_path / "c.json", tmp_path / "c.obj"
    rc = main(["cycles", str(mesh), "--out", str(out), "--obj", str(obj), *extra])
    assert rc == 0
    doc = json.loads(out.read_text())
    _check_obj(obj, doc)
    return doc


def test_cycles_torus(tmp_path, capsys):
    V, F = torus_of_revolution(1.0, 0.4, 40, 16)
    mesh = tmp_path / "torus.obj"
    igl.write_triangle_mesh(str(mesh), V, F)
    doc = _run(tmp_path, mesh)
    _check_doc(doc, 2)
    assert len(doc["bundles"]) == 3
    err = capsys.readouterr().err
    assert "selected basis" in err and "chi=" in err
    # P1: every point lies on its mesh edge
    for b in doc["bundles"]:
        for c in b["components"]:
            e = np.array(c["edges"])
            a, z = V[e[:, 0]], V[e[:, 1]]
            p = np.array(c["points"])
            cross = np.linalg.norm(np.cross(p - a, z - a), axis=1)
            assert cross.max() < 1e-9


def test_cycles_torus_p2_and_explicit_bundles(tmp_path):
    V, F = torus_of_revolution(1.0, 0.4, 30, 12)
    mesh = tmp_path / "torus.off"
    igl.write_triangle_mesh(str(mesh), V, F)
    doc = _run(tmp_path, mesh, "--order", "2", "--bundles", "10,01")
    assert [b["chi"] for b in doc["bundles"]] == ["10", "01"]
    _check_doc(doc, 2)


def test_cycles_errors(tmp_path, capsys):
    V, F = torus_of_revolution(1.0, 0.4, 12, 6)
    mesh = tmp_path / "t.obj"
    igl.write_triangle_mesh(str(mesh), V, F)
    assert main(["cycles", str(mesh), "--bundles", "00"]) == 1
    assert main(["cycles", str(mesh), "--bundles", "1"]) == 1
    assert main(["cycles", str(tmp_path / "missing.obj")]) == 1
    err = capsys.readouterr().err
    assert err.count("error:") == 3 and "Traceback" not in err


def test_cycles_kitten(tmp_path):
    doc = _run(tmp_path, shared_mesh("kitten.off"))
    _check_doc(doc, 2)


def test_cycles_fertility_capped(tmp_path):
    """End to end on fertility with the 8 single-generator bundles (--max-bundles 8)."""
    doc = _run(tmp_path, shared_mesh("fertility.obj"), "--max-bundles", "8")
    assert len(doc["bundles"]) == 8
    _check_doc(doc, 8)
