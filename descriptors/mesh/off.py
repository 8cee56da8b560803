"""Reading OFF files (also COFF, NOFF and STOFF: their extra columns are ignored)."""

from __future__ import annotations

import re

import numpy as np

from descriptors.mesh.errors import MeshError
from descriptors.mesh.tokens import (
    COMMENT,
    MAX_BREAKS_PER_ELEMENT,
    counted_faces,
    decimal_columns,
    faces_from_rows,
    float_columns,
    floats,
    header_count,
    line_breaks,
    line_table,
    require_text,
    token_lines,
    uniform_tokens,
)

OFF_MAGIC = re.compile(rb"^(ST)?C?N?OFF$")

# Minimal bytes per element of an ASCII file ("0 0 0\n", "3 0 1 2\n"): a header promising more
# elements than the file can hold is truncated or forged and is refused before any allocation.
_MIN_ASCII_VERTEX, _MIN_ASCII_FACE = 6, 8


def read_off(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of an OFF file's bytes; raises MeshError naming ``name``."""
    require_text(data, name, "OFF")
    fast = _read_off_fast(data, name)
    if fast is not None:
        return fast
    rows = token_lines(data)
    if not rows or not OFF_MAGIC.match(rows[0][0].upper()):
        raise MeshError(f"{name}: not an OFF file (missing 'OFF' header)")
    # COFF/NOFF/STOFF: colour, normal and texture columns follow the coordinates (ignored)
    head = rows[0][1:] if len(rows[0]) > 1 else (rows[1] if len(rows) > 1 else [])
    body = rows[1:] if len(rows[0]) > 1 else rows[2:]
    if len(head) < 2:
        raise MeshError(f"{name}: malformed OFF header (expected 'vertices faces edges')")
    nv = header_count(head[0], "vertex", name)
    nf = header_count(head[1], "face", name)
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
    V = floats([r[:3] for r in vrows], "vertex coordinates", name).reshape(-1, 3)
    F = faces_from_rows(body[nv : nv + nf], name, counted=True)
    return V, F


def _read_off_fast(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`read_off` for one-element-per-line files of same-size polygons, or None."""
    if b"#" in data:
        data = COMMENT.sub(b"", data)
    rows = token_lines(data[:4096])
    # three lines seen: the first two (magic and counts) are complete
    if len(rows) < 3 or not OFF_MAGIC.match(rows[0][0].upper()):
        return None
    head, skip = (rows[0][1:], 1) if len(rows[0]) > 1 else (rows[1], 2)
    try:
        nv, nf = int(head[0]), int(head[1])
    except (ValueError, IndexError):
        return None
    if nv <= 0 or nf <= 0 or _MIN_ASCII_VERTEX * nv + _MIN_ASCII_FACE * nf > len(data):
        return None
    if line_breaks(data) > MAX_BREAKS_PER_ELEMENT * (nv + nf) + 64:
        return None
    table = line_table(data)
    if table is None or len(table[0]) < skip + nv + nf:
        return None
    begin, end, ntok = table
    v, f = slice(skip, skip + nv), slice(skip + nv, skip + nv + nf)
    k = uniform_tokens(ntok[v], 3)
    if k is None:
        return None
    # consecutive non-empty lines: only empty ones, without tokens, lie between them
    block = data[int(begin[v][0]) : int(end[v][-1])]
    V = decimal_columns(block, nv, k, [0, 1, 2])
    if V is None:
        V = float_columns(block.split(), nv, k, [0, 1, 2])
    if V is None:
        return None
    F = counted_faces(data, begin[f], end[f], ntok[f], name)
    return None if F is None else (V, F)
