"""Reading, validating and measuring triangle meshes.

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

from .topology import EdgeTopology, boundary_loops, edge_topology, orientation

log = logging.getLogger(__name__)

SUPPORTED_FORMATS = (".obj", ".off", ".ply", ".stl")

# A face whose area is below this fraction of the squared bounding-box diagonal is degenerate
# for the FEM: its local stiffness blows up and the factorization loses all accuracy.
DEGENERATE_AREA = 1e-14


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


def _check_file(path: Path) -> None:
    if not path.exists():
        raise MeshError(f"{path}: no such file")
    if path.is_dir():
        raise MeshError(f"{path}: is a directory, not a mesh file")
    ext = path.suffix.lower()
    if ext not in SUPPORTED_FORMATS:
        raise MeshError(
            f"{path}: unsupported format {ext or '(no extension)'!r}; "
            f"supported: {', '.join(SUPPORTED_FORMATS)}"
        )
    size = path.stat().st_size
    if size == 0:
        raise MeshError(f"{path}: file is empty")
    if ext == ".off":
        _check_off_header(path, size)
    elif ext == ".ply":
        _check_ply_header(path, size)
    elif ext == ".stl":
        _check_stl(path, size)
    elif ext == ".obj":
        _check_text(path)


def _check_text(path: Path) -> None:
    with open(path, "rb") as fh:
        head = fh.read(4096)
    if b"\0" in head:
        raise MeshError(f"{path}: not a text file (binary data in a {path.suffix} file)")


def _check_off_header(path: Path, size: int) -> None:
    # libigl allocates what the header claims before reading any data: a 30-byte file claiming
    # 10^9 vertices exhausts memory. Each vertex needs at least 6 bytes ("0 0 0\n") and each
    # face at least 8 ("3 0 1 2\n"), so a header that promises more than the file can hold is
    # refused before libigl sees it.
    _check_text(path)
    with open(path, "rb") as fh:
        text = fh.read(65536).decode("latin-1")
    tokens = re.sub(r"#[^\n]*", " ", text).split()
    if not tokens or not tokens[0].upper().endswith("OFF"):
        raise MeshError(f"{path}: not an OFF file (missing 'OFF' header)")
    counts = tokens[1:4] if tokens[0].upper() == "OFF" else []
    if tokens[0].upper() != "OFF":
        raise MeshError(f"{path}: unsupported OFF variant {tokens[0]!r}")
    try:
        nv, nf, _ = (int(t) for t in counts)
    except ValueError:
        raise MeshError(f"{path}: malformed OFF header (expected 'nv nf ne')") from None
    if nv < 0 or nf < 0:
        raise MeshError(f"{path}: negative counts in OFF header")
    if 6 * nv + 8 * nf > size:
        raise MeshError(
            f"{path}: truncated: the header announces {nv} vertices and {nf} faces, "
            f"more than a {size}-byte file can hold"
        )


def _check_ply_header(path: Path, size: int) -> None:
    with open(path, "rb") as fh:
        head = fh.read(65536)
    if not head.startswith(b"ply"):
        raise MeshError(f"{path}: not a PLY file (missing 'ply' magic)")
    end = head.find(b"end_header")
    if end < 0:
        raise MeshError(f"{path}: malformed PLY header (no end_header)")
    header = head[:end].decode("latin-1")
    counts = dict(re.findall(r"element\s+(\w+)\s+(\d+)", header))
    nv, nf = int(counts.get("vertex", 0)), int(counts.get("face", 0))
    binary = "binary" in header.split("\n")[1] if "\n" in header else False
    per_v, per_f = (12, 13) if binary else (6, 8)
    if per_v * nv + per_f * nf > size:
        raise MeshError(
            f"{path}: truncated: the header announces {nv} vertices and {nf} faces, "
            f"more than a {size}-byte file can hold"
        )


def _check_stl(path: Path, size: int) -> None:
    with open(path, "rb") as fh:
        head = fh.read(84)
    if head[:5].lower() == b"solid" and b"\0" not in head:
        return
    if size < 84:
        raise MeshError(f"{path}: truncated binary STL ({size} bytes)")
    n = int(np.frombuffer(head[80:84], dtype="<u4")[0])
    if 84 + 50 * n > size:
        raise MeshError(
            f"{path}: truncated: the binary STL header announces {n} triangles, "
            f"more than a {size}-byte file can hold"
        )


def read_mesh(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a triangle mesh from an OBJ, OFF, PLY or STL file.

    The file is checked before libigl reads it (libigl trusts header counts and indices), and
    the arrays after. Nothing else is validated here: use :func:`validate_mesh`.

    Parameters
    ----------
    path : path-like
        Mesh file.

    Returns
    -------
    V : (n, 3) float64 array
    F : (m, 3) int64 array

    Raises
    ------
    MeshError
        Missing, empty, truncated, unsupported or unreadable file, or faces indexing past the
        vertex list.
    """
    import igl

    path = Path(path)
    _check_file(path)
    try:
        V, F = igl.read_triangle_mesh(str(path))
    except Exception as exc:  # libigl raises bare RuntimeErrors
        raise MeshError(f"{path}: could not be read as a triangle mesh ({exc})") from None
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[0] == 0:
        raise MeshError(f"{path}: no triangles could be read")
    if F.shape[1] != 3:
        raise MeshError(f"{path}: faces have {F.shape[1]} corners, expected triangles")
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
    _, first, counts = np.unique(srt, axis=0, return_index=True, return_counts=True)
    if (counts > 1).any():
        f = int(first[np.flatnonzero(counts > 1)[0]])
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
            raise MeshError(
                f"mesh has {ncomp} connected components; pass --largest-component "
                "(largest_component=True) to keep the largest one"
            )
        keep_label = np.argmax(np.bincount(labels))
        keep = labels == keep_label
        log.info("keeping the largest of %d components (%d of %d faces)", ncomp,
                 int(keep.sum()), len(F))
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
    return V, F, (None if lengths is None else L)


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
    pairs = np.unique(np.column_stack([corner_vertex, labels]), axis=0)
    fans = np.bincount(pairs[:, 0], minlength=F.max() + 1)
    return np.flatnonzero(fans > 1)


def edge_lengths(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Edge lengths per face, ``L[f, i]`` = length of the edge opposite corner ``i``.

    Returns
    -------
    (m, 3) float64 array
    """
    P = V[F]
    return np.linalg.norm(P[:, [2, 0, 1]] - P[:, [1, 2, 0]], axis=2)


def face_areas_from_lengths(L: np.ndarray) -> np.ndarray:
    """Triangle areas from edge lengths (Heron's formula in its stable, sorted form)."""
    s = -np.sort(-L, axis=1)
    a, b, c = s[:, 0], s[:, 1], s[:, 2]
    q = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.25 * np.sqrt(np.maximum(q, 0.0))


def mesh_info(F: np.ndarray, L: np.ndarray) -> MeshInfo:
    """Counts and topological invariants of a validated mesh.

    Parameters
    ----------
    F : (m, 3) int array
        Faces of a validated mesh.
    L : (m, 3) array
        Edge lengths (from :func:`edge_lengths` or intrinsic).
    """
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
