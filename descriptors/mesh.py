"""Reading, validating and measuring triangle meshes.

The readers are plain Python/numpy (no libigl: its readers allocate what a header claims and
return out-of-range faces that crash later calls); every malformed file raises
:class:`MeshError` with a one-line message naming the file and the problem.

Everything downstream trusts the arrays this module hands out: ``V`` is an ``(n, 3)`` float64
array of finite coordinates, ``F`` an ``(m, 3)`` int64 array of distinct in-range vertex indices
of faces with positive area, every vertex is referenced, and the surface is a connected
edge- and vertex-manifold.
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .resources import available_memory
from .topology import EdgeTopology, boundary_loops, edge_topology, orientation

log = logging.getLogger(__name__)

SUPPORTED_FORMATS = (".obj", ".off", ".ply", ".stl")

# A face whose area is below this fraction of the squared bounding-box diagonal is degenerate
# for the FEM: its local stiffness blows up and the factorization loses all accuracy.
DEGENERATE_AREA = 1e-14

# Faces above the zero-area threshold are accepted however thin; below this smallest angle a
# warning names the worst one (P1 stiffness entries grow like cot θ, but the factorization of
# A − σB stays accurate: tests/robustness/test_meshes.py checks residuals on a 0.006° sliver).
SLIVER_ANGLE_DEGREES = 1.0


class MeshError(ValueError):
    """A mesh the mathematics cannot take, with a one-line message naming the problem."""


@dataclass(frozen=True)
class MeshInfo:
    """Counts and invariants of a validated mesh.

    ``genus`` is ``None`` for a non-orientable surface; ``beta`` is the rank of
    H^1(M; Z2), so the mesh carries ``2**beta`` real line bundles.
    """

    vertices: int
    faces: int
    components: int
    boundary_loops: int
    euler_characteristic: int
    orientable: bool
    genus: int | None
    beta: int
    area: float

    def as_dict(self) -> dict:
        """The JSON form used by the command line (DESIGN.md §6)."""
        return {
            "vertices": self.vertices,
            "faces": self.faces,
            "components": self.components,
            "boundary_loops": self.boundary_loops,
            "euler_characteristic": self.euler_characteristic,
            "orientable": self.orientable,
            "genus": self.genus,
            "beta": self.beta,
            "area": self.area,
        }


# ---------------------------------------------------------------------------------------------
# Reading. The readers below are plain Python/numpy: libigl's readers trust header counts and
# indices (a 30-byte OFF claiming 10^9 vertices exhausts memory; out-of-range faces are
# returned and crash cotmatrix later: /work/shared/FACTS.md), so libigl is not used for
# reading at all. Every failure is a MeshError; tokens are parsed with numpy's correctly
# rounded string-to-double conversion, so ASCII files are read exactly (as float64).
# ---------------------------------------------------------------------------------------------

# Minimal bytes per element of an ASCII file ("0 0 0\n", "3 0 1 2\n"): a header promising more
# elements than the file can hold is truncated or forged and is refused before any allocation.
_MIN_ASCII_VERTEX, _MIN_ASCII_FACE = 6, 8

# Parsing holds the file and its tokens in memory: about this many bytes per byte of file.
_PARSE_BYTES_PER_FILE_BYTE = 12

_OFF_MAGIC = re.compile(rb"^(ST)?C?N?OFF$")
_OBJ_KEYS = (b"v", b"vt", b"vn", b"f", b"o", b"g", b"s", b"mtllib", b"usemtl")

_PLY_TYPES = {
    b"char": "i1",
    b"int8": "i1",
    b"uchar": "u1",
    b"uint8": "u1",
    b"short": "i2",
    b"int16": "i2",
    b"ushort": "u2",
    b"uint16": "u2",
    b"int": "i4",
    b"int32": "i4",
    b"uint": "u4",
    b"uint32": "u4",
    b"float": "f4",
    b"float32": "f4",
    b"double": "f8",
    b"float64": "f8",
}


def display_path(path: str | bytes | os.PathLike) -> str:
    """A path as text that can always be printed (undecodable bytes shown as ``\\xNN``)."""
    text = os.fsdecode(path)
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        raw = os.fsencode(text)
        return raw.decode("utf-8", "backslashreplace")


def _floats(tokens, what: str, name: str) -> np.ndarray:
    try:
        return np.array(tokens, dtype=np.bytes_).astype(np.float64)
    except (ValueError, OverflowError, TypeError):
        bad = _first_bad(tokens, float)
        raise MeshError(f"{name}: {what}: not a number: {bad}") from None


def _ints(tokens, what: str, name: str) -> np.ndarray:
    try:
        return np.array(tokens, dtype=np.bytes_).astype(np.int64)
    except (ValueError, OverflowError, TypeError):
        bad = _first_bad(tokens, int)
        raise MeshError(f"{name}: {what}: not an integer index: {bad}") from None


def _first_bad(tokens, conv) -> str:
    flat = np.asarray(tokens, dtype=np.bytes_).ravel()
    for t in flat:
        try:
            v = conv(t)
            if conv is int and not -(2**62) < v < 2**62:
                raise ValueError
        except ValueError:
            return repr(bytes(t[:24]))[1:]
    return "?"


def _count(token: bytes, what: str, name: str) -> int:
    try:
        n = int(token)
    except ValueError:
        raise MeshError(f"{name}: malformed header: {what} count {repr(token[:24])[1:]}") from None
    if n < 0:
        raise MeshError(f"{name}: negative {what} count {n} in header")
    return n


def _require_text(data: bytes, name: str, kind: str) -> None:
    if b"\0" in data[:65536]:
        raise MeshError(f"{name}: not a text {kind} file (binary data)")


def _triangulate(counts: np.ndarray, flat: np.ndarray, name: str) -> np.ndarray:
    """Fan-triangulate polygons given as ``counts`` and their concatenated vertex lists."""
    if counts.size and counts.min() < 3:
        f = int(np.argmax(counts < 3))
        raise MeshError(f"{name}: face {f} has {int(counts[f])} vertices (at least 3 needed)")
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    ntri = counts - 2
    poly = np.repeat(np.arange(len(counts)), ntri)
    j = np.arange(int(ntri.sum())) - np.repeat(np.cumsum(ntri) - ntri, ntri)
    s = start[poly]
    return np.column_stack([flat[s], flat[s + j + 1], flat[s + j + 2]])


def _lines(data: bytes, comment: bytes | None = b"#") -> list[list[bytes]]:
    """Non-empty lines split into tokens, with comments (from ``comment`` on) removed."""
    out = []
    for ln in data.splitlines():
        if comment is not None and comment in ln:
            ln = ln.split(comment, 1)[0]
        t = ln.split()
        if t:
            out.append(t)
    return out


def _faces_from_rows(rows: list[list[bytes]], name: str, counted: bool) -> np.ndarray:
    """Faces from token rows: ``n i0 .. in-1 [extra]`` (counted, OFF/PLY) or ``i0 .. in-1``."""
    if counted:
        if rows and all(len(r) >= 4 and r[0] == b"3" for r in rows):
            return _ints([r[1:4] for r in rows], "faces", name).reshape(-1, 3)
        counts = _ints([r[0] for r in rows], "face vertex counts", name)
        if counts.size and counts.min() < 0:
            raise MeshError(f"{name}: negative face vertex count {int(counts.min())}")
        short = [i for i, r in enumerate(rows) if len(r) < 1 + int(counts[i])]
        if short:
            raise MeshError(f"{name}: face {short[0]} lists fewer indices than its count")
        items = [t for r, c in zip(rows, counts, strict=True) for t in r[1 : 1 + int(c)]]
        flat = _ints(items, "faces", name)
    else:
        counts = np.array([len(r) for r in rows], dtype=np.int64)
        flat = _ints([t for r in rows for t in r], "faces", name)
    return _triangulate(counts, flat, name)


def _read_off(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    _require_text(data, name, "OFF")
    rows = _lines(data)
    if not rows or not _OFF_MAGIC.match(rows[0][0].upper()):
        raise MeshError(f"{name}: not an OFF file (missing 'OFF' header)")
    # COFF/NOFF/STOFF: colour, normal and texture columns follow the coordinates (ignored)
    head = rows[0][1:] if len(rows[0]) > 1 else (rows[1] if len(rows) > 1 else [])
    body = rows[1:] if len(rows[0]) > 1 else rows[2:]
    if len(head) < 2:
        raise MeshError(f"{name}: malformed OFF header (expected 'vertices faces edges')")
    nv = _count(head[0], "vertex", name)
    nf = _count(head[1], "face", name)
    if _MIN_ASCII_VERTEX * nv + _MIN_ASCII_FACE * nf > len(data):
        raise MeshError(
            f"{name}: truncated: the header announces {nv} vertices and {nf} faces, "
            f"more than a {len(data)}-byte file can hold"
        )
    if len(body) < nv + nf:
        raise MeshError(
            f"{name}: truncated: the header announces {nv} vertices and {nf} faces, "
            f"the file has {len(body)} data lines"
        )
    vrows = body[:nv]
    if any(len(r) < 3 for r in vrows):
        i = next(i for i, r in enumerate(vrows) if len(r) < 3)
        raise MeshError(f"{name}: vertex {i} has fewer than 3 coordinates")
    V = _floats([r[:3] for r in vrows], "vertex coordinates", name).reshape(-1, 3)
    F = _faces_from_rows(body[nv : nv + nf], name, counted=True)
    return V, F


def _read_obj(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    _require_text(data, name, "OBJ")
    vtok, frows, fbase = [], [], []
    for t in _lines(data):
        key = t[0]
        if key == b"v":
            if len(t) < 4:
                raise MeshError(f"{name}: vertex {len(vtok)} has fewer than 3 coordinates")
            vtok.append(t[1:4])
        elif key == b"f":
            frows.append([x.split(b"/", 1)[0] for x in t[1:]])
            fbase.append(len(vtok))
    if not vtok and not frows:
        raise MeshError(f"{name}: no vertices or faces found (not an OBJ file?)")
    V = _floats(vtok, "vertex coordinates", name).reshape(-1, 3)
    if not frows:
        raise MeshError(f"{name}: no triangles could be read")
    if all(len(r) == 3 for r in frows):
        counts = np.full(len(frows), 3, dtype=np.int64)
    else:
        counts = np.array([len(r) for r in frows], dtype=np.int64)
    flat = _ints([x for r in frows for x in r], "faces", name)
    # OBJ indices are 1-based; negative ones count back from the last vertex defined so far
    base = np.repeat(np.asarray(fbase, dtype=np.int64), counts)
    if (flat == 0).any():
        f = int(np.repeat(np.arange(len(counts)), counts)[np.argmax(flat == 0)])
        raise MeshError(f"{name}: face {f} uses vertex index 0 (OBJ indices start at 1)")
    flat = np.where(flat > 0, flat - 1, base + flat)
    return V, _triangulate(counts, flat, name)


def _ply_header(data: bytes, name: str):
    end = data.find(b"end_header", 0, 1 << 20)
    if end < 0:
        raise MeshError(f"{name}: malformed PLY header (no end_header)")
    nl = data.find(b"\n", end)
    body_start = len(data) if nl < 0 else nl + 1
    fmt, elements = None, []
    for raw in data[:end].splitlines()[1:]:
        t = raw.split()
        if not t or t[0] in (b"comment", b"obj_info"):
            continue
        if t[0] == b"format" and len(t) >= 2:
            fmt = t[1]
        elif t[0] == b"element" and len(t) >= 3:
            elements.append((t[1], _count(t[2], t[1].decode("latin-1"), name), []))
        elif t[0] == b"property" and elements:
            if len(t) >= 5 and t[1] == b"list" and t[2] in _PLY_TYPES and t[3] in _PLY_TYPES:
                elements[-1][2].append((t[4], "list", _PLY_TYPES[t[2]], _PLY_TYPES[t[3]]))
            elif len(t) >= 3 and t[1] in _PLY_TYPES:
                elements[-1][2].append((t[2], "scalar", _PLY_TYPES[t[1]], None))
            else:
                raise MeshError(f"{name}: malformed PLY property line {repr(raw[:40])[1:]}")
        else:
            raise MeshError(f"{name}: malformed PLY header line {repr(raw[:40])[1:]}")
    if fmt not in (b"ascii", b"binary_little_endian", b"binary_big_endian"):
        raise MeshError(f"{name}: unsupported PLY format {fmt!r}")
    return fmt, elements, body_start


def _read_ply(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    if not data.startswith(b"ply"):
        raise MeshError(f"{name}: not a PLY file (missing 'ply' magic)")
    fmt, elements, pos = _ply_header(data, name)
    binary = fmt != b"ascii"
    order = "<" if fmt == b"binary_little_endian" else ">"
    need = 0
    for _, n, props in elements:
        # a list costs at least its count (binary) or one token (ASCII)
        per = sum(np.dtype(p[2]).itemsize for p in props) if binary else 2 * len(props)
        need += n * max(per, 1)
    if need > len(data) - pos:
        counts = ", ".join(f"{n} {e.decode('latin-1')}" for e, n, _ in elements)
        raise MeshError(
            f"{name}: truncated: the PLY header announces {counts}, "
            f"more than a {len(data)}-byte file can hold"
        )
    names = [e for e, _, _ in elements]
    if b"vertex" not in names or b"face" not in names:
        raise MeshError(f"{name}: PLY file without vertex or face element")
    V = F = None
    rows = _lines(data[pos:], comment=None) if not binary else None
    line = 0
    for ename, n, props in elements:
        pnames = [p[0] for p in props]
        if binary:
            block, pos = _ply_binary_element(data, pos, n, props, order, name, ename)
        else:
            if line + n > len(rows):
                raise MeshError(
                    f"{name}: truncated: fewer {ename.decode('latin-1')} lines than announced"
                )
            block, line = rows[line : line + n], line + n
        if ename == b"vertex":
            if not all(c in pnames for c in (b"x", b"y", b"z")):
                raise MeshError(f"{name}: PLY vertex element without x, y, z")
            cols = [pnames.index(c) for c in (b"x", b"y", b"z")]
            if any(p[1] == "list" for p in props):
                raise MeshError(f"{name}: unsupported PLY vertex element with a list property")
            if binary:
                V = np.column_stack([block[props[c][0].decode("latin-1")] for c in cols])
                V = V.astype(np.float64)
            else:
                if any(len(r) != len(props) for r in block):
                    raise MeshError(f"{name}: malformed PLY vertex line")
                V = _floats([[r[c] for c in cols] for r in block], "vertex coordinates", name)
                V = V.reshape(-1, 3)
        elif ename == b"face":
            lists = [i for i, p in enumerate(props) if p[1] == "list"]
            key = next(
                (i for i in lists if props[i][0] in (b"vertex_indices", b"vertex_index")),
                lists[0] if lists else None,
            )
            if key is None:
                raise MeshError(f"{name}: PLY face element without a vertex index list")
            if binary:
                counts, flat = block[key]
            else:
                if any(p[1] == "list" for i, p in enumerate(props) if i != key) or key != 0:
                    # only the common layout: the index list first (scalars after it ignored)
                    raise MeshError(f"{name}: unsupported ASCII PLY face layout")
                F = _faces_from_rows(block, name, counted=True)
                continue
            F = _triangulate(counts, flat, name)
    return V, F


def _ply_binary_element(data, pos, n, props, order, name, ename):
    """Rows of one binary PLY element: a structured array, or per-list (counts, flat)."""
    if all(p[1] == "scalar" for p in props):
        dt = np.dtype([(p[0].decode("latin-1"), order + p[2]) for p in props])
        if pos + n * dt.itemsize > len(data):
            raise MeshError(f"{name}: truncated: the {ename.decode('latin-1')} data ends early")
        return np.frombuffer(data, dtype=dt, count=n, offset=pos), pos + n * dt.itemsize
    # fast path: a single list property holding triangles, as written by every exporter
    if len(props) == 1 and props[0][1] == "list":
        _, _, ct, it = props[0]
        dt = np.dtype([("n", order + ct), ("i", order + it, (3,))])
        if pos + n * dt.itemsize <= len(data):
            rec = np.frombuffer(data, dtype=dt, count=n, offset=pos)
            if (rec["n"] == 3).all():
                flat = rec["i"].astype(np.int64).ravel()
                return {0: (np.full(n, 3, np.int64), flat)}, pos + n * dt.itemsize
    # general layout, row by row (bounded by the file size checked above)
    out = {i: ([], []) for i, p in enumerate(props) if p[1] == "list"}
    for _ in range(n):
        for i, (_, kind, t1, t2) in enumerate(props):
            size = np.dtype(t1).itemsize
            if pos + size > len(data):
                raise MeshError(f"{name}: truncated: the face data ends early")
            val = np.frombuffer(data, dtype=order + t1, count=1, offset=pos)[0]
            pos += size
            if kind == "list":
                c = int(val)
                if c < 0:
                    raise MeshError(f"{name}: negative list length in PLY data")
                isz = np.dtype(t2).itemsize
                if pos + c * isz > len(data):
                    raise MeshError(f"{name}: truncated: the face data ends early")
                out[i][0].append(c)
                out[i][1].append(np.frombuffer(data, dtype=order + t2, count=c, offset=pos))
                pos += c * isz
    res = {}
    for i, (c, items) in out.items():
        flat = np.concatenate(items).astype(np.int64) if items else np.zeros(0, np.int64)
        res[i] = (np.asarray(c, dtype=np.int64), flat)
    return res, pos


def _read_stl(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    if len(data) >= 84:
        n = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
        if len(data) == 84 + 50 * n:
            rec = np.frombuffer(
                data,
                dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                count=n,
                offset=84,
            )
            P = rec["v"].reshape(-1, 3).astype(np.float64)
            return _merge_stl(P, name)
    if data[:5].lower() != b"solid" or b"\0" in data[:65536]:
        if len(data) < 84:
            raise MeshError(f"{name}: truncated binary STL ({len(data)} bytes)")
        raise MeshError(
            f"{name}: truncated or corrupt binary STL: the header announces {n} triangles "
            f"({84 + 50 * n} bytes), the file has {len(data)} bytes"
        )
    rows = _lines(data, comment=None)
    if not any(t[0].lower() == b"endsolid" for t in rows[-3:]):
        raise MeshError(f"{name}: truncated ASCII STL (no 'endsolid' at the end)")
    toks = [t[1:4] for t in rows if t[0].lower() == b"vertex"]
    if any(len(t) < 3 for t in toks):
        raise MeshError(f"{name}: STL vertex with fewer than 3 coordinates")
    if not toks or len(toks) % 3:
        raise MeshError(f"{name}: ASCII STL with {len(toks)} vertices (not a multiple of 3)")
    return _merge_stl(_floats(toks, "vertex coordinates", name).reshape(-1, 3), name)


def _merge_stl(P: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    # STL stores each triangle's corners separately: merge exactly equal positions
    if P.size == 0:
        raise MeshError(f"{name}: no triangles could be read")
    V, inv = np.unique(P, axis=0, return_inverse=True)
    return V, inv.reshape(-1, 3).astype(np.int64)


_READERS = {".off": _read_off, ".obj": _read_obj, ".ply": _read_ply, ".stl": _read_stl}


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
            if _OFF_MAGIC.match(t[0].upper()):
                return ".off"
            return ".obj" if t[0] in _OBJ_KEYS else None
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


def validate_mesh(
    V: np.ndarray,
    F: np.ndarray,
    lengths: np.ndarray | None = None,
    largest_component: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Check a mesh and bring it into the form the rest of the package expects.

    Unreferenced vertices are dropped (with a log line); with ``largest_component`` all but the
    component with the most faces are dropped too. Anything else the FEM cannot take raises.

    Parameters
    ----------
    V : (n, 3) array
        Vertex positions.
    F : (m, 3) array
        Triangles as vertex indices.
    lengths : (m, 3) array, optional
        Intrinsic edge lengths, ``lengths[f, i]`` opposite corner ``i``; replaces the lengths
        from ``V`` (abstract periodic triangulations).
    largest_component : bool
        Keep only the largest connected component instead of refusing several.

    Returns
    -------
    V, F, lengths
        Cleaned arrays (``lengths`` stays ``None`` when not given).

    Raises
    ------
    MeshError
        Naming the first offending element.
    """
    V = np.asarray(V)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"vertex array must have shape (n, 3), got {V.shape}")
    if F.size == 0:
        raise MeshError("mesh has no faces")
    if F.ndim != 2 or F.shape[1] != 3:
        raise MeshError(f"face array must have shape (m, 3), got {F.shape}")
    if not np.issubdtype(F.dtype, np.integer):
        if not np.all(np.isfinite(F)) or np.any(F != np.round(F)):
            raise MeshError("face indices must be integers")
    F = F.astype(np.int64)
    V = V.astype(np.float64)
    bad = np.flatnonzero((F < 0).any(axis=1) | (F >= len(V)).any(axis=1))
    if bad.size:
        f = int(bad[0])
        raise MeshError(
            f"face {f} indexes vertex {int(F[f][(F[f] < 0) | (F[f] >= len(V))][0])}, "
            f"out of range for {len(V)} vertices ({bad.size} such faces)"
        )
    if lengths is None:
        bad = np.flatnonzero(~np.isfinite(V).all(axis=1))
        if bad.size:
            raise MeshError(f"vertex {int(bad[0])} has a NaN or Inf coordinate ({bad.size} such)")
    rep = np.flatnonzero((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0]))
    if rep.size:
        raise MeshError(f"face {int(rep[0])} repeats a vertex {F[rep[0]].tolist()}")
    srt = np.sort(F, axis=1)
    # lexsort + neighbour comparison: several times faster than np.unique(axis=0)
    order = np.lexsort((srt[:, 2], srt[:, 1], srt[:, 0]))
    same = np.flatnonzero((srt[order[1:]] == srt[order[:-1]]).all(axis=1))
    if same.size:
        f = int(min(order[same[0]], order[same[0] + 1]))
        raise MeshError(f"face {f} {F[f].tolist()} appears more than once (duplicate faces)")

    used = np.zeros(len(V), dtype=bool)
    used[F.ravel()] = True
    if not used.all():
        log.info("dropping %d unreferenced vertices", int((~used).sum()))
        remap = np.cumsum(used) - 1
        V, F = V[used], remap[F]

    ncomp, labels = face_components(F, len(V))
    if ncomp > 1:
        if not largest_component:
            raise MeshError(f"mesh has {ncomp} connected components{_weld_hint(V, F, lengths)}")
        keep_label = np.argmax(np.bincount(labels))
        keep = labels == keep_label
        log.info(
            "keeping the largest of %d components (%d of %d faces)", ncomp, int(keep.sum()), len(F)
        )
        F = F[keep]
        if lengths is not None:
            lengths = np.asarray(lengths)[keep]
        used = np.zeros(len(V), dtype=bool)
        used[F.ravel()] = True
        remap = np.cumsum(used) - 1
        V, F = V[used], remap[F]

    topo = edge_topology(F)
    nonmanifold = np.flatnonzero(topo.edge_face_count > 2)
    if nonmanifold.size:
        a, b = topo.edges[nonmanifold[0]]
        raise MeshError(
            f"non-manifold edge ({int(a)}, {int(b)}) shared by "
            f"{int(topo.edge_face_count[nonmanifold[0]])} faces ({nonmanifold.size} such edges)"
        )
    bad_v = nonmanifold_vertices(F, topo)
    if bad_v.size:
        raise MeshError(
            f"non-manifold vertex {int(bad_v[0])}: its faces form more than one fan "
            f"({bad_v.size} such vertices)"
        )

    if lengths is None:
        L = edge_lengths(V, F)
    else:
        L = np.asarray(lengths, dtype=np.float64)
        if L.shape != F.shape:
            raise MeshError(f"lengths must have shape {F.shape}, got {L.shape}")
        if not np.isfinite(L).all() or (L <= 0).any():
            raise MeshError("edge lengths must be finite and positive")
    area = face_areas_from_lengths(L)
    scale = (np.ptp(V, axis=0) ** 2).sum() if lengths is None else (L.max() ** 2)
    degenerate = np.flatnonzero(~(area > DEGENERATE_AREA * scale))
    if degenerate.size:
        f = int(degenerate[0])
        raise MeshError(
            f"face {f} {F[f].tolist()} has zero area ({degenerate.size} degenerate faces)"
        )
    angle = np.degrees(min_angles(L))
    thin = np.flatnonzero(angle < SLIVER_ANGLE_DEGREES)
    if thin.size:
        f = int(thin[np.argmin(angle[thin])])
        log.warning(
            "%d sliver faces with an angle below %g degrees; the smallest is %.3g degrees "
            "(face %d)",
            thin.size,
            SLIVER_ANGLE_DEGREES,
            angle[f],
            f,
        )
    return V, F, (None if lengths is None else L)


def _weld_hint(V: np.ndarray, F: np.ndarray, lengths: np.ndarray | None) -> str:
    """The advice of the several-components error: weld when vertices coincide."""
    from .weld import coincident_vertices

    advice = "pass --largest-component (largest_component=True) to keep the largest one"
    # a soup or seam-split mesh falls apart only because its copies of a vertex are separate
    n = 0 if lengths is not None else coincident_vertices(V, F)
    if not n:
        return f"; {advice}"
    return (
        f", and {n} of its {len(V)} vertices coincide with another vertex (a triangle soup, or "
        f"vertices duplicated along seams): pass --weld (weld=True) to merge them, or {advice}"
    )


def face_components(F: np.ndarray, n_vertices: int) -> tuple[int, np.ndarray]:
    """Connected components of faces (sharing a vertex counts as connected).

    Returns
    -------
    n : int
    labels : (m,) int array
        Component label of each face.
    """
    m = len(F)
    rows = np.repeat(np.arange(m), 3)
    G = sp.coo_matrix((np.ones(3 * m), (rows, F.ravel())), shape=(m, n_vertices)).tocsr()
    n, labels = connected_components(sp.bmat([[None, G], [G.T, None]]), directed=False)
    return n, labels[:m]


def nonmanifold_vertices(F: np.ndarray, topo: EdgeTopology) -> np.ndarray:
    """Vertices whose incident faces do not form a single fan (a disk or a half-disk).

    Corners at the same vertex are joined when their faces share an edge through that vertex;
    a manifold vertex has all its corners in one group.
    """
    m = len(F)
    interior = np.flatnonzero(topo.edge_face_count == 2)
    f0, f1 = topo.edge_faces[interior, 0], topo.edge_faces[interior, 1]
    rows, cols = [], []
    for end in (0, 1):
        v = topo.edges[interior, end]
        c0 = 3 * f0 + np.argmax(F[f0] == v[:, None], axis=1)
        c1 = 3 * f1 + np.argmax(F[f1] == v[:, None], axis=1)
        rows.append(c0)
        cols.append(c1)
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    G = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * m, 3 * m))
    _, labels = connected_components(G, directed=False)
    corner_vertex = F.ravel()
    pairs = np.unique(corner_vertex * np.int64(3 * m) + labels)  # (vertex, fan) keys
    fans = np.bincount(pairs // (3 * m), minlength=F.max() + 1)
    return np.flatnonzero(fans > 1)


def edge_lengths(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Edge lengths per face, ``L[f, i]`` = length of the edge opposite corner ``i``.

    Returns
    -------
    (m, 3) float64 array
    """
    P = V[F]
    return np.linalg.norm(P[:, [2, 0, 1]] - P[:, [1, 2, 0]], axis=2)


def min_angles(L: np.ndarray) -> np.ndarray:
    """Smallest angle of each face in radians, from edge lengths ``(m, 3)``.

    The smallest angle is opposite the shortest edge: ``sin(θ/2)`` from the half-angle formula
    is accurate for slivers, where the law of cosines loses all digits.
    """
    s = np.sort(L, axis=1)
    a, b, c = s[:, 0], s[:, 1], s[:, 2]  # a shortest
    num = np.maximum((a - b + c) * (a + b - c), 0.0)
    return 2.0 * np.arcsin(np.minimum(1.0, np.sqrt(num / (4.0 * b * c))))


def face_areas_from_lengths(L: np.ndarray) -> np.ndarray:
    """Triangle areas from edge lengths (Heron's formula in its stable, sorted form)."""
    s = -np.sort(-L, axis=1)
    a, b, c = s[:, 0], s[:, 1], s[:, 2]
    q = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.25 * np.sqrt(np.maximum(q, 0.0))


def mesh_info(F: np.ndarray, L: np.ndarray, topo: EdgeTopology | None = None) -> MeshInfo:
    """Counts and topological invariants of a validated mesh.

    Parameters
    ----------
    F : (m, 3) int array
        Faces of a validated mesh.
    L : (m, 3) array
        Edge lengths (from :func:`edge_lengths` or intrinsic).
    topo : EdgeTopology, optional
        Edges of ``F``, when already computed.
    """
    if topo is None:
        topo = edge_topology(F)
    nv = int(F.max()) + 1
    ncomp, _ = face_components(F, nv)
    loops = boundary_loops(topo, nv)
    n_loops = int(loops.max()) + 1 if loops.size and loops.max() >= 0 else 0
    chi = nv - len(topo.edges) + len(F)
    orientable, _ = orientation(F, topo)
    # rank of H^1(M; Z2) of a connected surface: 2 - chi closed, 1 - chi with boundary
    beta = 2 - chi if n_loops == 0 else 1 - chi
    genus = (2 - chi - n_loops) // 2 if orientable and ncomp == 1 else None
    return MeshInfo(
        vertices=nv,
        faces=len(F),
        components=ncomp,
        boundary_loops=n_loops,
        euler_characteristic=int(chi),
        orientable=bool(orientable),
        genus=genus,
        beta=int(beta),
        area=float(face_areas_from_lengths(L).sum()),
    )
