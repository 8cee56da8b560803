"""The on-disk index: Parquet tables, a JSON manifest, atomic replacement and a lock file.

An index folder holds

``shapes.parquet``
    One row per indexed shape (see :data:`SHAPES_SCHEMA`); descriptors are list columns.
``spectra.parquet``
    The raw eigenvalues in long form: ``shape`` (id), ``chi``, ``i`` (0-based), ``eigenvalue``.
``failures.parquet``
    Shapes that could not be indexed: ``id``, ``path``, ``sha256``, ``error``.
``manifest.json``
    Parameters (:class:`IndexParams`), package versions, counts, timestamps.
``.lock``
    Held (``fcntl.flock``) while an indexer writes; the kernel releases it when the process
    ends, so a killed indexer leaves no stale lock.

Every file is replaced atomically (written to a temporary file in the same folder, then
``os.replace``). The shapes table is written last and is the commit record: spectra rows of ids
that are not in it are ignored on reading, so a crash between two replacements leaves a
consistent index. No pickle is used anywhere.
"""

from __future__ import annotations

import fcntl
import json
import os
import tempfile
import time
from dataclasses import asdict, dataclass, fields
from importlib import metadata
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

SCHEMA_VERSION = 1
DESCRIPTORS = ("trivial", "multi")

SHAPES_SCHEMA = pa.schema(
    [
        ("id", pa.string()),
        ("path", pa.string()),
        ("sha256", pa.string()),
        ("label", pa.string()),
        ("beta", pa.int32()),
        ("genus", pa.int32()),  # null for non-orientable surfaces
        ("boundary_loops", pa.int32()),
        ("area", pa.float64()),
        ("vertices", pa.int64()),
        ("faces", pa.int64()),
        ("bundles", pa.int32()),  # bundles whose spectra were computed
        ("form", pa.string()),  # form of `descriptor`: "pooled", or "trivial" (β cap, see note)
        ("note", pa.string()),
        ("descriptor", pa.list_(pa.float64())),
        ("descriptor_trivial", pa.list_(pa.float64())),
        ("descriptor_ranked", pa.list_(pa.float64())),  # null unless all bundles were computed
        ("seconds", pa.float64()),
    ]
)
SPECTRA_SCHEMA = pa.schema(
    [("shape", pa.string()), ("chi", pa.string()), ("i", pa.int32()),
     ("eigenvalue", pa.float64())]
)
FAILURES_SCHEMA = pa.schema(
    [("id", pa.string()), ("path", pa.string()), ("sha256", pa.string()), ("error", pa.string())]
)
TABLES = {"shapes": SHAPES_SCHEMA, "spectra": SPECTRA_SCHEMA, "failures": FAILURES_SCHEMA}

VERSIONED_PACKAGES = ("bundledna", "numpy", "scipy", "libigl", "cholespy", "scikit-learn",
                      "pandas", "pyarrow")


class IndexStoreError(ValueError):
    """An index folder that is missing, damaged or was built with other parameters."""


class IndexLockedError(IndexStoreError):
    """Another process is writing the same index folder."""


@dataclass(frozen=True)
class IndexParams:
    """Everything that determines a shape's stored spectra and descriptors.

    Attributes
    ----------
    descriptor : {"trivial", "multi"}
        ``trivial``: classic Shape-DNA, only the trivial bundle is solved. ``multi``: all 2^β
        bundles are solved and the main descriptor is the basis-invariant ``pooled`` form (the
        ``ranked`` form is stored too).
    k : int
        Descriptor values per bundle (``k + 1`` eigenpairs are computed per bundle).
    order : int
        Lagrange element order.
    normalization : str
        ``area``, ``weyl`` or ``none`` (see :mod:`descriptors.shape_dna`).
    reweight : bool
    bc : str
        Boundary condition (``neumann`` or ``dirichlet``).
    generators : str
        Tree–cotree variant.
    max_beta : int
        ``multi`` only: shapes with β above it get the trivial descriptor and a note (2^β
        eigenproblems per shape would be too many).
    largest_component : bool
        Keep the largest component of multi-component meshes instead of failing.
    """

    descriptor: str = "trivial"
    k: int = 50
    order: int = 1
    normalization: str = "area"
    reweight: bool = False
    bc: str = "neumann"
    generators: str = "shortest"
    max_beta: int = 6
    largest_component: bool = False

    def __post_init__(self):
        if self.descriptor not in DESCRIPTORS:
            raise ValueError(
                f"unknown descriptor {self.descriptor!r}; choose from {', '.join(DESCRIPTORS)}"
            )
        if self.k < 1:
            raise ValueError(f"k must be positive, got {self.k}")
        if self.order not in (1, 2, 3):
            raise ValueError(f"order must be 1, 2 or 3, got {self.order}")
        if self.max_beta < 0:
            raise ValueError(f"max_beta must be >= 0, got {self.max_beta}")

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> IndexParams:
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


def package_versions() -> dict:
    """Installed versions of the packages that determine the numbers in an index."""
    out = {}
    for name in VERSIONED_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _atomic_write(path: Path, write) -> None:
    """Call ``write(tmp_path)``, then replace ``path`` by the temporary file atomically."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:  # durable before it becomes visible
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def empty_table(name: str) -> pd.DataFrame:
    """An empty DataFrame with the columns of table ``name``."""
    return TABLES[name].empty_table().to_pandas()


class IndexLock:
    """Exclusive, non-blocking lock on an index folder (context manager).

    Raises :class:`IndexLockedError` at ``__enter__`` when another process (or another open of
    the lock in this process) holds it.
    """

    def __init__(self, folder: str | os.PathLike):
        self.path = Path(folder) / ".lock"
        self._fh = None

    def __enter__(self) -> IndexLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fh = open(self.path, "a+", encoding="utf-8")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "unknown"
            fh.close()
            raise IndexLockedError(
                f"index {self.path.parent} is being written by another indexer (pid {holder}); "
                "wait for it to finish"
            ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        self._fh = fh
        return self

    def __exit__(self, *exc) -> None:
        if self._fh is not None:
            fcntl.flock(self._fh.fileno(), fcntl.LOCK_UN)
            self._fh.close()
            self._fh = None


class IndexStore:
    """Reading and writing the files of one index folder."""

    def __init__(self, folder: str | os.PathLike):
        self.folder = Path(folder)

    @property
    def manifest_path(self) -> Path:
        return self.folder / "manifest.json"

    def table_path(self, name: str) -> Path:
        return self.folder / f"{name}.parquet"

    def exists(self) -> bool:
        return self.manifest_path.is_file()

    def lock(self) -> IndexLock:
        return IndexLock(self.folder)

    # -- manifest ---------------------------------------------------------------------------
    def read_manifest(self) -> dict:
        if not self.exists():
            raise IndexStoreError(f"{self.folder} is not an index (no manifest.json)")
        try:
            doc = json.loads(self.manifest_path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise IndexStoreError(f"{self.manifest_path}: damaged manifest ({exc})") from None
        if doc.get("schema") != SCHEMA_VERSION:
            raise IndexStoreError(
                f"{self.manifest_path}: index schema {doc.get('schema')!r}, "
                f"this version reads {SCHEMA_VERSION}"
            )
        return doc

    def params(self) -> IndexParams:
        return IndexParams.from_dict(self.read_manifest()["params"])

    def write_manifest(self, params: IndexParams, dataset: str | None, counts: dict) -> None:
        created = None
        if self.exists():
            try:
                created = json.loads(self.manifest_path.read_text()).get("created")
            except (OSError, json.JSONDecodeError):
                created = None
        now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        doc = {
            "schema": SCHEMA_VERSION,
            "params": params.as_dict(),
            "dataset": dataset,
            "counts": counts,
            "versions": package_versions(),
            "created": created or now,
            "updated": now,
        }
        text = json.dumps(doc, indent=1, allow_nan=False) + "\n"

        def write(tmp):
            Path(tmp).write_text(text, encoding="utf-8")

        _atomic_write(self.manifest_path, write)

    # -- tables -----------------------------------------------------------------------------
    def read_table(self, name: str) -> pd.DataFrame:
        path = self.table_path(name)
        if not path.is_file():
            return empty_table(name)
        return pq.read_table(path, schema=TABLES[name]).to_pandas()

    def write_table(self, name: str, df: pd.DataFrame) -> None:
        schema = TABLES[name]
        df = df.reindex(columns=schema.names)
        table = pa.Table.from_pandas(df, schema=schema, preserve_index=False)

        def write(tmp):
            pq.write_table(table, tmp)

        self.folder.mkdir(parents=True, exist_ok=True)
        _atomic_write(self.table_path(name), write)

    def read(self) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
        """``(shapes, spectra, failures)``; spectra of uncommitted shapes are dropped."""
        shapes = self.read_table("shapes")
        spectra = self.read_table("spectra")
        failures = self.read_table("failures")
        spectra = spectra[spectra["shape"].isin(shapes["id"])].reset_index(drop=True)
        return shapes, spectra, failures

    def write(self, shapes: pd.DataFrame, spectra: pd.DataFrame, failures: pd.DataFrame) -> None:
        """Replace the three tables; shapes last (it is the commit record)."""
        self.write_table("spectra", spectra)
        self.write_table("failures", failures)
        self.write_table("shapes", shapes)
