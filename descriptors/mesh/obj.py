"""Reading Wavefront OBJ files: ``v`` and ``f`` records (texture and normal indices ignored)."""

from __future__ import annotations

import re

import numpy as np

from descriptors.mesh.errors import MeshError
from descriptors.mesh.tokens import (
    COMMENT,
    decimal_columns,
    digit_ints,
    float_columns,
    floats,
    ints,
    line_breaks,
    line_runs,
    line_table,
    require_text,
    token_lines,
    triangulate,
    uniform_tokens,
)

OBJ_KEYS = (b"v", b"vt", b"vn", b"f", b"o", b"g", b"s", b"mtllib", b"usemtl")

_SLASH_SUFFIX = re.compile(rb"(?<=[0-9])/\S*")


def read_obj(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of an OBJ file's bytes; raises MeshError naming ``name``."""
    require_text(data, name, "OBJ")
    fast = _read_obj_fast(data, name)
    if fast is not None:
        return fast
    vtok, frows, fbase = [], [], []
    for t in token_lines(data):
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
    V = floats(vtok, "vertex coordinates", name).reshape(-1, 3)
    if not frows:
        raise MeshError(f"{name}: no triangles could be read")
    if all(len(r) == 3 for r in frows):
        counts = np.full(len(frows), 3, dtype=np.int64)
    else:
        counts = np.array([len(r) for r in frows], dtype=np.int64)
    flat = ints([x for r in frows for x in r], "faces", name)
    # OBJ indices are 1-based; negative ones count back from the last vertex defined so far
    base = np.repeat(np.asarray(fbase, dtype=np.int64), counts)
    if (flat == 0).any():
        f = int(np.repeat(np.arange(len(counts)), counts)[np.argmax(flat == 0)])
        raise MeshError(f"{name}: face {f} uses vertex index 0 (OBJ indices start at 1)")
    flat = np.where(flat > 0, flat - 1, base + flat)
    return V, triangulate(counts, flat, name)


def _read_obj_fast(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`read_obj` for one-record-per-line files of same-size polygons, or None."""
    if b"#" in data:
        data = COMMENT.sub(b"", data)
    if line_breaks(data) > len(data) // 4 + 64:
        return None
    table = line_table(data)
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
    k, t = uniform_tokens(ntok[is_v], 4), uniform_tokens(ntok[is_f], 4)
    if k is None or t is None:
        return None
    vruns, fruns = line_runs(begin[is_v], end[is_v]), line_runs(begin[is_f], end[is_f])
    if vruns is None or fruns is None:
        return None
    vblock = b"\n".join(data[b:e] for b, e in vruns)
    V = None
    if vblock.count(b"v") == nv:  # every "v" is a key: the rest are numbers
        V = decimal_columns(vblock.replace(b"v", b" "), nv, k - 1, [0, 1, 2])
    if V is None:
        tokens = vblock.split()
        V = float_columns(tokens, nv, k, [1, 2, 3])
    if V is None:
        return None
    block = b"\n".join(data[b:e] for b, e in fruns)
    if block.count(b"f") != nf:  # every "f" is a key
        return None
    if b"/" in block:
        block = _SLASH_SUFFIX.sub(b"", block)
    vals = digit_ints(block.replace(b"f", b" "), nf * (t - 1))
    # index 0 and relative (negative) indices are left to the line-by-line reader
    if vals is None or vals.min() == 0:
        return None
    vals -= 1
    if t == 4:
        return V, vals.reshape(nf, 3)
    return V, triangulate(np.full(nf, t - 1, dtype=np.int64), vals, name)
