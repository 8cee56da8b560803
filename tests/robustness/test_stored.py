"""Stored data: index files are never unpickled; tampered tables give one-line errors.

Every tampering is checked through ``bundledna query``, ``bundledna evaluate`` and ``bundledna
index`` (the tables each one reads): exit 1, one stderr line ``error: PATH: …`` naming the file
and the problem, no traceback.
"""

from __future__ import annotations

import json
import pathlib
import pickle
import re
import shutil
from pathlib import Path

import igl
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from bundledna.cli import main
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from retrieval.search import ShapeIndex
from retrieval.store import TABLES, IndexStore

PACKAGE = Path(__file__).resolve().parents[2] / "retrieval"
CLI_PARAMS = ["--k", "6", "--descriptor", "multi", "--no-progress"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """A dataset (2 tori, 2 spheres, one bad file) and its index."""
    root = tmp_path_factory.mktemp("stored")
    ds = root / "ds"
    (ds / "torus").mkdir(parents=True)
    (ds / "sphere").mkdir()
    for i, r in enumerate((0.3, 0.45)):
        V, F = torus_of_revolution(1.0, r, 12, 6)
        igl.write_triangle_mesh(str(ds / "torus" / f"t{i}.obj"), V, F)
    for i, s in enumerate((1.0, 1.4)):
        V, F = sphere(1)
        igl.write_triangle_mesh(str(ds / "sphere" / f"s{i}.off"), V * [1, 1, s], F)
    (ds / "sphere" / "bad.off").write_text("")
    index = root / "index"
    assert main(["index", str(ds), "--out", str(index), *CLI_PARAMS]) == 0
    assert all((index / f"{n}.parquet").is_file() for n in TABLES)
    return ds, index


@pytest.fixture
def index(built, tmp_path):
    """A private copy of the built index (each test may damage it)."""
    ds, src = built
    dst = tmp_path / "index"
    shutil.copytree(src, dst)
    return ds, dst


def _commands(ds: Path, index: Path, table: str) -> list[list[str]]:
    """The commands that read ``table`` (manifest: all of them)."""
    query = ["query", str(index), str(ds / "torus" / "t0.obj")]
    evaluate = ["evaluate", str(index), "--json", str(index.parent / "ev.json")]
    reindex = ["index", str(ds), "--out", str(index), *CLI_PARAMS]
    return [query, evaluate, reindex] if table in ("shapes", "manifest") else [reindex]


def _one_line_error(args: list[str], capsys) -> str:
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 1, (args[0], err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, (args[0], err)
    assert lines[0].startswith("error: ")
    return lines[0]


def _check_all(ds, index, table, path: Path, problem: str, capsys) -> None:
    for args in _commands(ds, index, table):
        line = _one_line_error(args, capsys)
        assert str(path) in line, (args[0], line)
        assert re.search(problem, line), (args[0], line)


def _rewrite(path: Path, transform) -> None:
    """Replace a table by ``transform(table)`` written with pyarrow (keeps it a valid file)."""
    table = pq.read_table(path)
    pq.write_table(transform(table), path)


# -- never unpickled ------------------------------------------------------------------------
def test_package_source_uses_no_pickle():
    sources = {p: p.read_text() for p in PACKAGE.glob("*.py")}
    assert len(sources) >= 5
    banned = [
        r"\bimport pickle\b",
        r"\bfrom pickle\b",
        r"\bcloudpickle\b",
        r"\bdill\b",
        r"allow_pickle\s*=\s*True",
        r"read_pickle",
        r"to_pickle",
        r"\bpd\.read_parquet\b",
        r"\bnp\.load\(",
        r"joblib\.load\b",
        r"\bshelve\b",
        r"\bmarshal\b",
    ]
    for path, text in sources.items():
        for pattern in banned:
            assert not re.search(pattern, text), f"{path.name}: {pattern}"
    store = sources[PACKAGE / "store.py"]
    # the tables are read through pyarrow's Parquet reader, never through pandas' readers
    assert "pq.ParquetFile(" in store and "read_parquet" not in store


class _Bomb:
    """Unpickling it creates the marker file (a harmless stand-in for arbitrary code)."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (pathlib.Path.touch, (pathlib.Path(self.marker),))


def test_pickled_object_in_a_column_is_not_executed(index, tmp_path, capsys, monkeypatch):
    ds, index = index
    marker = tmp_path / "unpickled"
    payload = pickle.dumps(_Bomb(marker))
    pickle.loads(payload)  # the payload is live: unpickling it does create the marker
    assert marker.exists()
    marker.unlink()
    path = index / "shapes.parquet"

    def smuggle(table: pa.Table) -> pa.Table:
        # the old pyarrow pickle extension type (CVE-2023-47248), on the descriptor column,
        # and the payload in the schema metadata as well
        field = pa.field(
            "descriptor",
            pa.binary(),
            metadata={
                b"ARROW:extension:name": b"arrow.py_extension_type",
                b"ARROW:extension:metadata": payload,
            },
        )
        i = table.schema.get_field_index("descriptor")
        table = table.set_column(i, field, pa.array([payload] * len(table), pa.binary()))
        return table.replace_schema_metadata({**table.schema.metadata, b"bomb": payload})

    _rewrite(path, smuggle)
    # and pickle itself is off limits while loading: any call would fail loudly
    for name in ("loads", "load"):
        monkeypatch.setattr(pickle, name, lambda *a, **k: pytest.fail("pickle used"))
    _check_all(
        ds,
        index,
        "shapes",
        path,
        r"column descriptor has type extension type 'arrow\.py_extension_type', "
        r"expected list<item: double>",
        capsys,
    )
    assert not marker.exists()


def test_a_column_of_pickled_bytes_is_a_wrong_type(index, tmp_path, capsys):
    ds, index = index
    marker = tmp_path / "unpickled"
    payload = pickle.dumps(_Bomb(marker))
    path = index / "shapes.parquet"
    i = pq.read_schema(path).get_field_index("descriptor_trivial")
    _rewrite(
        path,
        lambda t: t.set_column(i, "descriptor_trivial", pa.array([payload] * len(t), pa.binary())),
    )
    _check_all(
        ds,
        index,
        "shapes",
        path,
        r"column descriptor_trivial has type binary, expected list<item: double>",
        capsys,
    )
    assert not marker.exists()


def test_stored_pandas_metadata_is_ignored(index, capsys):
    # pandas metadata (JSON) claims other dtypes and an index column; conversion follows the
    # schema only, so the loaded index is unchanged
    ds, index = index
    path = index / "shapes.parquet"
    before = ShapeIndex.load(index).shapes_.copy()
    meta = json.loads(pq.read_schema(path).metadata[b"pandas"])
    meta["index_columns"] = ["id"]
    for c in meta["columns"]:
        c["pandas_type"], c["numpy_type"] = "categorical", "category"
    _rewrite(path, lambda t: t.replace_schema_metadata({b"pandas": json.dumps(meta).encode()}))
    after = ShapeIndex.load(index).shapes_
    assert list(after.columns) == list(before.columns)
    assert after.equals(before)
    assert main(["query", str(index), str(ds / "torus" / "t0.obj")]) == 0
    capsys.readouterr()


# -- tampered tables ------------------------------------------------------------------------
TABLE_NAMES = ("shapes", "spectra", "failures")


@pytest.mark.parametrize("table", TABLE_NAMES)
def test_wrong_column_type(index, table, capsys):
    ds, index = index
    path = index / f"{table}.parquet"
    col = TABLES[table].names[0]  # id / shape: a string column made int64
    _rewrite(path, lambda t: t.set_column(0, col, pa.array(np.arange(len(t)), pa.int64())))
    _check_all(ds, index, table, path, rf"column {col} has type int64, expected string", capsys)


@pytest.mark.parametrize("table", TABLE_NAMES)
def test_missing_column(index, table, capsys):
    ds, index = index
    path = index / f"{table}.parquet"
    col = TABLES[table].names[-1]
    _rewrite(path, lambda t: t.drop_columns([col]))
    _check_all(ds, index, table, path, rf"missing column\(s\) {col}", capsys)


def test_unexpected_column(index, capsys):
    ds, index = index
    path = index / "shapes.parquet"
    _rewrite(path, lambda t: t.append_column("extra", pa.array([1] * len(t))))
    _check_all(ds, index, "shapes", path, r"unexpected column\(s\) extra", capsys)


@pytest.mark.parametrize("table", TABLE_NAMES)
def test_garbage_file(index, table, capsys):
    ds, index = index
    path = index / f"{table}.parquet"
    path.write_bytes(np.random.default_rng(1).bytes(5000))
    _check_all(ds, index, table, path, r"not a readable Parquet file", capsys)


@pytest.mark.parametrize("table", TABLE_NAMES)
def test_truncated_file(index, table, capsys):
    ds, index = index
    path = index / f"{table}.parquet"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    _check_all(ds, index, table, path, r"not a readable Parquet file", capsys)


@pytest.mark.parametrize("table", ["shapes", "spectra"])
def test_garbage_bytes_inside_the_data(index, table, capsys):
    # header and footer intact, data pages overwritten: caught by the page checksums
    ds, index = index
    path = index / f"{table}.parquet"
    data = bytearray(path.read_bytes())
    meta = pq.ParquetFile(path).metadata
    col = meta.row_group(0).column(meta.num_columns - 1)
    start = col.data_page_offset
    data[start + 20 : start + 60] = np.random.default_rng(2).bytes(40)
    path.write_bytes(bytes(data))
    _check_all(ds, index, table, path, r"damaged table", capsys)


def test_null_descriptor_is_a_clear_error(index, capsys):
    ds, index = index
    path = index / "shapes.parquet"

    def nulls(t: pa.Table) -> pa.Table:  # no main and no trivial descriptor to fall back on
        for name in ("descriptor", "descriptor_trivial"):
            i = t.schema.get_field_index(name)
            t = t.set_column(i, t.schema.field(i), pa.nulls(len(t), t.schema.field(i).type))
        return t

    _rewrite(path, nulls)
    for args in _commands(ds, index, "shapes")[:2]:
        line = _one_line_error(args, capsys)
        assert str(path) in line and "has no descriptor" in line, line


# -- the manifest ---------------------------------------------------------------------------
def _edit_manifest(index: Path, edit) -> Path:
    path = index / "manifest.json"
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize(
    "edit, problem",
    [
        (
            lambda d: d["params"].update(k="ten"),
            r"invalid parameters \(parameter k must be of type "
            r"int, got 'ten'\)",
        ),
        (lambda d: d["params"].update(k=6.5), r"parameter k must be of type int, got 6\.5"),
        (lambda d: d["params"].update(k=-3), r"invalid parameters \(k must be positive, got -3\)"),
        (lambda d: d["params"].update(descriptor="bogus"), r"unknown descriptor 'bogus'"),
        (lambda d: d["params"].update(normalization="bogus"), r"unknown normalization 'bogus'"),
        (
            lambda d: d["params"].update(largest_component="yes"),
            r"largest_component must be of "
            r"type bool",
        ),
        (lambda d: d.pop("params"), r"damaged manifest, 'params' must be an object"),
        (lambda d: d.update(params=[1, 2]), r"damaged manifest, 'params' must be an object"),
        (lambda d: d.update(schema=99), r"index schema 99, this version reads 1"),
    ],
    ids=[
        "k-str",
        "k-float",
        "k-negative",
        "descriptor",
        "normalization",
        "bool",
        "no-params",
        "params-list",
        "schema",
    ],
)
def test_manifest_with_wrong_parameters(index, edit, problem, capsys):
    ds, index = index
    path = _edit_manifest(index, edit)
    _check_all(ds, index, "manifest", path, problem, capsys)


@pytest.mark.parametrize(
    "text",
    ['{"schema": 1, "params": {', "[1, 2, 3]", "\xff\xfe garbage", ""],
    ids=["cut", "list", "binary", "empty"],
)
def test_broken_manifest_json(index, text, capsys):
    ds, index = index
    path = index / "manifest.json"
    if text == "\xff\xfe garbage":
        path.write_bytes(b"\xff\xfe garbage")
    else:
        path.write_text(text)
    _check_all(ds, index, "manifest", path, r"damaged manifest", capsys)


def test_missing_manifest(index, capsys):
    ds, index = index
    (index / "manifest.json").unlink()
    for args in _commands(ds, index, "shapes")[:2]:
        line = _one_line_error(args, capsys)
        assert line == f"error: {index} is not an index (no manifest.json)"


def test_untampered_copy_still_works(index, capsys):
    # the control: the same commands succeed on the intact copy
    ds, index = index
    for args in _commands(ds, index, "shapes"):
        assert main(args) == 0, capsys.readouterr().err
    capsys.readouterr()
    assert IndexStore(index).read()[0]["id"].tolist() == [
        "sphere/s0.off",
        "sphere/s1.off",
        "torus/t0.obj",
        "torus/t1.obj",
    ]
