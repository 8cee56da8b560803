"""Reading triangle meshes from OBJ, OFF, PLY (ASCII or binary) and STL files.

The readers are plain Python/numpy, not libigl's: libigl's readers trust header counts and
indices (a 30-byte OFF claiming 10^9 vertices exhausts memory; out-of-range faces are returned
and crash ``cotmatrix`` later: /work/shared/FACTS.md). Header counts are checked against the
file size before anything is allocated and face indices against the vertex list; every
malformed file raises :class:`descriptors.mesh.validate.MeshError` with a one-line message naming
the
file and the problem. Tokens are parsed with numpy's correctly rounded string-to-double
conversion, so ASCII files are read exactly (as float64).
"""

from __future__ import annotations

import logging
import os
import re
import warnings
from pathlib import Path

import numpy as np

from descriptors.common.machine import available_memory
from descriptors.mesh.validate import MeshError

log = logging.getLogger(__name__)

SUPPORTED_FORMATS = (".obj", ".off", ".ply", ".stl")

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


def _parse(tokens, dtype, conv, kind: str, what: str, name: str) -> np.ndarray:
    try:
        return np.array(tokens, dtype=np.bytes_).astype(dtype)
    except (ValueError, OverflowError, TypeError):
        bad = _first_bad(tokens, conv)
        raise MeshError(f"{name}: {what}: {kind}: {bad}") from None


def _floats(tokens, what: str, name: str) -> np.ndarray:
    return _parse(tokens, np.float64, float, "not a number", what, name)


def _ints(tokens, what: str, name: str) -> np.ndarray:
    return _parse(tokens, np.int64, int, "not an integer index", what, name)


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


# ---------------------------------------------------------------------------------------------
# Fast paths. Splitting a 100k-vertex file line by line in Python costs most of a second, so the
# common layouts (one element per line, the same number of tokens on every line of a block) are
# read from byte offsets found by numpy, each block tokenized in one call and converted by the
# same numpy casts. A fast path returns None on anything it does not recognise, and the
# line-by-line reader then reads the file (and words the error): both accept the same files and
# return the same arrays.
# ---------------------------------------------------------------------------------------------

# ``bytes.split()`` separates tokens at these bytes; every other byte below 33 is a token byte to
# it, and a file holding one is left to the line-by-line reader.
_WHITESPACE = b" \t\n\r\x0b\x0c"
_CONTROL = bytes(i for i in range(33) if i not in _WHITESPACE)
_DIGITS_AND_SPACE = b"0123456789" + _WHITESPACE
_COMMENT = re.compile(rb"#[^\r\n]*")
_SLASH_SUFFIX = re.compile(rb"(?<=[0-9])/\S*")

# More line breaks than this per announced element ("\r\n" counts two) and a file is not one
# element per line: its line table would cost more memory than the file.
_MAX_BREAKS_PER_ELEMENT = 2

# Blocks split into more runs than this (OBJ groups interleaved with other records) are read
# line by line.
_MAX_RUNS = 64


def _line_table(data: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Byte ranges ``[begin, end)`` and token counts of the non-empty lines of ``data``.

    Lines and tokens are those of ``data.splitlines()`` and ``line.split()``. None when
    ``data`` holds a control byte, which ``split`` would take as part of a token.
    """
    if len(data.translate(None, _CONTROL)) != len(data):
        return None
    a = np.frombuffer(data, dtype=np.uint8)
    space = a <= 32
    starts = np.flatnonzero(space[:-1] > space[1:]) + 1
    if len(a) and not space[0]:
        starts = np.concatenate([[0], starts])
    breaks = np.flatnonzero((a == 10) | (a == 13) if b"\r" in data else a == 10)
    begin = np.concatenate([[0], breaks + 1])
    end = np.concatenate([breaks, [len(a)]])
    ntok = np.diff(np.searchsorted(starts, end), prepend=0)
    keep = ntok > 0
    return begin[keep], end[keep], ntok[keep]


def _breaks(data: bytes) -> int:
    """Line breaks in ``data`` ("\r\n" counts two)."""
    return data.count(b"\n") + (data.count(b"\r") if b"\r" in data else 0)


def _runs(begin: np.ndarray, end: np.ndarray) -> list[tuple[int, int]] | None:
    """Byte ranges covering runs of lines with nothing but line breaks between them."""
    # two bytes apart at most: "\n", "\r\n" or "\n\n" (an empty line holds no token)
    gap = np.flatnonzero(begin[1:] > end[:-1] + 2) + 1
    if len(gap) >= _MAX_RUNS:
        return None
    first = np.concatenate([[0], gap]).tolist()
    last = (np.append(gap, len(begin)) - 1).tolist()
    return [(int(begin[i]), int(end[j])) for i, j in zip(first, last, strict=True)]


def _uniform(ntok: np.ndarray, at_least: int) -> int | None:
    """The token count shared by every line, when there is one and it is at least ``at_least``."""
    if len(ntok) == 0 or ntok.min() != ntok.max() or ntok[0] < at_least:
        return None
    return int(ntok[0])


def _float_columns(tokens: list[bytes], n: int, k: int, cols: list[int]) -> np.ndarray | None:
    """Columns ``cols`` of ``n`` rows of ``k`` tokens, converted as :func:`_floats` does."""
    if len(tokens) != n * k:
        return None
    # numpy casts bytes to float64 through Python's float(): the same numbers, the same refusals
    picked = tokens if cols == list(range(k)) else [t for c in cols for t in tokens[c::k]]
    try:
        flat = np.fromiter(map(float, picked), dtype=np.float64, count=len(picked))
    except (ValueError, OverflowError, TypeError):
        return None
    return flat.reshape(n, k) if picked is tokens else flat.reshape(len(cols), n).T


def _digit_ints(block: bytes, count: int) -> np.ndarray | None:
    """The ``count`` integers of a block of digits and whitespace, or None."""
    if block.translate(None, _DIGITS_AND_SPACE):
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            vals = np.fromstring(block, dtype=np.int64, sep=" ")
        except (ValueError, DeprecationWarning):
            return None
    # fromstring saturates on overflow, where _ints refuses the token
    if vals.size != count or (vals.size and vals.max() >= 2**62):
        return None
    return vals


def _counted_faces(data: bytes, begin, end, ntok, name: str) -> np.ndarray | None:
    """Faces from OFF/PLY lines ``c i0 .. ic-1`` that all have the same ``c``, or None."""
    t = _uniform(ntok, 4)
    if t is None:
        return None
    n = len(ntok)
    vals = _digit_ints(data[int(begin[0]) : int(end[-1])], n * t)
    if vals is None:
        return None
    vals = vals.reshape(n, t)
    if not (vals[:, 0] == t - 1).all():
        return None
    if t == 4:
        return vals[:, 1:]
    return _triangulate(np.full(n, t - 1, dtype=np.int64), vals[:, 1:].ravel(), name)


def _read_off_fast(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    if b"#" in data:
        data = _COMMENT.sub(b"", data)
    rows = _lines(data[:4096])
    # three lines seen: the first two (magic and counts) are complete
    if len(rows) < 3 or not _OFF_MAGIC.match(rows[0][0].upper()):
        return None
    head, skip = (rows[0][1:], 1) if len(rows[0]) > 1 else (rows[1], 2)
    try:
        nv, nf = int(head[0]), int(head[1])
    except (ValueError, IndexError):
        return None
    if nv <= 0 or nf <= 0 or _MIN_ASCII_VERTEX * nv + _MIN_ASCII_FACE * nf > len(data):
        return None
    if _breaks(data) > _MAX_BREAKS_PER_ELEMENT * (nv + nf) + 64:
        return None
    table = _line_table(data)
    if table is None or len(table[0]) < skip + nv + nf:
        return None
    begin, end, ntok = table
    v, f = slice(skip, skip + nv), slice(skip + nv, skip + nv + nf)
    k = _uniform(ntok[v], 3)
    if k is None:
        return None
    # consecutive non-empty lines: only empty ones, without tokens, lie between them
    tokens = data[int(begin[v][0]) : int(end[v][-1])].split()
    V = _float_columns(tokens, nv, k, [0, 1, 2])
    if V is None:
        return None
    F = _counted_faces(data, begin[f], end[f], ntok[f], name)
    return None if F is None else (V, F)


def _read_obj_fast(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    if b"#" in data:
        data = _COMMENT.sub(b"", data)
    if _breaks(data) > len(data) // 4 + 64:
        return None
    table = _line_table(data)
    if table is None:
        return None
    begin, end, ntok = table
    a = np.frombuffer(data, dtype=np.uint8)
    key = a[begin]
    if (key <= 32).any():  # a key after leading blanks: line by line
        return None
    # a one-letter key is followed by a blank, a line break or the end of the file
    after = np.minimum(begin + 1, len(a) - 1)
    one_letter = (begin + 1 >= end) | (a[after] <= 32)
    is_v = one_letter & (key == ord("v"))
    is_f = one_letter & (key == ord("f"))
    nv, nf = int(is_v.sum()), int(is_f.sum())
    k, t = _uniform(ntok[is_v], 4), _uniform(ntok[is_f], 4)
    if k is None or t is None:
        return None
    vruns, fruns = _runs(begin[is_v], end[is_v]), _runs(begin[is_f], end[is_f])
    if vruns is None or fruns is None:
        return None
    tokens = [tok for b, e in vruns for tok in data[b:e].split()]
    V = _float_columns(tokens, nv, k, [1, 2, 3])
    if V is None:
        return None
    block = b"\n".join(data[b:e] for b, e in fruns)
    if block.count(b"f") != nf:  # every "f" is a key
        return None
    if b"/" in block:
        block = _SLASH_SUFFIX.sub(b"", block)
    vals = _digit_ints(block.replace(b"f", b" "), nf * (t - 1))
    # index 0 and relative (negative) indices are left to the line-by-line reader
    if vals is None or vals.min() == 0:
        return None
    vals -= 1
    if t == 4:
        return V, vals.reshape(nf, 3)
    return V, _triangulate(np.full(nf, t - 1, dtype=np.int64), vals, name)


def _read_ply_ascii_fast(data: bytes, pos: int, elements) -> tuple[np.ndarray, np.ndarray] | None:
    body = data[pos:]
    total = sum(n for _, n, _ in elements)
    if _breaks(body) > _MAX_BREAKS_PER_ELEMENT * total + 64:
        return None
    table = _line_table(body)
    if table is None:
        return None
    begin, end, ntok = table
    V = F = None
    line = 0
    for ename, n, props in elements:
        if n == 0 or line + n > len(begin):
            return None
        rows, line = slice(line, line + n), line + n
        if ename == b"vertex":
            pnames = [p[0] for p in props]
            if not all(c in pnames for c in (b"x", b"y", b"z")):
                return None
            if any(p[1] == "list" for p in props) or _uniform(ntok[rows], len(props)) is None:
                return None
            if ntok[rows][0] != len(props):
                return None
            tokens = body[int(begin[rows][0]) : int(end[rows][-1])].split()
            cols = [pnames.index(c) for c in (b"x", b"y", b"z")]
            V = _float_columns(tokens, n, len(props), cols)
            if V is None:
                return None
        elif ename == b"face":
            if len(props) != 1 or props[0][1] != "list":
                return None
            F = _counted_faces(body, begin[rows], end[rows], ntok[rows], "")
            if F is None:
                return None
    return None if V is None or F is None else (V, F)


def _read_off(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    _require_text(data, name, "OFF")
    fast = _read_off_fast(data, name)
    if fast is not None:
        return fast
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
    fast = _read_obj_fast(data, name)
    if fast is not None:
        return fast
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
    if not binary:
        fast = _read_ply_ascii_fast(data, pos, elements)
        if fast is not None:
            return fast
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
