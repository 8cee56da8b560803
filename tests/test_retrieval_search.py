"""Queries: the β rule, kneighbors, the query/evaluate commands, rotated/remeshed copies."""

import json

import igl
import numpy as np
import pytest

from bundledna.cli import main
from descriptors.surfaces.perturbations import remesh, rigid_motion
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from retrieval.indexing import build_index
from retrieval.search import QueryError, ShapeIndex
from retrieval.store import IndexParams


def test_beta_rule_same_beta_first_then_trivial_block():
    # k = 2: beta-0 descriptors have 2 values, beta-1 (pooled, 2 * 2^1) have 4
    X = [[1.0, 2.0], [1.0, 2.1], [1.0, 2.0, 3.0, 4.0], [1.5, 2.0, 9.0, 9.0]]
    index = ShapeIndex(common_length=2).fit(X, beta=[0, 0, 1, 1])
    nb = index.rank([1.0, 2.0, 3.0, 4.1], beta=1)
    # same beta first, by the full descriptor: #2 (0.1) then #3 (|(.5,0,6,4.9)| = 7.76)
    # then beta 0 by the trivial block (1, 2): #0 (0) before #1 (0.1) - although #0 is
    # closer on the trivial block than #3, it ranks after every beta-1 shape
    assert list(nb.indices) == [2, 3, 0, 1]
    assert list(nb.same_beta) == [True, True, False, False]
    np.testing.assert_allclose(nb.distances, [0.1, np.sqrt(0.25 + 36 + 4.9**2), 0.0, 0.1])
    d, i = index.kneighbors([[1.0, 2.05]], n_neighbors=3, beta=[0])
    assert list(i[0]) == [0, 1, 2] or list(i[0]) == [1, 0, 2]
    np.testing.assert_allclose(d[0][:2], [0.05, 0.05])
    # a beta with no group: everything by the trivial block
    nb = index.rank([1.5, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], beta=2)
    assert nb.indices[0] == 3 and not nb.same_beta.any()
    with pytest.raises(QueryError, match="values"):
        index.rank([1.0, 2.0, 3.0], beta=1)


def test_log_metric_and_exclude():
    X = np.array([[1.0, 10.0], [1.0, 11.0], [2.0, 10.0]])
    index = ShapeIndex(metric="log", group_by_beta=False).fit(X)
    nb = index.rank(X[0], exclude=0)
    assert 0 not in nb.indices
    np.testing.assert_allclose(nb.distances, [np.log(11 / 10), np.log(2)])


def _write(path, V, F):
    path.parent.mkdir(parents=True, exist_ok=True)
    igl.write_triangle_mesh(str(path), V, F)


@pytest.fixture(scope="module")
def variants(tmp_path_factory):
    """Four classes (thin/fat tori, sphere, ellipsoid), two variants each; index built."""
    root = tmp_path_factory.mktemp("variants")
    ds = root / "ds"
    for name, r in (("a", 0.25), ("b", 0.28)):
        _write(ds / "thin" / f"{name}.obj", *torus_of_revolution(1.0, r, 32, 12))
    for name, r in (("a", 0.5), ("b", 0.55)):
        _write(ds / "fat" / f"{name}.obj", *torus_of_revolution(1.0, r, 32, 12))
    V, F = sphere(2)
    _write(ds / "round" / "a.obj", V, F)
    _write(ds / "round" / "b.obj", V * [1, 1, 1.1], F)
    _write(ds / "long" / "a.obj", V * [1, 1, 2.0], F)
    _write(ds / "long" / "b.obj", V * [1, 1, 2.3], F)
    idx = root / "idx"
    build_index(ds, idx, IndexParams(descriptor="multi", k=10))
    # query copies of thin/a: rigid motion, and an independent remesh (+ rigid motion)
    V, F = torus_of_revolution(1.0, 0.25, 32, 12)
    _write(root / "q" / "rotated.obj", rigid_motion(V, seed=1), F)
    V2, F2 = remesh(V, F, seed=2)
    _write(root / "q" / "remeshed.obj", rigid_motion(V2, seed=3), F2)
    return root


@pytest.mark.parametrize("copy", ["rotated", "remeshed"])
@pytest.mark.parametrize("descriptor", ["multi", "trivial"])
def test_copy_of_a_shape_is_found_first(variants, copy, descriptor):
    index = ShapeIndex.load(variants / "idx", descriptor=descriptor)
    table = index.query(variants / "q" / f"{copy}.obj", top=4)
    assert table["id"].iloc[0] == "thin/a.obj"
    assert list(table["rank"]) == [1, 2, 3, 4]
    if copy == "rotated":
        assert table["distance"].iloc[0] < 1e-6 * table["distance"].iloc[1]


def test_query_command_json(variants, tmp_path, capsys):
    out = tmp_path / "q.json"
    rc = main(
        [
            "query",
            str(variants / "idx"),
            str(variants / "q" / "remeshed.obj"),
            "--top",
            "8",
            "--json",
            str(out),
        ]
    )
    assert rc == 0
    doc = json.loads(out.read_text())
    assert set(doc) >= {"query", "descriptor", "results"}
    assert doc["descriptor"]["k"] == 10 and doc["descriptor"]["beta"] == 2
    assert doc["descriptor"]["metric"] == "log"  # the distance the retrieval study selects
    r = doc["results"]
    assert [x["rank"] for x in r] == list(range(1, 9))
    assert set(r[0]) >= {"rank", "id", "path", "label", "distance"}
    assert r[0]["id"] == "thin/a.obj" and r[0]["label"] == "thin"
    # the 4 tori (beta 2) come first, then the genus-0 shapes, marked as other beta
    assert [x["same_beta"] for x in r] == [True] * 4 + [False] * 4
    assert "thin/a.obj" in capsys.readouterr().err
    assert (
        main(["query", str(variants / "idx"), str(variants / "q" / "remeshed.obj"), "--top", "0"])
        == 1
    )


def test_evaluate_command_json_and_plot(variants, tmp_path):
    out, png = tmp_path / "e.json", tmp_path / "pr.png"
    rc = main(["evaluate", str(variants / "idx"), "--json", str(out), "--plot", str(png)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert set(doc) >= {"index", "descriptor", "shapes", "classes", "metrics", "per_class"}
    assert doc["shapes"] == 8 and doc["classes"] == 4
    assert set(doc["metrics"]) == {"NN", "FT", "ST", "E", "DCG", "mAP"}
    assert set(doc["per_class"]) == {"thin", "fat", "round", "long"}
    # each class is two slightly different shapes: their nearest neighbour is each other
    assert doc["metrics"]["NN"] == 1.0 and doc["metrics"]["mAP"] == 1.0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert doc["descriptor"]["metric"] == "log"
    eu = tmp_path / "eu.json"
    assert (
        main(["evaluate", str(variants / "idx"), "--metric", "euclidean", "--json", str(eu)]) == 0
    )
    assert json.loads(eu.read_text())["descriptor"]["metric"] == "euclidean"
    assert main(["evaluate", str(tmp_path / "nothing")]) == 1
