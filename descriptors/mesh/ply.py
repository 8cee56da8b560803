"""Reading PLY files, ASCII or binary (either byte order)."""

from __future__ import annotations

import numpy as np

from descriptors.mesh.errors import MeshError
from descriptors.mesh.tokens import (
    MAX_BREAKS_PER_ELEMENT,
    counted_faces,
    decimal_columns,
    faces_from_rows,
    float_columns,
    floats,
    header_count,
    line_breaks,
    line_table,
    token_lines,
    triangulate,
    uniform_tokens,
)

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


def read_ply(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of a PLY file's bytes; raises MeshError naming ``name``."""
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
    rows = token_lines(data[pos:], comment=None) if not binary else None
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
                V = floats([[r[c] for c in cols] for r in block], "vertex coordinates", name)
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
                F = faces_from_rows(block, name, counted=True)
                continue
            F = triangulate(counts, flat, name)
    return V, F


def _ply_header(data: bytes, name: str):
    """Format, elements ``(name, count, properties)`` and body offset of a PLY header."""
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
            elements.append((t[1], header_count(t[2], t[1].decode("latin-1"), name), []))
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


def _read_ply_ascii_fast(data: bytes, pos: int, elements) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`read_ply` for ASCII bodies of one element per line, or None (body at ``pos``)."""
    body = data[pos:]
    total = sum(n for _, n, _ in elements)
    if line_breaks(body) > MAX_BREAKS_PER_ELEMENT * total + 64:
        return None
    table = line_table(body)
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
            if any(p[1] == "list" for p in props) or uniform_tokens(ntok[rows], len(props)) is None:
                return None
            if ntok[rows][0] != len(props):
                return None
            block = body[int(begin[rows][0]) : int(end[rows][-1])]
            cols = [pnames.index(c) for c in (b"x", b"y", b"z")]
            V = decimal_columns(block, n, len(props), cols)
            if V is None:
                V = float_columns(block.split(), n, len(props), cols)
            if V is None:
                return None
        elif ename == b"face":
            if len(props) != 1 or props[0][1] != "list":
                return None
            F = counted_faces(body, begin[rows], end[rows], ntok[rows], "")
            if F is None:
                return None
    return None if V is None or F is None else (V, F)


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
