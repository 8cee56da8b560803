"""Welding coincident vertices: soups and seam-split meshes become the surface they describe."""

from __future__ import annotations

import json

import igl
import numpy as np
import pytest

from bundledna.cli import main
from descriptors.bundles.problem import load_mesh, prepare
from descriptors.bundles.solve import bundle_spectra, solve_bundles
from descriptors.mesh.errors import MeshError
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.weld import (
    DEFAULT_WELD_TOLERANCE,
    coincident_vertices,
    weld_tolerance,
    weld_vertices,
)
from descriptors.signatures.spectra_comparison import max_relative_difference
from descriptors.surfaces.perturbations import seam_split, soup
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from tests.conftest import DEFAULT_MESHES, shared_mesh

K = 12


@pytest.fixture(scope="module")
def kitten():
    V, F = load_mesh(shared_mesh("kitten.off"))
    return V, F, bundle_spectra(V, F, k=K)


def test_tolerance_parsing():
    assert weld_tolerance(None) is None and weld_tolerance(False) is None
    assert weld_tolerance(True) == DEFAULT_WELD_TOLERANCE
    assert weld_tolerance(0) == 0.0 and weld_tolerance("1e-4") == 1e-4
    for bad in (-1e-6, float("nan"), float("inf"), "abc", "", "-1", [1e-6]):
        with pytest.raises(ValueError, match="weld tolerance"):
            weld_tolerance(bad)


def test_two_triangles_of_a_soup_share_their_edge_again():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])
    w = weld_vertices(V, np.array([[0, 1, 2], [3, 4, 5]]))
    assert w.merged == 2 and w.collapsed == 0
    np.testing.assert_array_equal(w.F, [[0, 1, 2], [1, 3, 2]])
    np.testing.assert_array_equal(w.V, V[[0, 1, 2, 4]])


def test_near_copies_merge_into_the_lowest_numbered_vertex_and_collapsed_faces_go():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [1, 1e-9, 0], [5, 5, 5.0]])
    F = np.array([[0, 1, 2], [1, 3, 2], [4, 3, 2], [0, 1, 4]])  # vertex 5 is unreferenced
    w = weld_vertices(V, F)
    assert w.merged == 1 and w.collapsed == 1  # 4 -> 1: face [0, 1, 4] collapses
    np.testing.assert_array_equal(w.V, V[:4])  # the survivor keeps its exact position
    np.testing.assert_array_equal(w.F, [[0, 1, 2], [1, 3, 2], [1, 3, 2]])
    exact = weld_vertices(V, F, 0.0)  # exact duplicates only: 1e-9 apart is not one
    assert exact.merged == 0 and exact.collapsed == 0 and len(exact.V) == 5


def test_chains_of_close_vertices_merge_transitively():
    x = np.array([0.0, 0.6, 1.2, 1.8]) * 1e-6  # neighbours 0.6e-6 apart, ends 1.8e-6 apart
    V = np.vstack([np.c_[x, np.zeros(4), np.zeros(4)], [[1, 0, 0], [0, 1, 0]]])
    F = np.array([[0, 4, 5], [1, 4, 5], [2, 4, 5], [3, 4, 5]])
    w = weld_vertices(V, F, 1e-6 / np.sqrt(2))  # diagonal √2: absolute distance 1e-6
    assert w.merged == 3 and w.collapsed == 0
    np.testing.assert_array_equal(w.F, [[0, 1, 2]] * 4)  # now duplicates: validation's to refuse


def test_bad_input_is_refused():
    V, F = torus_of_revolution(1.0, 0.4, 8, 6)
    with pytest.raises(ValueError, match="weld tolerance"):
        weld_vertices(V, F, -1.0)
    W = V.copy()
    W[3] = np.nan
    with pytest.raises(MeshError, match="NaN"):
        weld_vertices(W, F)
    with pytest.raises(MeshError, match="out of range"):
        weld_vertices(V, F + 1)
    with pytest.raises(MeshError, match="collapsed every face"):
        weld_vertices(V, F, 10.0)
    with pytest.raises(ValueError, match="intrinsic edge lengths"):
        prepare(V, F, lengths=np.ones(F.shape), weld=True)


def test_kitten_soup_welds_back_to_the_kitten(kitten):
    V, F, ref = kitten
    S, G = soup(V, F)
    with pytest.raises(MeshError) as err:
        prepare(S, G)
    msg = str(err.value)
    assert "20000 connected components" in msg and "coincide" in msg and "--weld" in msg
    w = weld_vertices(S, G)
    assert (w.merged, w.collapsed, len(w.V), len(w.F)) == (50000, 0, 10000, 20000)
    problem = prepare(S, G, weld=True)
    assert problem.info.beta == 2 and problem.info.genus == 1
    assert max_relative_difference(solve_bundles(problem, K), ref) < 1e-10


def test_seam_split_kitten_welds_back_to_the_same_arrays(kitten):
    V, F, ref = kitten
    S, G = seam_split(V, F)
    n = len(S) - len(V)
    with pytest.raises(MeshError, match="2 connected components.*coincide.*--weld"):
        prepare(S, G)
    assert coincident_vertices(S, G) == n > 0
    problem = prepare(S, G, weld=DEFAULT_WELD_TOLERANCE)
    assert problem.info.beta == 2
    np.testing.assert_array_equal(problem.V, V)
    np.testing.assert_array_equal(problem.F, F)
    assert max_relative_difference(solve_bundles(problem, K), ref) < 1e-10


def test_default_tolerance_merges_nothing_on_the_real_meshes():
    names = sorted(p.name for p in DEFAULT_MESHES.iterdir() if p.suffix in (".obj", ".off"))
    assert len(names) >= 11
    for name in names:
        V, F = read_mesh(DEFAULT_MESHES / name)
        assert coincident_vertices(V, F) == 0, name


def test_separate_parts_get_no_weld_hint():
    V, F = torus_of_revolution(1.0, 0.4, 8, 6)
    two = np.vstack([V, V + [5.0, 0, 0]]), np.vstack([F, F + len(V)])
    with pytest.raises(MeshError) as err:
        prepare(*two)
    assert "2 connected components" in str(err.value) and "--weld" not in str(err.value)
    assert "--largest-component" in str(err.value)


@pytest.fixture(scope="module")
def torus_soup(tmp_path_factory):
    V, F = torus_of_revolution(1.0, 0.4, 16, 8)
    path = tmp_path_factory.mktemp("weld") / "torus-soup.off"
    igl.write_triangle_mesh(str(path), *soup(V, F))
    return path, V, F


@pytest.mark.parametrize("command", ["spectrum", "hks", "cycles"])
def test_cli_without_weld_names_the_option(torus_soup, tmp_path, capsys, command):
    out = ["--out", str(tmp_path / "h.csv")] if command == "hks" else []
    assert main([command, str(torus_soup[0]), *out]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: ")
    assert "256 connected components" in err and "--weld" in err


def test_cli_spectrum_weld_reports_and_matches_the_clean_mesh(torus_soup, tmp_path, capsys):
    path, V, F = torus_soup
    clean = tmp_path / "torus.off"
    igl.write_triangle_mesh(str(clean), V, F)
    assert main(["spectrum", str(clean), "--k", "5", "--json", str(tmp_path / "a.json")]) == 0
    capsys.readouterr()
    assert (
        main(["spectrum", str(path), "--k", "5", "--weld", "--json", str(tmp_path / "b.json")]) == 0
    )
    err = capsys.readouterr().err
    assert "welded 640 vertices" in err and "0 collapsed faces dropped" in err
    a, b = (json.loads((tmp_path / n).read_text()) for n in ("a.json", "b.json"))
    assert b["mesh"]["beta"] == 2 and b["mesh"]["vertices"] == len(V)

    def values(doc):  # all bundles' eigenvalues but the trivial λ_0 (labels may permute)
        return np.sort(np.concatenate([x["eigenvalues"][x["trivial"] :] for x in doc["bundles"]]))

    np.testing.assert_allclose(values(b), values(a), rtol=1e-10)


def test_cli_weld_options_of_other_commands(torus_soup, tmp_path, capsys):
    path = str(torus_soup[0])
    assert main(["hks", path, "--k", "5", "--weld", "--out", str(tmp_path / "h.csv")]) == 0
    assert main(["cycles", path, "--weld", "1e-5", "--out", str(tmp_path / "c.json")]) == 0
    assert "welded 640 vertices" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["-1", "nan", "abc", "inf"])
def test_cli_bad_weld_value_is_a_one_line_error(torus_soup, capsys, value):
    assert main(["spectrum", str(torus_soup[0]), "--weld", value]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: argument --weld")


def test_index_and_query_weld(torus_soup, tmp_path, capsys):
    ds = tmp_path / "ds"
    (ds / "ring").mkdir(parents=True)
    V, F = torus_of_revolution(1.0, 0.4, 16, 8)
    igl.write_triangle_mesh(str(ds / "ring" / "a.off"), V, F)
    igl.write_triangle_mesh(str(ds / "ring" / "b.off"), *soup(V * 1.1, F))
    idx = tmp_path / "idx"
    args = ["index", str(ds), "--out", str(idx), "--k", "5", "--no-progress", "--strict"]
    assert main(args) == 1  # the soup fails without --weld
    assert "--weld" in capsys.readouterr().err
    idx2 = tmp_path / "idx2"
    assert main([*args[:3], str(idx2), *args[4:], "--weld"]) == 0
    manifest = json.loads((idx2 / "manifest.json").read_text())
    assert manifest["params"]["weld"] == DEFAULT_WELD_TOLERANCE
    from retrieval.store import IndexStore

    shapes = IndexStore(idx2).read_table("shapes").set_index("id")
    assert "welded: 640 vertices merged" in shapes.loc["ring/b.off", "note"]
    assert shapes.loc["ring/a.off", "note"] is None or np.isnan(shapes.loc["ring/a.off", "note"])
    # a query soup against an index built without welding: --weld on the query alone
    assert main(["query", str(idx), str(torus_soup[0])]) == 1
    capsys.readouterr()
    out = tmp_path / "q.json"
    assert main(["query", str(idx), str(torus_soup[0]), "--weld", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["results"][0]["id"] == "ring/a.off"
