"""What the robustness transformations share: strengths, their error, and mesh operations.

:mod:`experiments.transforms` (geometry and holes) and :mod:`experiments.surgery` (handles and
tunnels) are built from these: plain ``(V, F)`` arrays in and out, and :class:`TransformError`
when an attempt cannot give a valid mesh.
"""

from __future__ import annotations

import igl
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from descriptors.bundles.problem import BundleProblem, prepare

STRENGTHS = (1, 2, 3, 4, 5)
ATTEMPTS = 40  # random draws a transformation tries before it gives up
HOLE_RADIUS = 0.05  # hole and tunnel-disk radius, as a fraction of √area


class TransformError(ValueError):
    """A transformation that could not produce a valid mesh of the requested kind."""


def check_strength(strength: int) -> int:
    """``strength`` as an int; raises ValueError unless it is one of :data:`STRENGTHS`."""
    s = int(strength)
    if s not in STRENGTHS:
        raise ValueError(f"strength must be one of {STRENGTHS}, got {strength}")
    return s


def mesh_arrays(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``V`` as contiguous float64 and ``F`` as contiguous int64 (what libigl expects)."""
    return np.ascontiguousarray(V, dtype=np.float64), np.ascontiguousarray(F, dtype=np.int64)


def oriented(F: np.ndarray) -> np.ndarray:
    """Faces flipped to a consistent orientation (libigl ``bfs_orient``; orientable input)."""
    return np.ascontiguousarray(igl.bfs_orient(np.ascontiguousarray(F, dtype=np.int64))[0])


def mean_edge_length(V: np.ndarray, F: np.ndarray) -> float:
    """Mean edge length (each interior edge counted twice, as libigl does)."""
    return float(igl.edge_lengths(*mesh_arrays(V, F)).mean())


def compact(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop unreferenced vertices and renumber."""
    used = np.unique(F)
    remap = np.full(len(V), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return np.ascontiguousarray(V[used], dtype=np.float64), remap[F]


def hop_graph(F: np.ndarray, n: int) -> sp.csr_matrix:
    """Vertex adjacency of the faces ``F`` on ``n`` vertices, every edge of weight 1."""
    e = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    G = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    return ((G + G.T) > 0).astype(float).tocsr()


def boundary_edges(F: np.ndarray) -> np.ndarray:
    """Directed boundary half-edges ``(a, b)`` as they run in their face."""
    he = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(he, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return he[cnt[inv.ravel()] == 1]


def boundary_loops(F: np.ndarray) -> list[np.ndarray]:
    """Boundary loops as vertex sequences in the direction of their faces' half-edges."""
    he = boundary_edges(np.asarray(F, dtype=np.int64))
    nxt = dict(zip(he[:, 0].tolist(), he[:, 1].tolist(), strict=True))
    loops, seen = [], set()
    for start in he[:, 0].tolist():
        if start in seen:
            continue
        loop, v = [], start
        while v not in seen:
            seen.add(v)
            loop.append(v)
            v = nxt[v]
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def valid_problem(V: np.ndarray, F: np.ndarray) -> BundleProblem:
    """The prepared problem (``info``, generators) of a mesh that must pass validation.

    Raises
    ------
    TransformError
        The mesh is invalid: this attempt of a transformation produced a bad mesh.
    """
    try:
        return prepare(V, F)
    except Exception as exc:  # MeshError, TopologyError: this attempt produced a bad mesh
        raise TransformError(f"invalid mesh: {exc}") from exc


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Unit vertex normals (libigl ``per_vertex_normals``)."""
    return np.asarray(igl.per_vertex_normals(*mesh_arrays(V, F)), dtype=np.float64)


def disk_faces(V, F, G, center: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Faces touching the vertices within graph distance ``radius`` of ``center``, and those
    vertices (``G`` the weighted edge graph)."""
    d = dijkstra(G, indices=center, limit=radius * 1.0001)
    inside = np.isfinite(d)
    return np.flatnonzero(inside[F].any(axis=1)), np.flatnonzero(inside)


def hole_radius(V, F) -> float:
    """Radius of a hole: ``HOLE_RADIUS × √area``, at least 1.5 mean edge lengths."""
    area = float(igl.doublearea(V, F).sum() / 2)
    return max(HOLE_RADIUS * np.sqrt(area), 1.5 * mean_edge_length(V, F))
