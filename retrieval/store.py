"""The on-disk index: Parquet tables, a JSON manifest, atomic replacement and a lock file.

An index folder holds

``shapes.parquet``
    One row per indexed shape (see :data:`SHAPES_SCHEMA`); descriptors are list columns. A
    shape is a surface or a solid (``kind``); a solid's row has its ``volume``, ``tetrahedra``
    and ``boundary_components``, ``area`` its boundary's area, and null ``genus``,
    ``boundary_loops`` and ``faces``. A table written before solids could be indexed has none
    of these three columns nor ``kind``: it is read as surfaces (:data:`ADDED_COLUMNS`).
``spectra.parquet``
    The raw eigenvalues in long form: ``shape`` (id), ``chi``, ``i`` (0-based), ``eigenvalue``.
    ``chi`` is the bundle's χ string; in an index of the connection descriptor the connection
    blocks are ``T<N>`` (the N-th power of the tangent bundle) and ``L<D>`` (degree D).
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
consistent index. Temporaries left by a killed writer are removed by the next lock holder.

Reading trusts nothing in the files: no pickle is used anywhere (the tables are read with
pyarrow only, and the pandas metadata stored in a Parquet file is dropped before conversion, so
it cannot select types or reconstruct objects); each table's columns and types must equal its
schema exactly (an extension type, e.g. a pickled Python object, is a wrong type); pages are
written with CRC checksums, which are verified on reading. A damaged or tampered file raises
:class:`IndexStoreError` naming the file and the problem.
"""

from __future__ import annotations

import fcntl
import json
import numbers
import os
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from descriptors.common.files import atomic_write, temporary_pattern
from descriptors.common.provenance import package_versions
from descriptors.mesh.weld import weld_tolerance
from descriptors.provenance import provenance
from descriptors.signatures.shape_dna import NORMALIZATIONS
from descriptors.topology.generators import GENERATOR_METHODS

SCHEMA_VERSION = 1
DESCRIPTORS = ("trivial", "multi", "connection")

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
        ("bundles", pa.int32()),  # bundles whose full spectra were computed
        # form of `descriptor`: "pooled"; past the β cap "lowest-M" (the M nontrivial bundles of
        # lowest λ₀, pooled) or, with lowest = 0, "trivial" (see note); connection index:
        # "connection-t1-d1,2" (see descriptors.signatures.connection_dna.connection_form)
        ("form", pa.string()),
        ("note", pa.string()),
        ("descriptor", pa.list_(pa.float64())),
        ("descriptor_trivial", pa.list_(pa.float64())),
        ("descriptor_ranked", pa.list_(pa.float64())),  # null unless all bundles were computed
        ("kind", pa.string()),  # "surface" (triangles) or "solid" (tetrahedra)
        ("volume", pa.float64()),  # solids only, as the three below
        ("tetrahedra", pa.int64()),
        ("boundary_components", pa.int32()),
        ("seconds", pa.float64()),
    ]
)
# Columns added to a table after its first version, with the value they have in rows written
# before: an older index reads as it was made (surfaces only)
ADDED_COLUMNS = {
    "shapes": {"kind": "surface", "volume": None, "tetrahedra": None, "boundary_components": None}
}
SPECTRA_SCHEMA = pa.schema(
    [("shape", pa.string()), ("chi", pa.string()), ("i", pa.int32()), ("eigenvalue", pa.float64())]
)
FAILURES_SCHEMA = pa.schema(
    [("id", pa.string()), ("path", pa.string()), ("sha256", pa.string()), ("error", pa.string())]
)
TABLES = {"shapes": SHAPES_SCHEMA, "spectra": SPECTRA_SCHEMA, "failures": FAILURES_SCHEMA}


class IndexStoreError(ValueError):
    """An index folder that is missing, damaged or was built with other parameters."""


class IndexLockedError(IndexStoreError):
    """Another process is writing the same index folder."""


@dataclass(frozen=True)
class IndexParams:
    """Everything that determines a shape's stored spectra and descriptors.

    Attributes
    ----------
    descriptor : {"trivial", "multi", "connection"}
        ``trivial``: classic Shape-DNA, only the trivial bundle is solved. ``multi``: all 2^β
        bundles are solved and the main descriptor is the basis-invariant ``pooled`` form (the
        ``ranked`` form is stored too). ``connection``: the trivial bundle, the tangent bundle
        TM and, on β = 0, the bundles L_1, L_2 of degrees 1 and 2
        (:func:`descriptors.signatures.connection_dna.connection_descriptor`, its defaults);
        orientable surfaces only (a non-orientable surface or a solid becomes a failure
        record); ``max_beta`` and ``lowest`` do not apply.
    k : int
        Descriptor values per bundle (``k + 1`` eigenpairs are computed per bundle).
    order : int
        Lagrange element order.
    normalization : str
        ``area``, ``weyl`` or ``none`` (see :mod:`descriptors.signatures.shape_dna`).
    reweight : bool
    bc : str
        Boundary condition (``neumann`` or ``dirichlet``).
    generators : str
        Tree–cotree variant.
    max_beta : int
        ``multi`` only: shapes with β above it do not get all 2^β bundles (that many
        eigenproblems per shape would be too many) but the ``lowest`` form, and a note.
    lowest : int
        ``multi`` only, past ``max_beta``: the descriptor pools the spectra of the ``lowest``
        nontrivial bundles of smallest λ₀
        (:func:`descriptors.signatures.lowest_bundles.lowest_bundles`,
        O(β² + lowest · β + lowest²) one-eigenpair solves), form ``lowest-M``. 0: the
        trivial descriptor only, as before this parameter existed (manifests without it read
        as 0, so older indexes keep their meaning).
    largest_component : bool
        Keep the largest component of multi-component meshes instead of failing.
    weld : float or None
        Merge vertices closer than this fraction of the bounding-box diagonal before anything
        else (:func:`descriptors.mesh.weld.weld_vertices`); ``None``: no welding. Surfaces
        only: a tetrahedral mesh file is read as it is.
    tetrahedralize : float or None
        Fill every closed surface of the dataset with tetrahedra of this edge length (a
        fraction of the bounding-box diagonal, :func:`descriptors.mesh.tetrahedralize.
        tetrahedralize`) and index the solid; surfaces with a boundary stay surfaces (with a
        note). ``None``: surfaces are indexed as surfaces. Tetrahedral mesh files are solids
        either way.
    """

    descriptor: str = "trivial"
    k: int = 50
    order: int = 1
    normalization: str = "area"
    reweight: bool = False
    bc: str = "neumann"
    generators: str = "shortest"
    max_beta: int = 6
    lowest: int = 8
    largest_component: bool = False
    weld: float | None = None
    tetrahedralize: float | None = None

    def __post_init__(self):
        self._check_types()
        if self.weld is not None:
            weld_tolerance(self.weld)  # a negative or non-finite value is a ValueError
        if self.tetrahedralize is not None and not 0 < self.tetrahedralize < float("inf"):
            raise ValueError(
                f"tetrahedralize edge length must be positive, got {self.tetrahedralize}"
            )
        if self.descriptor not in DESCRIPTORS:
            raise ValueError(
                f"unknown descriptor {self.descriptor!r}; choose from {', '.join(DESCRIPTORS)}"
            )
        if self.descriptor == "connection" and self.tetrahedralize is not None:
            raise ValueError(
                "the connection descriptor is defined on surfaces: it cannot be combined with "
                "tetrahedralize"
            )
        if self.k < 1:
            raise ValueError(f"k must be positive, got {self.k}")
        if self.order not in (1, 2, 3):
            raise ValueError(f"order must be 1, 2 or 3, got {self.order}")
        if self.max_beta < 0:
            raise ValueError(f"max_beta must be >= 0, got {self.max_beta}")
        if self.lowest < 0:
            raise ValueError(f"lowest must be >= 0, got {self.lowest}")
        if self.normalization not in NORMALIZATIONS:
            raise ValueError(
                f"unknown normalization {self.normalization!r}; choose from "
                f"{', '.join(NORMALIZATIONS)}"
            )
        if self.generators not in GENERATOR_METHODS:
            raise ValueError(
                f"unknown generators {self.generators!r}; choose from "
                f"{', '.join(GENERATOR_METHODS)}"
            )

    def _check_types(self) -> None:
        # a manifest is user-editable JSON: "k": "50" or "k": 5.5 must be a clear error, not a
        # TypeError deep inside a comparison
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type == "int":
                ok = isinstance(v, numbers.Integral) and not isinstance(v, bool)
            elif f.type == "bool":
                ok = isinstance(v, bool)
            elif f.type == "float | None":
                ok = v is None or (isinstance(v, numbers.Real) and not isinstance(v, bool))
            else:
                ok = isinstance(v, str)
            if not ok:
                raise ValueError(f"parameter {f.name} must be of type {f.type}, got {v!r}")

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> IndexParams:
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


def remove_stale_temporaries(folder: Path) -> list[Path]:
    """Delete the temporaries of :func:`~descriptors.common.files.atomic_write` left by a
    killed writer.

    Only the lock holder may call this (another writer's temporaries are live).
    """
    gone = []
    for name in (*TABLES, "manifest"):
        suffix = "json" if name == "manifest" else "parquet"
        for tmp in folder.glob(temporary_pattern(f"{name}.{suffix}")):
            try:
                tmp.unlink()
                gone.append(tmp)
            except OSError:
                pass
    return gone


def _short(exc: BaseException) -> str:
    text = " ".join((str(exc).strip() or type(exc).__name__).split())
    return text if len(text) <= 200 else text[:197] + "..."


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
        except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
            raise IndexStoreError(
                f"{self.manifest_path}: damaged manifest, not valid JSON ({_short(exc)})"
            ) from None
        except OSError as exc:
            raise IndexStoreError(f"{self.manifest_path}: cannot read ({_short(exc)})") from None
        if not isinstance(doc, dict):
            raise IndexStoreError(
                f"{self.manifest_path}: damaged manifest, expected a JSON object, "
                f"got {type(doc).__name__}"
            )
        if doc.get("schema") != SCHEMA_VERSION:
            raise IndexStoreError(
                f"{self.manifest_path}: index schema {doc.get('schema')!r}, "
                f"this version reads {SCHEMA_VERSION}"
            )
        return doc

    def params(self) -> IndexParams:
        """The :class:`IndexParams` of the manifest (validated: types and allowed values)."""
        params = self.read_manifest().get("params")
        if not isinstance(params, dict):
            raise IndexStoreError(
                f"{self.manifest_path}: damaged manifest, 'params' must be an object, "
                f"got {params!r:.60}"
            )
        # written before `lowest` existed: those indexes gave capped shapes the trivial
        # descriptor, which is lowest = 0 (a default of 8 would mix two kinds of rows)
        params = {"lowest": 0, **params}
        try:
            return IndexParams.from_dict(params)
        except (TypeError, ValueError) as exc:
            raise IndexStoreError(
                f"{self.manifest_path}: invalid parameters ({_short(exc)})"
            ) from None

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
            "provenance": provenance(),
            "created": created or now,
            "updated": now,
        }
        text = json.dumps(doc, indent=1, allow_nan=False) + "\n"

        def write(tmp):
            Path(tmp).write_text(text, encoding="utf-8")

        atomic_write(self.manifest_path, write, durable=True)

    # -- tables -----------------------------------------------------------------------------
    def read_table(self, name: str) -> pd.DataFrame:
        """Table ``name`` as a DataFrame (empty if the file does not exist).

        Raises
        ------
        IndexStoreError
            The file is not a readable Parquet table (garbage, truncated, checksum mismatch) or
            its columns or types differ from the schema.
        """
        path = self.table_path(name)
        if not path.is_file():
            return empty_table(name)
        schema = TABLES[name]
        hint = "re-index into a new --out folder"
        try:
            pf = pq.ParquetFile(path, page_checksum_verification=True)
            found = pf.schema_arrow
        except (pa.ArrowException, OSError, ValueError) as exc:
            raise IndexStoreError(
                f"{path}: damaged table, not a readable Parquet file ({_short(exc)}); {hint}"
            ) from None
        added = ADDED_COLUMNS.get(name, {})
        # all added columns absent: a table of an older index, read with their old values
        old = bool(added) and not any(n in found.names for n in added)
        try:
            table = self._read_checked(path, pf, found, schema, hint, added if old else {})
        finally:
            pf.close()
        for col, value in added.items() if old else ():
            if value is not None:
                table[col] = value
        return table

    @staticmethod
    def _read_checked(path, pf, found, schema, hint, absent) -> pd.DataFrame:
        """The table, its columns and types checked; ``absent`` columns come back empty."""
        missing = [n for n in schema.names if n not in found.names and n not in absent]
        extra = [n for n in found.names if n not in schema.names]
        if missing or extra:
            what = (
                f"missing column(s) {', '.join(missing)}"
                if missing
                else f"unexpected column(s) {', '.join(extra)}"
            )
            raise IndexStoreError(f"{path}: damaged table, {what}; {hint}")
        for want in schema:
            if want.name in absent:
                continue
            got = found.field(want.name)
            ext = (got.metadata or {}).get(b"ARROW:extension:name")
            if got.type != want.type or ext is not None:
                kind = f"extension type {ext.decode(errors='replace')!r}" if ext else got.type
                raise IndexStoreError(
                    f"{path}: damaged table, column {want.name} has type {kind}, expected "
                    f"{want.type}; {hint}"
                )
        present = [n for n in schema.names if n not in absent]
        try:
            table = pf.read(columns=present)
        except (pa.ArrowException, OSError, ValueError) as exc:
            raise IndexStoreError(
                f"{path}: damaged table, cannot read its data ({_short(exc)}); {hint}"
            ) from None
        columns = [
            pa.nulls(table.num_rows, f.type) if f.name in absent else table.column(f.name)
            for f in schema
        ]
        # drop the stored pandas metadata: conversion follows the schema only
        table = pa.Table.from_arrays(columns, schema=schema)
        return table.to_pandas()

    def write_table(self, name: str, df: pd.DataFrame) -> None:
        schema = TABLES[name]
        df = df.reindex(columns=schema.names)
        table = pa.Table.from_pandas(df, schema=schema, preserve_index=False)

        def write(tmp):
            pq.write_table(table, str(tmp), write_page_checksum=True)

        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write(self.table_path(name), write, durable=True)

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
