"""Datasets of meshes: a folder tree (first-level folder = class label) or a CSV manifest.

A dataset resolves to a :class:`pandas.DataFrame` with one row per mesh file and the columns
``id`` (unique, readable: the path relative to the dataset root or as written in the manifest),
``path`` (absolute), ``label`` (str or None) and ``sha256`` (hex digest of the file's bytes, the
cache key of an index).

A mesh file is a surface (OBJ, OFF, PLY, STL) or a solid (a tetrahedral mesh: Gmsh ``.msh``,
Medit ``.mesh``, VTK ``.vtk``/``.vtu``, TetGen); a dataset may mix them. A TetGen mesh is the
pair ``NAME.node`` + ``NAME.ele``: a folder lists it once, by its ``.ele`` file, and its hash
covers both files.

CSV manifests have a header with at least ``path`` and optionally ``label`` and ``id`` (default
id: the path as written). Relative paths are
resolved against the folder that contains the manifest file (so a manifest can be moved together
with its meshes); absolute paths are taken as they are. An empty label means "no label".
"""

from __future__ import annotations

import csv
import hashlib
import logging
import os
from pathlib import Path

import pandas as pd

from descriptors.mesh.readers import SUPPORTED_FORMATS
from descriptors.mesh.solid_readers import SOLID_FORMATS

log = logging.getLogger(__name__)

# the suffixes a folder is scanned for; a TetGen pair is found by its .ele
MESH_SUFFIXES = SUPPORTED_FORMATS + tuple(s for s in SOLID_FORMATS if s != ".node")
COLUMNS = ("id", "path", "label", "sha256")

# the two files of a TetGen mesh
_TETGEN = (".node", ".ele")


class DatasetError(ValueError):
    """A dataset that cannot be read (missing folder, bad manifest, duplicate entries)."""


def file_sha256(path: str | os.PathLike, chunk: int = 1 << 20) -> str:
    """Hex SHA-256 of a mesh file's bytes (of both files, ``.node`` then ``.ele``, for a
    TetGen mesh: either may be named)."""
    path = Path(path)
    parts = [path]
    if path.suffix.lower() in _TETGEN:
        parts = [path.with_suffix(s) for s in _TETGEN]
    h = hashlib.sha256()
    for part in parts:
        with open(part, "rb") as fh:
            while block := fh.read(chunk):
                h.update(block)
    return h.hexdigest()


def _from_folder(root: Path) -> list[tuple[str, Path, str | None]]:
    rows = []
    for p in sorted(root.rglob("*")):
        if not p.is_file() or p.suffix.lower() not in MESH_SUFFIXES:
            continue
        if any(part.startswith(".") for part in p.relative_to(root).parts):
            continue  # hidden folders, e.g. an index written inside the dataset
        rel = p.relative_to(root)
        # a file directly in the root has no class folder, hence no label
        label = rel.parts[0] if len(rel.parts) > 1 else None
        rows.append((rel.as_posix(), p.resolve(), label))
    return rows


def _from_manifest(manifest: Path) -> list[tuple[str, Path, str | None]]:
    base = manifest.resolve().parent
    with open(manifest, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames is None or "path" not in [f.strip() for f in reader.fieldnames]:
            raise DatasetError(f"{manifest}: a manifest needs a header with a 'path' column")
        rows = []
        for line, rec in enumerate(reader, start=2):
            rec = {(k or "").strip(): (v or "").strip() for k, v in rec.items()}
            raw = rec.get("path", "")
            if not raw:
                raise DatasetError(f"{manifest}:{line}: empty path")
            p = Path(raw)
            full = p if p.is_absolute() else base / p
            rows.append((rec.get("id") or raw, full.resolve(), rec.get("label") or None))
    return rows


def _sha256_or_none(path: str) -> str | None:
    # a file listed but unreadable (vanished after listing, permissions) has no cache key; the
    # indexer then records why it could not be read
    try:
        return file_sha256(path)
    except OSError as exc:
        log.warning("%s: cannot hash (%s)", path, exc.strerror or exc)
        return None


def load_dataset(
    source: str | os.PathLike, hash_files: bool = True, missing: str = "error"
) -> pd.DataFrame:
    """Table of the meshes of a dataset.

    Parameters
    ----------
    source : path-like
        A folder (meshes anywhere below it; the first-level folder name is the label) or a
        ``.csv`` manifest with columns ``path[,label]``.
    hash_files : bool
        Compute the ``sha256`` column (the index's cache key).
    missing : {"error", "keep"}
        What to do with manifest entries whose file does not exist: raise, or keep their rows
        (``sha256`` None) so that the caller can report each one (the indexer records them as
        failures). With ``"keep"`` a file that cannot be hashed also gets ``sha256`` None.

    Returns
    -------
    pandas.DataFrame
        Columns ``id, path, label, sha256``, sorted by ``id``.

    Raises
    ------
    DatasetError
        Missing source, a manifest entry whose file does not exist (``missing="error"``),
        duplicate ids, or no meshes.
    """
    if missing not in ("error", "keep"):
        raise ValueError(f"missing must be 'error' or 'keep', got {missing!r}")
    source = Path(source)
    if not source.exists():
        raise DatasetError(f"dataset {source} does not exist")
    if source.is_dir():
        rows = _from_folder(source)
    elif source.suffix.lower() == ".csv":
        rows = _from_manifest(source)
    else:
        raise DatasetError(f"dataset {source} is neither a folder nor a .csv manifest")
    if not rows:
        raise DatasetError(f"dataset {source} contains no mesh files ({', '.join(MESH_SUFFIXES)})")
    absent = [str(p) for _, p, _ in rows if not p.is_file()]
    if absent and missing == "error":
        raise DatasetError(f"{len(absent)} manifest entries do not exist, e.g. {absent[0]}")
    if absent:
        log.warning(
            "dataset %s: %d listed files do not exist, e.g. %s", source, len(absent), absent[0]
        )
    df = pd.DataFrame(
        {
            "id": [r[0] for r in rows],
            "path": [str(r[1]) for r in rows],
            "label": pd.array([r[2] for r in rows], dtype=object),
        }
    )
    dup = df["id"][df["id"].duplicated()]
    if len(dup):
        raise DatasetError(f"dataset {source} lists {dup.iloc[0]!r} more than once")
    if not hash_files:
        df["sha256"] = None
    elif missing == "keep":
        df["sha256"] = [_sha256_or_none(p) for p in df["path"]]
    else:
        df["sha256"] = [file_sha256(p) for p in df["path"]]
    log.info("dataset %s: %d meshes, %d labels", source, len(df), df["label"].nunique())
    return df.sort_values("id", kind="stable").reset_index(drop=True)
