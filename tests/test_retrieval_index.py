"""Indexing: Parquet tables, cache/resume, failures, exit status, lock, joblib parallelism."""

import json
import os
import subprocess
import sys
from pathlib import Path

import igl
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from bundledna.cli import main
from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.surfaces.genus_surface import genus_surface
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from retrieval.dataset import DatasetError, load_dataset
from retrieval.indexing import build_index
from retrieval.search import load_index
from retrieval.store import IndexLockedError, IndexParams, IndexStore, IndexStoreError

PARAMS = IndexParams(descriptor="multi", k=6)


def make_dataset(root: Path, bad: bool = True) -> Path:
    """Two classes of two small shapes each, plus (optionally) one unreadable mesh."""
    (root / "torus").mkdir(parents=True)
    (root / "sphere").mkdir()
    for name, r in (("a", 0.3), ("b", 0.45)):
        V, F = torus_of_revolution(1.0, r, 18, 8)
        igl.write_triangle_mesh(str(root / "torus" / f"{name}.obj"), V, F)
    for name, s in (("a", 1.0), ("b", 1.4)):
        V, F = sphere(1)
        igl.write_triangle_mesh(str(root / "sphere" / f"{name}.obj"), V * [1, 1, s], F)
    if bad:
        (root / "sphere" / "bad.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    return root


@pytest.fixture
def dataset(tmp_path):
    return make_dataset(tmp_path / "ds")


def test_dataset_folder_labels_and_hashes(dataset):
    ds = load_dataset(dataset)
    assert list(ds["id"]) == [
        "sphere/a.obj",
        "sphere/b.obj",
        "sphere/bad.off",
        "torus/a.obj",
        "torus/b.obj",
    ]
    assert list(ds["label"]) == ["sphere"] * 3 + ["torus"] * 2
    assert all(len(h) == 64 for h in ds["sha256"])


def test_dataset_manifest_relative_to_its_folder(dataset, tmp_path):
    man = tmp_path / "m" / "list.csv"
    man.parent.mkdir()
    man.write_text(f"path,label\n../ds/torus/a.obj,ring\n{dataset / 'sphere/a.obj'},\n")
    ds = load_dataset(man)
    by_id = ds.set_index("id")
    assert by_id.loc["../ds/torus/a.obj", "path"] == str(dataset / "torus/a.obj")
    assert by_id.loc["../ds/torus/a.obj", "label"] == "ring"
    assert by_id.loc[str(dataset / "sphere/a.obj"), "path"] == str(dataset / "sphere/a.obj")
    assert ds["label"].isna().sum() == 1
    man.write_text("path,label\nnope.obj,x\n")
    with pytest.raises(DatasetError, match="do not exist"):
        load_dataset(man)


def test_tables_schema_and_no_pickle(dataset, tmp_path):
    out = tmp_path / "idx"
    s = build_index(dataset, out, PARAMS)
    assert (s.indexed, s.failed, s.computed) == (4, 1, 5)
    files = sorted(p.name for p in out.iterdir())
    assert files == [
        ".lock",
        "failures.parquet",
        "manifest.json",
        "shapes.parquet",
        "spectra.parquet",
    ]
    shapes = pq.read_table(out / "shapes.parquet").to_pandas()
    for col in ("id", "path", "sha256", "label", "beta", "genus", "area", "vertices", "descriptor"):
        assert col in shapes.columns
    torus = shapes.set_index("id").loc["torus/a.obj"]
    assert torus["beta"] == 2 and torus["genus"] == 1 and torus["bundles"] == 4
    assert len(torus["descriptor"]) == 6 * 4  # pooled: k * 2^beta
    spectra = pq.read_table(out / "spectra.parquet").to_pandas()
    assert list(spectra.columns) == ["shape", "chi", "i", "eigenvalue"]
    assert set(spectra[spectra["shape"] == "torus/a.obj"]["chi"]) == {"00", "01", "10", "11"}
    assert (spectra.groupby(["shape", "chi"]).size() == 7).all()  # k + 1 eigenpairs
    failures = pq.read_table(out / "failures.parquet").to_pandas()
    assert list(failures["id"]) == ["sphere/bad.off"] and "MeshError" in failures["error"][0]
    man = json.loads((out / "manifest.json").read_text())
    assert man["params"] == PARAMS.as_dict()
    assert man["versions"]["numpy"] == np.__version__
    for p in out.iterdir():  # nothing pickled: Parquet magic or JSON text
        head = p.read_bytes()[:4]
        assert head in (b"PAR1", b'{\n "') or p.name == ".lock", p.name


def test_cache_second_run_computes_nothing_and_new_file_once(dataset, tmp_path):
    out = tmp_path / "idx"
    build_index(dataset, out, PARAMS)
    s2 = build_index(dataset, out, PARAMS)
    assert s2.computed == 0 and s2.cached == 5 and s2.indexed == 4
    V, F = torus_of_revolution(1.0, 0.35, 18, 8)
    igl.write_triangle_mesh(str(dataset / "torus" / "c.obj"), V, F)
    s3 = build_index(dataset, out, PARAMS)
    assert s3.computed == 1 and s3.indexed == 5
    # a renamed file keeps its row (matched by content); a removed one is dropped
    os.rename(dataset / "torus" / "c.obj", dataset / "torus" / "d.obj")
    (dataset / "sphere" / "b.obj").unlink()
    s4 = build_index(dataset, out, PARAMS)
    assert s4.computed == 0 and s4.removed == 1
    ids = set(IndexStore(out).read_table("shapes")["id"])
    assert "torus/d.obj" in ids and "torus/c.obj" not in ids and "sphere/b.obj" not in ids
    spectra = IndexStore(out).read_table("spectra")
    assert set(spectra["shape"]) == ids
    # a known failure is retried only on request
    assert build_index(dataset, out, PARAMS, retry_failed=True).computed == 1


def test_other_parameters_are_refused(dataset, tmp_path):
    out = tmp_path / "idx"
    build_index(dataset, out, PARAMS)
    with pytest.raises(IndexStoreError, match="k 6"):
        build_index(dataset, out, IndexParams(descriptor="multi", k=7))


def test_interrupted_run_keeps_completed_batches_and_resumes(dataset, tmp_path):
    out = tmp_path / "idx"

    def stop_after_two(done, total, res):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_index(dataset, out, PARAMS, batch_size=1, progress=stop_after_two)
    shapes, spectra, failures = IndexStore(out).read()
    assert len(shapes) + len(failures) == 2
    s = build_index(dataset, out, PARAMS)
    assert s.computed == 3 and s.indexed == 4 and s.failed == 1
    # and the resumed index equals one built in a single run
    ref = tmp_path / "ref"
    build_index(dataset, ref, PARAMS)
    a, b = IndexStore(out).read_table("shapes"), IndexStore(ref).read_table("shapes")
    assert list(a["id"]) == list(b["id"])
    for x, y in zip(a["descriptor"], b["descriptor"], strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-10)


def _index_command(dataset, out, *options: str) -> list[str]:
    """The ``index`` command line that builds ``dataset`` into ``out`` with :data:`PARAMS`."""
    return [
        "index", str(dataset), "--out", str(out), "--k", str(PARAMS.k),
        "--descriptor", PARAMS.descriptor, "--no-progress", *options,
    ]  # fmt: skip


def test_lock_refuses_a_second_indexer(dataset, tmp_path):
    out = tmp_path / "idx"
    store = IndexStore(out)
    with store.lock():
        with pytest.raises(IndexLockedError, match="another indexer"):
            build_index(dataset, out, PARAMS)
        # another process gets the same clear error, as a one-line CLI user error (exit 1)
        proc = subprocess.run(
            [sys.executable, "-m", "bundledna.cli", *_index_command(dataset, out)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 1
        assert proc.stderr.strip().splitlines()[-1].startswith("error: index")
        assert "another indexer" in proc.stderr
    assert build_index(dataset, out, PARAMS).indexed == 4  # released


def test_cli_exit_status_and_summary(dataset, tmp_path, capsys):
    out = tmp_path / "idx"
    # one bad mesh among five: exit 0, the summary counts it
    rc = main(_index_command(dataset, out, "--json", str(tmp_path / "s.json")))
    err = capsys.readouterr().err
    assert rc == 0
    assert "4 shapes indexed, 1 failed" in err and "failed: sphere/bad.off" in err
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc["indexed"] == 4 and doc["failed"] == 1
    assert doc["failures"][0]["id"] == "sphere/bad.off"
    # --strict: any failure is exit 1
    rc = main(_index_command(dataset, out, "--strict"))
    assert rc == 1
    # nothing indexable: exit 1
    only_bad = tmp_path / "bad"
    only_bad.mkdir()
    (only_bad / "x.off").write_text("OFF\n3 1 0\n")
    rc = main(["index", str(only_bad), "--out", str(tmp_path / "idx2"), "--no-progress"])
    assert rc == 1
    assert "no shape could be indexed" in capsys.readouterr().err


def test_beta_cap_falls_back_to_trivial_with_a_note(dataset, tmp_path):
    out = tmp_path / "idx"
    build_index(dataset, out, IndexParams(descriptor="multi", k=6, max_beta=1, lowest=0))
    shapes = IndexStore(out).read_table("shapes").set_index("id")
    t = shapes.loc["torus/a.obj"]
    assert t["form"] == "trivial" and t["bundles"] == 1 and "max_beta 1" in t["note"]
    np.testing.assert_array_equal(t["descriptor"], t["descriptor_trivial"])
    assert t["descriptor_ranked"] is None
    assert pd.isna(shapes.loc["sphere/a.obj", "note"])


def test_beta_cap_uses_the_lowest_bundles(tmp_path):
    root = tmp_path / "ds" / "genus2"
    root.mkdir(parents=True)
    V, F = genus_surface(2, 20)
    igl.write_triangle_mesh(str(root / "g2.obj"), V, F)
    out = tmp_path / "idx"
    params = IndexParams(descriptor="multi", k=6, max_beta=2, lowest=4)
    build_index(tmp_path / "ds", out, params)
    row = IndexStore(out).read_table("shapes").iloc[0]
    assert row["beta"] == 4 and row["form"] == "lowest-4" and row["bundles"] == 5
    assert "max_beta 2" in row["note"] and "lowest" in row["note"]
    assert len(row["descriptor"]) == 6 * 5 and row["descriptor_ranked"] is None
    np.testing.assert_array_equal(row["descriptor"][:6], row["descriptor_trivial"])
    assert not np.allclose(row["descriptor"][:6], row["descriptor"][6:12])
    # the nontrivial block is the pooled spectra of the 4 bundles of lowest lambda_0
    problem = prepare(V, F)
    spectra = solve_bundles(problem, 6, "all", workers=1)
    lam0 = sorted((b.eigenvalues[0], b.chi) for b in spectra.bundles if not b.trivial)
    chis = [c for _, c in lam0[:4]]
    pooled = np.sort(np.concatenate([spectra.bundle(c).eigenvalues[:6] for c in chis]))
    np.testing.assert_allclose(row["descriptor"][6:], pooled * problem.info.area, rtol=1e-8)
    # a query past the cap gets the same kind of descriptor
    index = load_index(out)
    table = index.query(root / "g2.obj", top=1)
    assert table.iloc[0]["distance"] < 1e-5 and bool(table.iloc[0]["same_beta"])


def test_manifest_without_lowest_reads_as_the_old_trivial_fallback(dataset, tmp_path):
    out = tmp_path / "idx"
    build_index(dataset, out, IndexParams(descriptor="multi", k=6, max_beta=1, lowest=0))
    store = IndexStore(out)
    doc = json.loads(store.manifest_path.read_text())
    del doc["params"]["lowest"]  # as written before the parameter existed
    store.manifest_path.write_text(json.dumps(doc))
    assert store.params().lowest == 0
    # still readable and searchable; rebuilding with the new default is refused, not mixed
    assert len(load_index(out).query_descriptor(np.ones(6), beta=0, top=2)) == 2
    with pytest.raises(IndexStoreError, match="lowest"):
        build_index(dataset, out, IndexParams(descriptor="multi", k=6, max_beta=1))


def test_joblib_jobs_equal_serial(dataset, tmp_path):
    serial, par = tmp_path / "s", tmp_path / "p"
    build_index(dataset, serial, PARAMS)
    build_index(dataset, par, PARAMS, jobs=2)
    assert_same_index(serial, par)


def assert_same_index(a: Path, b: Path) -> None:
    sa, pa_, fa = IndexStore(a).read()
    sb, pb, fb = IndexStore(b).read()
    assert list(sa["id"]) == list(sb["id"])
    for col in ("descriptor", "descriptor_trivial"):
        for x, y in zip(sa[col], sb[col], strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(pa_["eigenvalue"], pb["eigenvalue"], rtol=1e-10, atol=1e-10)
    assert list(fa["id"]) == list(fb["id"]) and list(fa["error"]) == list(fb["error"])
