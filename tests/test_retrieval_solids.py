"""Indexes of tetrahedral solids: index, query and evaluate on solids alone and mixed with
surfaces, a broken solid in a batch, indexes written before solids, and ``--tetrahedralize``.

References: the class labels of generated solids (solid tori of two radius ratios, boxes of
two shapes, each class twice at another scale and resolution), the boxes' closed-form Neumann
spectra π² (l²/a² + m²/b² + n²/c²), the cells' volumes summed with numpy, and the scaling law
λ → λ/s², V → s³V, under which the solid's normalization λ·V^{2/3} does not change.
"""

from __future__ import annotations

import importlib.util
import json
from itertools import permutations
from pathlib import Path

import igl
import meshio
import numpy as np
import pyarrow.parquet as pq
import pytest

from bundledna.cli import main
from descriptors.bundles.solid_solve import solid_bundle_spectra
from descriptors.bundles.solve import bundle_spectra
from descriptors.signatures.shape_dna import DescriptorMismatch, distance, shape_dna
from descriptors.surfaces.solids import solid_torus
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from retrieval.evaluate import evaluate_index
from retrieval.indexing import build_index
from retrieval.search import QueryError, ShapeIndex
from retrieval.store import ADDED_COLUMNS, IndexParams, IndexStore
from tests.conftest import shared_mesh

K = 6


def box(sides, cells) -> tuple[np.ndarray, np.ndarray]:
    """The box [0, a] × [0, b] × [0, c] cut into grid cells of six tetrahedra each."""
    n = np.asarray(cells)
    grid = np.stack(np.meshgrid(*[np.arange(k + 1) for k in n], indexing="ij"), -1)
    V = grid.reshape(-1, 3) * (np.asarray(sides, float) / n)
    index = np.arange(len(V)).reshape(*(n + 1))
    base = np.stack(np.meshgrid(*[np.arange(k) for k in n], indexing="ij"), -1).reshape(-1, 3)
    T = []
    for perm in permutations(range(3)):  # the six cells along each grid cell's diagonal
        corners = [base]
        for axis in perm:
            corners.append(corners[-1] + np.eye(3, dtype=int)[axis])
        T.append(np.stack([index[tuple(c.T)] for c in corners], axis=1))
    T = np.concatenate(T)
    left = _signed_volumes(V, T) < 0
    T[left] = T[left][:, [0, 1, 3, 2]]
    return V, T


def _signed_volumes(V, T):
    a, b, c, d = (V[T[:, i]] for i in range(4))
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6


def box_neumann(sides, k: int) -> np.ndarray:
    m = np.arange(8)
    g = np.stack(np.meshgrid(m, m, m, indexing="ij"), -1).reshape(-1, 3)
    return np.sort(np.pi**2 * ((g / np.asarray(sides)) ** 2).sum(axis=1))[:k]


def _write(path: Path, V, T) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fmt = {".msh": "gmsh22", ".ele": "tetgen"}.get(path.suffix)
    meshio.write(str(path), meshio.Mesh(V, [("tetra", T)]), file_format=fmt)
    return path


def make_solids(root: Path, broken: bool = True) -> Path:
    """Four classes of two solids, each in another format, scale and resolution."""
    for name, r in (("thin", 0.3), ("fat", 0.55)):
        for (slices, scale), ext in zip(((12, 1.0), (15, 1.6)), (".msh", ".mesh"), strict=True):
            V, T = solid_torus(1.0, r, slices, 2)
            _write(root / name / f"s{slices}{ext}", V * scale, T)
    for name, sides in (("cube", (1.0, 1.0, 1.0)), ("slab", (1.0, 1.0, 2.5))):
        for (scale, n), ext in zip(((1.0, 3), (1.5, 4)), (".vtu", ".ele"), strict=True):
            cells = np.maximum(1, np.round(n * np.asarray(sides))).astype(int)
            V, T = box(sides, cells)
            _write(root / name / f"b{n}{ext}", V * scale, T)
    if broken:
        (root / "thin" / "broken.msh").write_text(
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0\n"
        )
    return root


def add_surfaces(root: Path) -> Path:
    for name, r in (("thin", 0.3), ("fat", 0.55)):
        for i, nu in enumerate((18, 22)):
            V, F = torus_of_revolution(1.0, r, nu, 8)
            (root / name).mkdir(parents=True, exist_ok=True)
            igl.write_triangle_mesh(str(root / name / f"surface{i}.obj"), V, F)
    return root


@pytest.fixture(scope="module")
def solids(tmp_path_factory):
    return make_solids(tmp_path_factory.mktemp("solids"))


@pytest.fixture(scope="module")
def solid_index(solids, tmp_path_factory):
    out = tmp_path_factory.mktemp("index") / "idx"
    summary = build_index(solids, out, IndexParams(descriptor="multi", k=K))
    return out, summary


def test_a_dataset_of_solids_is_indexed_and_the_broken_one_is_a_failure(solids, solid_index):
    out, s = solid_index
    assert (s.indexed, s.failed) == (8, 1)
    assert s.failures[0][0] == "thin/broken.msh" and "MeshError" in s.failures[0][1]
    shapes, spectra, _ = IndexStore(out).read()
    assert set(shapes["kind"]) == {"solid"}
    # a TetGen pair is one shape, listed by its .ele
    assert sum(i.endswith((".ele", ".node")) for i in shapes["id"]) == 2
    for row in shapes.itertuples():
        torus = row.label in ("thin", "fat")
        assert row.beta == (1 if torus else 0) and row.bundles == 2**row.beta
        assert row.boundary_components == 1
        assert np.isnan(row.faces) and np.isnan(row.boundary_loops) and np.isnan(row.genus)
        mesh = meshio.read(row.path)
        V, T = mesh.points, mesh.cells_dict["tetra"]
        assert row.tetrahedra == len(T) and row.vertices == len(V)
        np.testing.assert_allclose(row.volume, np.abs(_signed_volumes(V, T)).sum(), rtol=1e-12)
        assert len(row.descriptor) == K * 2**row.beta and len(row.descriptor_trivial) == K


def test_a_box_solid_has_its_closed_form_spectrum(solid_index):
    out, _ = solid_index
    shapes, spectra, _ = IndexStore(out).read()
    row = shapes.set_index("id").loc["cube/b4.ele"]
    lam = spectra[spectra["shape"] == "cube/b4.ele"].sort_values("i")["eigenvalue"].to_numpy()
    exact = box_neumann((1.5, 1.5, 1.5), K + 1)
    assert abs(lam[0]) < 1e-8
    # P1 on 4 cells a side: λ₁ within 7 %, the rest within 25 % (an O(h²) error, λh² ≲ 4)
    np.testing.assert_allclose(lam[1:4], exact[1:4], rtol=0.07)
    np.testing.assert_allclose(lam[1:], exact[1:], rtol=0.25)
    # the descriptor is λ·V^(2/3): the same numbers as the unit cube's exact spectrum's
    np.testing.assert_allclose(row.descriptor_trivial, exact[1:] * row.volume ** (2 / 3), rtol=0.25)


def test_scaled_copies_have_the_same_descriptor(tmp_path):
    V, T = solid_torus(1.0, 0.4, 10, 1)
    _write(tmp_path / "a" / "one.vtu", V, T)
    _write(tmp_path / "a" / "big.vtu", 2.3 * V, T)
    for normalization in ("area", "weyl"):
        out = tmp_path / f"idx-{normalization}"
        build_index(tmp_path / "a", out, IndexParams(k=K, normalization=normalization))
        d = IndexStore(out).read_table("shapes").set_index("id")["descriptor_trivial"]
        np.testing.assert_allclose(d["big.vtu"], d["one.vtu"], rtol=1e-8)


@pytest.mark.parametrize("descriptor", ["multi", "trivial"])
def test_queries_retrieve_the_class_of_a_solid(solids, solid_index, descriptor):
    out, _ = solid_index
    index = ShapeIndex.load(out, descriptor=descriptor)
    for row in index.shapes_.itertuples():
        table = index.query(row.path, top=2)
        assert table.attrs["kind"] == "solid" and table.attrs["beta"] == row.beta
        assert table["id"].iloc[0] == row.id  # itself
        assert table["label"].iloc[1] == row.label, (descriptor, row.id)
    ev = evaluate_index(index)
    assert ev.metrics["NN"] == 1.0 and ev.metrics["mAP"] == 1.0 and ev.classes == 4


def test_query_and_evaluate_commands_on_solids(solids, solid_index, tmp_path, capsys):
    out, _ = solid_index
    hits = tmp_path / "hits.json"
    query = solids / "fat" / "s15.mesh"
    assert main(["query", str(out), str(query), "--top", "3", "--json", str(hits)]) == 0
    doc = json.loads(hits.read_text())
    assert doc["descriptor"]["kind"] == "solid" and doc["note"] is None
    assert [r["label"] for r in doc["results"][:2]] == ["fat", "fat"]
    assert all(r["kind"] == "solid" for r in doc["results"])
    assert "(solid, beta 1)" in capsys.readouterr().err
    assert main(["evaluate", str(out), "--json", str(tmp_path / "ev.json")]) == 0
    ev = json.loads((tmp_path / "ev.json").read_text())
    assert ev["metrics"]["NN"] == 1.0 and ev["note"] is None
    assert ev["descriptor"]["kinds"] == {"solid": 8}
    capsys.readouterr()
    # options that do not apply to a solid query: one line, exit 1
    for extra, message in (
        (["--weld"], "welding applies to triangle meshes"),
        (["--tetrahedralize"], "nothing to tetrahedralize"),
    ):
        assert main(["query", str(out), str(query), *extra]) == 1
        err = capsys.readouterr().err.strip().splitlines()
        assert err[-1].startswith("error:") and message in err[-1]
    # a surface is not compared with solids
    surface = tmp_path / "ring.obj"
    igl.write_triangle_mesh(str(surface), *torus_of_revolution(1.0, 0.3, 18, 8))
    assert main(["query", str(out), str(surface)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error:") and "holds no surfaces (8 solids)" in err[-1]


def test_a_mixed_dataset_ranks_surfaces_and_solids_apart(tmp_path, capsys):
    ds = add_surfaces(make_solids(tmp_path / "ds", broken=False))
    out = tmp_path / "idx"
    summary = build_index(ds, out, IndexParams(descriptor="multi", k=K))
    assert (summary.indexed, summary.failed) == (12, 0)
    index = ShapeIndex.load(out)
    assert index.kind_counts() == {"solid": 8, "surface": 4}
    shapes = IndexStore(out).read_table("shapes").set_index("id")
    assert shapes.loc["thin/surface0.obj", "kind"] == "surface"
    assert np.isnan(shapes.loc["thin/surface0.obj", "volume"])
    # a solid torus and a torus surface share label and β: still never ranked together
    for query, kind, other in (
        (ds / "thin" / "s12.msh", "solid", "4 surface(s)"),
        (ds / "thin" / "surface0.obj", "surface", "8 solid(s)"),
    ):
        doc = index.query_document(query, top=20)
        assert doc["descriptor"]["kind"] == kind
        assert {r["kind"] for r in doc["results"]} == {kind}
        assert len(doc["results"]) == index.kind_counts()[kind]
        assert doc["note"].startswith(other) and "not compared" in doc["note"]
        assert doc["results"][1]["label"] == "thin"
    ev = evaluate_index(index)
    assert "thin (solid)" in ev.per_class and "thin (surface)" in ev.per_class
    assert ev.queries == 12 and ev.metrics["NN"] == 1.0
    assert main(["evaluate", str(out), "--json", str(tmp_path / "ev.json")]) == 0
    doc = json.loads((tmp_path / "ev.json").read_text())
    assert "ranked apart" in doc["note"] and "ranked apart" in capsys.readouterr().err
    # the descriptors themselves refuse to be compared
    a = shape_dna(solid_bundle_spectra(*solid_torus(1.0, 0.3, 10, 1), k=K + 1, workers=1))
    b = shape_dna(bundle_spectra(*torus_of_revolution(1.0, 0.3, 18, 8), k=K + 1, workers=1))
    with pytest.raises(DescriptorMismatch, match="solid's descriptor cannot be compared"):
        distance(a, b)


def test_an_index_written_before_solids_reads_as_surfaces(tmp_path):
    ds = tmp_path / "ds"
    (ds / "ring").mkdir(parents=True)
    for i, r in enumerate((0.3, 0.35)):
        igl.write_triangle_mesh(str(ds / "ring" / f"t{i}.obj"), *torus_of_revolution(1, r, 18, 8))
    out = tmp_path / "idx"
    build_index(ds, out, IndexParams(k=K))
    path = out / "shapes.parquet"
    old = pq.read_table(path).drop_columns(list(ADDED_COLUMNS["shapes"]))
    pq.write_table(old, path)
    manifest = json.loads((out / "manifest.json").read_text())
    del manifest["params"]["tetrahedralize"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    index = ShapeIndex.load(out)
    assert list(index.shapes_["kind"]) == ["surface", "surface"]
    assert index.query(ds / "ring" / "t1.obj", top=1)["id"].iloc[0] == "ring/t1.obj"
    # the next run keeps every row (same parameters) and writes the new columns
    s = build_index(ds, out, IndexParams(k=K))
    assert (s.computed, s.cached) == (0, 2)
    assert list(IndexStore(out).read_table("shapes")["kind"]) == ["surface", "surface"]
    assert "kind" in pq.read_schema(path).names
    # a table with some but not all of the new columns is damaged, not old
    pq.write_table(pq.read_table(path).drop_columns(["volume"]), path)
    with pytest.raises(ValueError, match=r"missing column\(s\) volume"):
        ShapeIndex.load(out)


def test_a_query_of_the_wrong_kind_is_refused(tmp_path):
    index = ShapeIndex(metric="log").fit([np.arange(1.0, 7.0)] * 3, kind=["solid"] * 3)
    with pytest.raises(QueryError, match="holds no surfaces"):
        index.rank(np.arange(1.0, 7.0), kind="surface")
    assert sorted(index.rank(np.arange(1.0, 7.0), kind="solid").indices) == [0, 1, 2]


@pytest.mark.skipif(importlib.util.find_spec("wildmeshing") is None, reason="no wildmeshing")
def test_index_tetrahedralize_turns_closed_surfaces_into_solids(tmp_path, capsys):
    ds = tmp_path / "ds"
    (ds / "ring").mkdir(parents=True)
    (ds / "ring" / "torus.obj").write_bytes(shared_mesh("torus.obj").read_bytes())
    # an open surface (a square) has nothing to fill: it stays a surface, with a note
    g = np.linspace(0, 1, 7)
    X, Y = np.meshgrid(g, g, indexing="ij")
    V = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    q = np.arange(49).reshape(7, 7)[:-1, :-1].ravel()
    F = np.vstack([np.column_stack([q, q + 7, q + 8]), np.column_stack([q, q + 8, q + 1])])
    (ds / "flat").mkdir()
    igl.write_triangle_mesh(str(ds / "flat" / "square.obj"), V, F)
    out = tmp_path / "idx"
    args = ["index", str(ds), "--out", str(out), "--k", str(K), "--descriptor", "multi"]
    assert main(args + ["--tetrahedralize", "0.1", "--no-progress"]) == 0
    capsys.readouterr()
    shapes = IndexStore(out).read_table("shapes").set_index("id")
    torus = shapes.loc["ring/torus.obj"]
    assert torus["kind"] == "solid" and torus["beta"] == 1 and torus["bundles"] == 2
    assert torus["boundary_components"] == 1 and torus["tetrahedra"] > 0
    assert "tetrahedralized (edge 0.1)" in torus["note"]
    square = shapes.loc["flat/square.obj"]
    assert square["kind"] == "surface" and "not tetrahedralized" in square["note"]
    assert IndexStore(out).params().tetrahedralize == 0.1


@pytest.mark.skipif(importlib.util.find_spec("wildmeshing") is None, reason="no wildmeshing")
def test_query_tetrahedralize_compares_the_filled_surface_with_the_solids(
    solid_index, tmp_path, capsys
):
    out, _ = solid_index
    ball = tmp_path / "ball.obj"
    igl.write_triangle_mesh(str(ball), *sphere(2))
    hits = tmp_path / "hits.json"
    args = ["query", str(out), str(ball), "--top", "4", "--json", str(hits)]
    assert main(args + ["--tetrahedralize", "0.15"]) == 0
    doc = json.loads(hits.read_text())
    assert doc["descriptor"]["kind"] == "solid" and doc["descriptor"]["beta"] == 0
    # λ₁·V^(2/3) of a ball is 2.0816² (4π/3)^(2/3) = 11.3, of a cube π² = 9.9, of the slab
    # 1.58 · 6.25^(1/3) = 2.9: the cubes are its nearest solids
    assert [r["label"] for r in doc["results"][:2]] == ["cube", "cube"]
    capsys.readouterr()
    # without --tetrahedralize the surface finds no surfaces to be compared with
    assert main(args) == 1
    assert "holds no surfaces" in capsys.readouterr().err
