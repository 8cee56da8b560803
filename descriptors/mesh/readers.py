"""Reading triangle meshes from OBJ, OFF, PLY (ASCII or binary) and STL files.

The readers are plain Python/numpy, not libigl's: libigl 2.6.3's readers trust header counts
and indices, so a 30-byte OFF claiming 10^9 vertices exhausts memory, and out-of-range face
indices are returned and later segfault ``cotmatrix``. Here header counts are checked against
the file size before anything is allocated and face indices against the vertex list; every
malformed file raises :class:`~descriptors.mesh.errors.MeshError` with a one-line message naming
the file and the problem.

This module picks the format and guards size and memory; each format family has its own module
(:mod:`~descriptors.mesh.off`, :mod:`~descriptors.mesh.obj`, :mod:`~descriptors.mesh.ply`,
:mod:`~descriptors.mesh.stl`), sharing the tokenising of :mod:`~descriptors.mesh.tokens`.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from descriptors.common.machine import available_memory
from descriptors.mesh.errors import MeshError
from descriptors.mesh.obj import OBJ_KEYS, read_obj
from descriptors.mesh.off import OFF_MAGIC, read_off
from descriptors.mesh.ply import read_ply
from descriptors.mesh.stl import read_stl

log = logging.getLogger(__name__)

SUPPORTED_FORMATS = (".obj", ".off", ".ply", ".stl")

# Parsing holds the file and its tokens in memory: about this many bytes per byte of file.
_PARSE_BYTES_PER_FILE_BYTE = 12

_READERS = {".off": read_off, ".obj": read_obj, ".ply": read_ply, ".stl": read_stl}


def display_path(path: str | bytes | os.PathLike) -> str:
    """A path as text that can always be printed (undecodable bytes shown as ``\\xNN``)."""
    text = os.fsdecode(path)
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        raw = os.fsencode(text)
        return raw.decode("utf-8", "backslashreplace")


def sniff_format(head: bytes, size: int) -> str | None:
    """The format a file's first bytes announce (``".off"``, ``".ply"``, ``".stl"``) or None.

    OBJ has no magic; a file that announces nothing is read by its extension.
    """
    if head.startswith(b"ply") and head[3:4] in (b"\n", b"\r"):
        return ".ply"
    if len(head) >= 84 and size == 84 + 50 * int(np.frombuffer(head, "<u4", 1, 80)[0]):
        return ".stl"
    if head[:5].lower() == b"solid" and b"facet" in head.lower():
        return ".stl"
    for ln in head.splitlines():
        t = ln.split(b"#", 1)[0].split()
        if t:
            if OFF_MAGIC.match(t[0].upper()):
                return ".off"
            return ".obj" if t[0] in OBJ_KEYS else None
    return None


def _load_bytes(path: Path, name: str) -> bytes:
    try:
        st = path.stat()
    except FileNotFoundError:
        raise MeshError(f"{name}: no such file") from None
    except OSError as exc:
        raise MeshError(f"{name}: cannot access ({exc.strerror})") from None
    if path.is_dir():
        raise MeshError(f"{name}: is a directory, not a mesh file")
    ext = path.suffix.lower()
    if ext not in SUPPORTED_FORMATS:
        raise MeshError(
            f"{name}: unsupported format {display_path(ext) or '(no extension)'!r}; "
            f"supported: {', '.join(SUPPORTED_FORMATS)}"
        )
    if not path.is_file():
        raise MeshError(f"{name}: not a regular file")
    if st.st_size == 0:
        raise MeshError(f"{name}: file is empty")
    avail = available_memory()
    if avail is not None and st.st_size * _PARSE_BYTES_PER_FILE_BYTE > avail:
        raise MeshError(
            f"{name}: {st.st_size / 2**30:.1f} GiB file needs about "
            f"{st.st_size * _PARSE_BYTES_PER_FILE_BYTE / 2**30:.0f} GiB to parse, "
            f"{avail / 2**30:.1f} GiB available"
        )
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise MeshError(f"{name}: cannot read ({exc.strerror})") from None


def read_mesh(path: str | bytes | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a triangle mesh from an OBJ, OFF, PLY (ASCII or binary) or STL file.

    The format is taken from the file's content when it announces one (``OFF``, ``ply``,
    STL), so an OFF file named ``.obj`` is read as OFF (with a warning); otherwise from the
    extension, which must be one of :data:`SUPPORTED_FORMATS`. Polygons are fan-triangulated;
    STL corners at identical positions are merged. Header counts are checked against the file
    size before anything is allocated, and face indices against the vertex list. Nothing else
    is validated here: use :func:`validate_mesh`.

    Parameters
    ----------
    path : path-like or bytes
        Mesh file (bytes and undecodable names are accepted).

    Returns
    -------
    V : (n, 3) float64 array
    F : (m, 3) int64 array

    Raises
    ------
    MeshError
        Missing, empty, truncated, unsupported or malformed file, or faces indexing outside
        the vertex list; the one-line message names the file and the problem.
    """
    path = Path(os.fsdecode(path))
    name = display_path(path)
    data = _load_bytes(path, name)
    ext = path.suffix.lower()
    fmt = sniff_format(data[:4096], len(data)) or ext
    if fmt != ext:
        log.warning(
            "%s: content is %s, not %s: reading it as %s",
            name,
            fmt[1:].upper(),
            ext[1:].upper(),
            fmt[1:].upper(),
        )
    try:
        V, F = _READERS[fmt](data, name)
    except MeshError:
        raise
    except (MemoryError, RecursionError):
        raise MeshError(f"{name}: too large to parse in the available memory") from None
    except (ValueError, IndexError, TypeError, OverflowError) as exc:
        # a malformed file the checks above did not anticipate: still a one-line user error
        raise MeshError(f"{name}: malformed {fmt[1:].upper()} file ({exc})") from None
    V = np.ascontiguousarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.ascontiguousarray(F, dtype=np.int64).reshape(-1, 3)
    if F.shape[0] == 0:
        raise MeshError(f"{name}: no triangles could be read")
    bad = np.flatnonzero(((F < 0) | (F >= len(V))).any(axis=1))
    if bad.size:
        f = int(bad[0])
        raise MeshError(
            f"{name}: face {f} indexes vertex {int(F[f][(F[f] < 0) | (F[f] >= len(V))][0])}, "
            f"out of range for {len(V)} vertices ({bad.size} such faces)"
        )
    return V, F
