"""`bundledna index --descriptor connection`, then `query` and `evaluate`, through the CLI.

The dataset: three classes of deformed spheres (β = 0: trivial, TM, L_1, L_2 blocks), two tori
of revolution (β = 2: trivial and TM blocks only), a Möbius band, which carries no complex line
bundle, and a solid torus, which is no surface: both must become failure records without
stopping the batch. The stored values
are checked against the library's descriptor computed anew, and the sphere blocks against the
closed forms of the unit sphere.
"""

from __future__ import annotations

import json

import igl
import meshio
import numpy as np
import pandas as pd
import pytest

from bundledna.cli import main
from descriptors.bundles.problem import prepare
from descriptors.mesh.readers import read_mesh
from descriptors.signatures.connection_dna import connection_descriptor
from descriptors.surfaces.perturbations import bend, rigid_motion, scale
from descriptors.surfaces.solids import solid_torus
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from retrieval.search import QueryError, ShapeIndex
from tests.connection_reference import moebius_band, rel_err, sphere_eigenvalues

K = 6


def _peanut(P: np.ndarray) -> np.ndarray:
    waist = 1 - 0.25 * np.exp(-((P[:, 0] / 0.3) ** 2))
    return P * np.column_stack([np.ones(len(P)), waist, waist]) * np.array([1.3, 0.8, 0.8])


def _bump(P: np.ndarray) -> np.ndarray:
    r = 1 + 0.25 * np.exp(-np.sum((P - np.array([0.0, 0.0, 1.0])) ** 2, axis=1) / 0.08)
    return P * r[:, None] * np.array([1.0, 0.8, 0.6])


# three classes of genus-0 shapes, each a map of the unit icosphere
CLASSES = {"ellipsoid": lambda P: P * np.array([1.0, 0.8, 0.6]), "peanut": _peanut, "bump": _bump}


def _write_genus0_classes(data) -> None:
    """Three members per class: the shape, moved and scaled, and slightly bent."""
    P, F = sphere(3)
    for cls, shape in CLASSES.items():
        V = shape(P)
        members = (V, scale(rigid_motion(V, seed=1), 1.3), bend(V, 0.3, axis=0, normal=2))
        for j, W in enumerate(members):
            _write(data / cls / f"{cls}_{j}.off", W, F)


def _write(path, V, F) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    igl.write_triangle_mesh(str(path), np.ascontiguousarray(V), np.ascontiguousarray(F))


@pytest.fixture(scope="module")
def indexed(tmp_path_factory):
    root = tmp_path_factory.mktemp("connection_index")
    data = root / "data"
    _write_genus0_classes(data)  # the folder's subfolders are the labels
    for j, (nu, nv) in enumerate(((30, 12), (34, 14))):
        _write(data / "torus" / f"torus_{j}.off", *torus_of_revolution(1.0, 0.4, nu, nv))
    _write(data / "band" / "moebius.off", *moebius_band())
    V, T = solid_torus(1.0, 0.4, 8, 1)
    (data / "solid").mkdir()
    meshio.write(str(data / "solid" / "ring.vtu"), meshio.Mesh(V, [("tetra", T)]))
    index = root / "index"
    summary = root / "summary.json"
    args = ["index", str(data), "--out", str(index), "--descriptor", "connection"]
    code = main([*args, "--k", str(K), "--no-progress", "--json", str(summary)])
    return root, data, index, code, json.loads(summary.read_text())


def test_non_orientable_shape_and_solid_are_failure_records_not_a_stop(indexed):
    _, _, index, code, summary = indexed
    assert code == 0
    assert (summary["indexed"], summary["failed"]) == (11, 2)
    failures = pd.read_parquet(index / "failures.parquet").set_index("id")["error"]
    assert sorted(failures.index) == ["band/moebius.off", "solid/ring.vtu"]
    err = failures["band/moebius.off"]
    assert err.startswith("BundleDegreeError") and "orientable" in err
    assert "defined on surfaces" in failures["solid/ring.vtu"]


def test_descriptor_layout_is_as_documented(indexed):
    _, data, index, _, _ = indexed
    shapes = pd.read_parquet(index / "shapes.parquet").set_index("id")
    assert set(shapes["form"]) == {"connection-t1-d1,2"}
    lengths = shapes["descriptor"].map(len)
    beta = shapes["beta"]
    # 4k values on β = 0 (trivial, T1, L1, L2), 2k on β ≥ 1 (trivial, T1)
    assert (lengths[beta == 0] == 4 * K).all() and len(lengths[beta == 0]) == 9
    assert (lengths[beta == 2] == 2 * K).all() and len(lengths[beta == 2]) == 2
    assert shapes.loc[beta == 2, "note"].str.contains("L1, L2 left out").all()
    assert shapes.loc[beta == 0, "note"].isna().all()
    assert (shapes["bundles"] == np.where(beta == 0, 4, 2)).all()
    for sid, row in shapes.iterrows():
        assert np.array_equal(row["descriptor"][:K], row["descriptor_trivial"]), sid
    # the stored values are the library's descriptor of the file, computed anew
    sid = "peanut/peanut_2.off"
    want = connection_descriptor(prepare(*read_mesh(data / sid)), K).values
    assert np.allclose(shapes.loc[sid, "descriptor"], want, rtol=1e-7)
    spectra = pd.read_parquet(index / "spectra.parquet")
    chis = spectra.groupby("shape")["chi"].agg(lambda c: sorted(set(c)))
    assert chis[sid] == ["", "L1", "L2", "T1"] and chis["torus/torus_0.off"] == ["00", "T1"]


def test_every_shape_retrieves_itself_first_and_evaluate_runs(indexed, capsys):
    root, data, index, _, _ = indexed
    capsys.readouterr()
    for sid in ("bump/bump_2.off", "torus/torus_1.off"):
        out = root / "query.json"
        assert main(["query", str(index), str(data / sid), "--top", "4", "--json", str(out)]) == 0
        doc = json.loads(out.read_text())
        first = doc["results"][0]
        assert first["id"] == sid and first["distance"] < 1e-5
        assert doc["descriptor"]["index_descriptor"] == "connection"
        assert doc["descriptor"]["form"] == "connection"
    # a torus's other-β results are ranked by the trivial and tangent blocks (2k values)
    others = [r for r in doc["results"] if not r["same_beta"]]
    assert others and all(r["beta"] == 0 for r in others)
    ev = root / "evaluate.json"
    assert main(["evaluate", str(index), "--json", str(ev)]) == 0
    doc = json.loads(ev.read_text())
    assert doc["metrics"]["NN"] >= 0.7  # 11 queries, 4 classes: chance is about 0.2
    assert doc["descriptor"]["index_descriptor"] == "connection"
    assert "mAP" in capsys.readouterr().err


def test_sphere_blocks_are_the_closed_forms(tmp_path, capsys):
    # the 642-vertex icosphere: l(l+1), l(l+1) − 1, l(l+1) − 1/4, l(l+1) − 1 times area 4π
    _write(tmp_path / "d" / "sphere" / "s.off", *sphere(3))
    _write(tmp_path / "d" / "sphere" / "s2.off", 2.0 * sphere(3)[0], sphere(3)[1])
    index = tmp_path / "i"
    assert (
        main(
            ["index", str(tmp_path / "d"), "--out", str(index), "--k", "5"]
            + ["--descriptor", "connection", "--no-progress"]
        )
        == 0
    )
    shapes = pd.read_parquet(index / "shapes.parquet").set_index("id")
    got = np.vstack(shapes["descriptor"].to_list()).reshape(2, 4, 5) / (4 * np.pi)
    ref = [
        sphere_eigenvalues(0, 6)[1:],
        sphere_eigenvalues(2, 5),
        sphere_eigenvalues(1, 5),
        sphere_eigenvalues(2, 5),
    ]
    for block, want in zip(got[0], ref, strict=True):
        assert rel_err(block, want) < 0.04
    assert np.allclose(got[0], got[1], rtol=1e-8)  # area normalization: radius 2 is the same


def test_mismatches_are_one_line_errors(indexed, tmp_path, capsys):
    root, data, index, _, _ = indexed
    mesh = str(data / "torus" / "torus_0.off")
    capsys.readouterr()
    # a stored descriptor the index does not hold
    assert main(["query", str(index), mesh, "--descriptor", "multi"]) == 1
    err = capsys.readouterr().err
    assert "indexed with --descriptor connection" in err and err.count("\n") == 1
    # a query the descriptor does not exist for
    assert main(["query", str(index), str(data / "band" / "moebius.off")]) == 1
    assert "orientable" in capsys.readouterr().err
    # the same folder with other parameters
    args = ["index", str(data), "--out", str(index), "--no-progress"]
    assert main(args) == 1
    assert "descriptor 'connection' (index) vs 'trivial'" in capsys.readouterr().err
    # the connection descriptor is a surface descriptor
    args = ["index", str(data), "--out", str(tmp_path / "t"), "--descriptor", "connection"]
    assert main([*args, "--tetrahedralize"]) == 1
    assert "tetrahedralize" in capsys.readouterr().err
    # the trivial block of a connection index is searchable; the converse is refused
    trivial = ShapeIndex.load(index, descriptor="trivial")
    assert trivial.query(mesh, top=1)["id"].tolist() == ["torus/torus_0.off"]
    trivial_index = tmp_path / "trivial"
    assert (
        main(["index", str(data), "--out", str(trivial_index), "--k", "3"] + ["--no-progress"]) == 0
    )
    with pytest.raises(QueryError, match="needs an index built with --descriptor connection"):
        ShapeIndex.load(trivial_index, descriptor="connection")
