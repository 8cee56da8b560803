"""Batches: bad files among good meshes, a killed worker, SIGINT/SIGKILL, two indexers.

Indexing runs through ``retrieval.indexing.build_index`` and ``bundledna index`` (the latter in a
subprocess where a signal has to hit it). Meshes are small (k = 6) so the file stays fast.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import igl
import numpy as np
import pandas as pd
import pytest

from bundledna.cli import main
from descriptors.surfaces.genus_surface import genus_surface
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from retrieval.indexing import build_index, compute_shape
from retrieval.search import ShapeIndex
from retrieval.store import IndexLock, IndexParams, IndexStore
from tests.conftest import default_sigint

REPO = Path(__file__).resolve().parents[2]
PARAMS = IndexParams(descriptor="multi", k=6, max_beta=2)
CLI_PARAMS = ["--k", "6", "--descriptor", "multi", "--max-beta", "2", "--no-progress"]

TET = (
    np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float),
    np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]),
)


def _off(V, F) -> str:
    lines = ["OFF", f"{len(V)} {len(F)} 0"]
    lines += [" ".join(repr(float(x)) for x in v) for v in np.asarray(V)]
    lines += ["3 " + " ".join(str(int(i)) for i in f) for f in np.asarray(F)]
    return "\n".join(lines) + "\n"


def _tet_off(**change) -> str:
    V, F = TET[0].copy(), TET[1].copy()
    if "V" in change:
        V = change["V"]
    if "F" in change:
        F = change["F"]
    return _off(V, F)


def _bowtie_edge() -> str:  # three triangles on the edge (0, 1)
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1]], float)
    return _off(V, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])


def _bowtie_vertex() -> str:  # two tetrahedra sharing only vertex 0
    V = np.vstack([TET[0], -TET[0][1:]])
    F2 = np.array([[0, 4, 5], [0, 6, 4], [0, 5, 6], [4, 6, 5]])
    return _off(V, np.vstack([TET[1], F2]))


def _zero_area() -> str:  # a manifold square disk with one flat face (0, 1, 4 collinear)
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0, 0]], float)
    return _off(V, [[0, 4, 3], [4, 2, 3], [4, 1, 2], [0, 1, 4]])


def _two_components() -> str:
    V = np.vstack([TET[0], TET[0] + 5])
    return _off(V, np.vstack([TET[1], TET[1] + 4]))


# name -> (content: str | bytes | None = not written, words the failure reason must contain)
BAD = {
    "missing.off": (None, ["no such file"]),
    "empty.off": ("", ["empty"]),
    "truncated.off": (_tet_off()[:40], ["truncated"]),
    "garbage.obj": (
        bytes(np.random.default_rng(6).integers(0, 256, 3000, dtype=np.uint8)),
        ["binary"],
    ),
    "unsupported.xyz": ("0 0 0\n1 0 0\n0 1 0\n", ["unsupported format"]),
    "not_a_mesh.obj": ("hello\nworld\n", ["not an OBJ"]),
    "huge_header.off": ("OFF\n10 999999999 0\n0 0 0\n", ["999999999"]),
    "nan.off": (_tet_off(V=np.vstack([TET[0][:3], [[np.nan, 0, 1]]])), ["NaN"]),
    "face_out_of_range.off": (_tet_off(F=np.vstack([TET[1][:3], [[1, 2, 7]]])), ["out of range"]),
    "repeated_vertex.off": (_tet_off(F=np.vstack([TET[1][:3], [[1, 1, 2]]])), ["repeats a vertex"]),
    "duplicate_face.off": (_tet_off(F=np.vstack([TET[1], TET[1][:1]])), ["duplicate"]),
    "zero_area.off": (_zero_area(), ["zero area"]),
    "nonmanifold_edge.off": (_bowtie_edge(), ["non-manifold edge"]),
    "nonmanifold_vertex.off": (_bowtie_vertex(), ["non-manifold vertex"]),
    "components.off": (_two_components(), ["2 connected components", "--largest-component"]),
    "single_triangle.off": (_off(TET[0][:3], [[0, 1, 2]]), ["degrees of freedom"]),
}
# indexed, per the documented beta cap of --descriptor multi: trivial descriptor and a note
CAPPED = "genus2.obj"


def _write_good(folder: Path, n_tori: int = 2, nu: int = 12, nv: int = 6) -> list[str]:
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for i in range(n_tori):
        V, F = torus_of_revolution(1.0, 0.3 + 0.3 * i / max(n_tori, 2), nu, nv)
        name = f"torus_{i:02d}.{'obj' if i % 2 == 0 else 'off'}"
        igl.write_triangle_mesh(str(folder / name), V, F)
        names.append(name)
    for i, s in enumerate((1.0, 1.5)):
        V, F = sphere(1)
        name = f"sphere_{i}.{'obj' if i % 2 == 0 else 'off'}"
        igl.write_triangle_mesh(str(folder / name), V * [1, 1, s], F)
        names.append(name)
    return names


@pytest.fixture(scope="module")
def bad_dataset(tmp_path_factory):
    """A CSV manifest: 4 good meshes, the capped genus-2 surface and one file per failure."""
    root = tmp_path_factory.mktemp("batch")
    good = _write_good(root / "meshes")
    V, F = genus_surface(2, 20)
    igl.write_triangle_mesh(str(root / "meshes" / CAPPED), V, F)
    for name, (content, _) in BAD.items():
        path = root / "meshes" / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        elif content is not None:
            path.write_text(content)
    rows = ["path,label"] + [f"meshes/{n},good" for n in [*good, CAPPED]]
    rows += [f"meshes/{n},bad" for n in BAD]
    (root / "dataset.csv").write_text("\n".join(rows) + "\n")
    return root, good


def test_one_failure_per_kind_among_good_meshes(bad_dataset, capsys):
    root, good = bad_dataset
    out = root / "index"
    rc = main(
        [
            "index",
            str(root / "dataset.csv"),
            "--out",
            str(out),
            *CLI_PARAMS,
            "--json",
            str(root / "summary.json"),
        ]
    )
    err = capsys.readouterr().err
    assert rc == 0, err  # documented: exit 0 when at least one shape is indexed
    assert "Traceback" not in err
    shapes, _, failures = IndexStore(out).read()
    assert sorted(shapes["id"]) == sorted(f"meshes/{n}" for n in [*good, CAPPED])
    assert sorted(failures["id"]) == sorted(f"meshes/{n}" for n in BAD)
    reasons = dict(zip(failures["id"], failures["error"], strict=True))
    for name, (_, words) in BAD.items():
        reason = reasons[f"meshes/{name}"]
        assert "\n" not in reason
        for w in words:
            assert w in reason, (name, reason)
        assert f"failed: meshes/{name}: {reason}" in err  # each failure printed on stderr
    # the missing file is named by its path, the others too where the reader names the file
    assert str(root / "meshes" / "missing.off") in reasons["meshes/missing.off"]
    n_bad = len(BAD)
    assert f"{len(good) + 1} shapes indexed, {n_bad} failed" in err.strip().splitlines()[-1]
    summary = json.loads((root / "summary.json").read_text())
    assert (summary["indexed"], summary["failed"], summary["total"]) == (
        len(good) + 1,
        n_bad,
        len(good) + 1 + n_bad,
    )
    # beta cap: the genus-2 surface (beta 4 > --max-beta 2) is indexed with the pooled spectra
    # of its 8 nontrivial bundles of lowest lambda_0 and a note; the tori (beta 2) got all 4
    row = shapes.set_index("id").loc[f"meshes/{CAPPED}"]
    assert row["beta"] == 4 and row["form"] == "lowest-8" and row["bundles"] == 9
    assert "max_beta 2" in row["note"]
    tori = shapes[shapes["id"].str.contains("torus")]
    assert (tori["bundles"] == 4).all() and (tori["form"] == "pooled").all()

    # --strict: the same index (all cached) exits 1 with one line
    rc = main(["index", str(root / "dataset.csv"), "--out", str(out), *CLI_PARAMS, "--strict"])
    err = capsys.readouterr().err
    assert rc == 1
    assert err.strip().splitlines()[-1] == f"error: {n_bad} shape(s) failed (--strict)"
    # the missing file has no content hash: it is retried (and fails again) on every run;
    # everything else comes from the cache
    assert f"(1 computed, {len(good) + n_bad} cached, 0 removed)" in err


def test_missing_file_is_retried_and_indexed_once_it_exists(bad_dataset, tmp_path, capsys):
    root, good = bad_dataset
    meshes = tmp_path / "m"
    meshes.mkdir()
    V, F = sphere(1)
    igl.write_triangle_mesh(str(meshes / "a.obj"), V, F)
    (tmp_path / "ds.csv").write_text("path\nm/a.obj\nm/later.obj\n")
    out = tmp_path / "index"
    assert main(["index", str(tmp_path / "ds.csv"), "--out", str(out), *CLI_PARAMS]) == 0
    assert "1 shapes indexed, 1 failed" in capsys.readouterr().err
    igl.write_triangle_mesh(str(meshes / "later.obj"), V * 2, F)
    assert main(["index", str(tmp_path / "ds.csv"), "--out", str(out), *CLI_PARAMS]) == 0
    err = capsys.readouterr().err
    assert "2 shapes indexed, 0 failed (1 computed, 1 cached" in err


def test_only_bad_files_exit_1(bad_dataset, tmp_path, capsys):
    root, _ = bad_dataset
    rows = ["path"] + [str(root / "meshes" / n) for n in ("empty.off", "nan.off", "missing.off")]
    (tmp_path / "ds.csv").write_text("\n".join(rows) + "\n")
    rc = main(["index", str(tmp_path / "ds.csv"), "--out", str(tmp_path / "i"), *CLI_PARAMS])
    err = capsys.readouterr().err
    assert rc == 1 and "Traceback" not in err
    assert err.strip().splitlines()[-1] == "error: no shape could be indexed (3 failed)"


# -- a worker process killed mid-run --------------------------------------------------------
POISON = "sphere_poison.off"  # sorts among the good files: tasks before and after it
INNOCENT = "torus_00.obj"  # the task after it, which the other worker is running at the kill


def killing_compute(key: str, path: str, params: dict) -> dict:
    """compute_shape, except that the poison file kills its own worker process.

    It does so while the other worker is busy with INNOCENT, whose result loky then loses too.
    """
    flag = Path(path).parent / ".innocent-started"
    if Path(path).name == INNOCENT:
        flag.touch()
        time.sleep(1.0)
    elif Path(path).name == POISON:
        t_end = time.monotonic() + 20
        while not flag.exists() and time.monotonic() < t_end:
            time.sleep(0.01)
        os.kill(os.getpid(), signal.SIGKILL)
    return compute_shape(key, path, params)


def test_killed_worker_is_a_failure_and_the_rest_is_indexed(tmp_path, caplog):
    ds = tmp_path / "ds"
    good = _write_good(ds, n_tori=4)
    V, F = sphere(2)
    igl.write_triangle_mesh(str(ds / POISON), V, F)  # a good mesh: only its worker dies
    build_index(ds, tmp_path / "ref", PARAMS, compute=compute_shape)
    t0 = time.perf_counter()
    summary = build_index(
        ds, tmp_path / "par", PARAMS, jobs=2, batch_size=2, compute=killing_compute
    )
    seconds = time.perf_counter() - t0
    assert (summary.indexed, summary.failed, summary.computed) == (len(good), 1, len(good) + 1)
    ((fid, error),) = summary.failures
    assert fid == POISON
    assert error.startswith("WorkerDied: worker died while computing this shape")
    assert "SIGKILL" in error
    shapes, spectra, failures = IndexStore(tmp_path / "par").read()
    ref_shapes, ref_spectra, _ = IndexStore(tmp_path / "ref").read()
    assert list(shapes["id"]) == sorted(good) == sorted(set(ref_shapes["id"]) - {POISON})
    ref_shapes = ref_shapes[ref_shapes["id"] != POISON].reset_index(drop=True)
    for a, b in zip(shapes["descriptor"], ref_shapes["descriptor"], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-10)
    assert list(failures["id"]) == [POISON]
    # loky lost the other worker's task (INNOCENT) too; it was rerun and indexed, not blamed
    died = [r.getMessage() for r in caplog.records if "worker process died" in r.getMessage()]
    assert len(died) == 1 and "2 task(s) were in flight" in died[0], died
    assert seconds < 45


# -- SIGINT / SIGKILL, resume ----------------------------------------------------------------
def _cli_index(ds: Path, out: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "bundledna.cli",
            "index",
            str(ds),
            "--out",
            str(out),
            *CLI_PARAMS,
            "--batch-size",
            "2",
            *extra,
        ],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_sigint,
    )


def _wait_for_rows(proc: subprocess.Popen, out: Path, rows: int, timeout: float = 40.0) -> int:
    """Poll the shapes table until it has ``rows`` rows; open the index on every change."""
    seen = -1
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            pytest.fail(f"indexer ended before {rows} rows: {proc.communicate()[1]}")
        if (out / "shapes.parquet").is_file() and (out / "manifest.json").is_file():
            shapes, spectra, _ = IndexStore(out).read()  # never unreadable mid-run
            assert shapes["id"].is_unique
            if len(shapes) != seen:
                seen = len(shapes)
                if seen:
                    assert set(spectra["shape"]) == set(shapes["id"])
                    # the indexer may land a batch between the two reads: the index holds at
                    # least the rows read before it and at most those read after it
                    n = ShapeIndex.load(out).n_samples_
                    assert seen <= n <= len(IndexStore(out).read()[0])
            if seen >= rows:
                return seen
        time.sleep(0.02)
    pytest.fail(f"no {rows} rows in {timeout} s")


@pytest.fixture(scope="module")
def slow_dataset(tmp_path_factory):
    """8 tori, 2 spheres (about 0.2 s per torus) and one bad file, and a reference index."""
    root = tmp_path_factory.mktemp("slow")
    ds = root / "ds"
    _write_good(ds, n_tori=8, nu=80, nv=30)
    (ds / "empty.off").write_text("")
    ref = root / "ref"
    assert main(["index", str(ds), "--out", str(ref), *CLI_PARAMS]) == 0
    return ds, IndexStore(ref).read()


def _assert_same_index(out: Path, ref) -> None:
    shapes, spectra, failures = IndexStore(out).read()
    r_shapes, r_spectra, r_failures = ref
    assert list(shapes["id"]) == list(r_shapes["id"])
    assert list(shapes["sha256"]) == list(r_shapes["sha256"])
    for col in ("descriptor", "descriptor_trivial"):
        for a, b in zip(shapes[col], r_shapes[col], strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    pd.testing.assert_frame_equal(spectra[["shape", "chi", "i"]], r_spectra[["shape", "chi", "i"]])
    np.testing.assert_allclose(spectra["eigenvalue"], r_spectra["eigenvalue"], rtol=0, atol=1e-12)
    pd.testing.assert_frame_equal(failures[["id", "error"]], r_failures[["id", "error"]])
    assert not list(out.glob(".*.tmp"))  # no temporaries left behind


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_interrupted_then_resumed_equals_uninterrupted(slow_dataset, tmp_path, sig):
    ds, ref = slow_dataset
    out = tmp_path / "index"
    proc = _cli_index(ds, out)
    _wait_for_rows(proc, out, 2)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    n_ref = len(ref[0])
    if sig == signal.SIGINT:
        assert proc.returncode == 130, err
        assert err.strip().splitlines()[-1] == "error: interrupted"
        assert "Traceback" not in err
    else:
        assert proc.returncode == -signal.SIGKILL
        # the dead indexer's pid is still in .lock, but flock died with it
        assert (out / ".lock").read_text().strip() == str(proc.pid)
        with IndexLock(out):
            pass
    # in between, the index opens and holds only complete shapes
    shapes, spectra, _ = IndexStore(out).read()
    assert shapes["id"].is_unique
    assert 2 <= len(shapes) < n_ref, "the run was not interrupted mid-way"
    assert set(spectra["shape"]) == set(shapes["id"])
    assert ShapeIndex.load(out).n_samples_ == len(shapes)
    done = len(shapes)
    proc = _cli_index(ds, out)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    summary = err.strip().splitlines()[-1]
    assert f"{n_ref} shapes indexed, 1 failed" in summary
    cached = int(summary.split(" cached")[0].rsplit(" ", 1)[1])
    assert cached >= done  # the flushed shapes were not recomputed
    _assert_same_index(out, ref)


def test_interrupt_inside_a_write_adds_no_row_twice(slow_dataset, tmp_path, monkeypatch):
    # Ctrl-C between two table replacements of a flush: the final flush redoes it (found by
    # the SIGINT test: shapes were appended twice, and the resumed run had duplicate rows)
    ds, ref = slow_dataset
    out = tmp_path / "index"
    calls = []
    write_table = IndexStore.write_table

    def interrupted(self, name, df):
        calls.append(name)
        if len(calls) == 5:  # first batch flush: spectra written, failures not yet
            raise KeyboardInterrupt
        write_table(self, name, df)

    monkeypatch.setattr(IndexStore, "write_table", interrupted)
    with pytest.raises(KeyboardInterrupt):
        build_index(ds, out, PARAMS, batch_size=2)
    monkeypatch.setattr(IndexStore, "write_table", write_table)
    shapes, spectra, failures = IndexStore(out).read()
    assert len(shapes) + len(failures) == 2  # the first batch: empty.off and sphere_0.obj
    assert shapes["id"].is_unique and failures["id"].is_unique
    assert not spectra.duplicated(["shape", "chi", "i"]).any()
    summary = build_index(ds, out, PARAMS, batch_size=2)
    assert summary.cached == 2
    _assert_same_index(out, ref)


def test_two_indexers_second_is_refused_first_completes(slow_dataset, tmp_path, capsys):
    ds, ref = slow_dataset
    out = tmp_path / "index"
    first = _cli_index(ds, out)
    _wait_for_rows(first, out, 2)
    rc = main(["index", str(ds), "--out", str(out), *CLI_PARAMS])
    err = capsys.readouterr().err
    assert rc == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0] == (
        f"error: index {out} is being written by another indexer "
        f"(pid {first.pid}); wait for it to finish"
    )
    assert first.poll() is None, "the first indexer ended before the second one tried"
    _, err1 = first.communicate(timeout=60)
    assert first.returncode == 0, err1
    _assert_same_index(out, ref)
