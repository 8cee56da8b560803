"""Reading STL files, binary or ASCII; corners at identical positions become one vertex."""

from __future__ import annotations

import numpy as np

from descriptors.mesh.errors import MeshError
from descriptors.mesh.tokens import floats, token_lines


def read_stl(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of an STL file's bytes (binary when its size says so)."""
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
    rows = token_lines(data, comment=None)
    if not any(t[0].lower() == b"endsolid" for t in rows[-3:]):
        raise MeshError(f"{name}: truncated ASCII STL (no 'endsolid' at the end)")
    toks = [t[1:4] for t in rows if t[0].lower() == b"vertex"]
    if any(len(t) < 3 for t in toks):
        raise MeshError(f"{name}: STL vertex with fewer than 3 coordinates")
    if not toks or len(toks) % 3:
        raise MeshError(f"{name}: ASCII STL with {len(toks)} vertices (not a multiple of 3)")
    return _merge_stl(floats(toks, "vertex coordinates", name).reshape(-1, 3), name)


def _merge_stl(P: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    # STL stores each triangle's corners separately: merge exactly equal positions
    if P.size == 0:
        raise MeshError(f"{name}: no triangles could be read")
    V, inv = np.unique(P, axis=0, return_inverse=True)
    return V, inv.reshape(-1, 3).astype(np.int64)
