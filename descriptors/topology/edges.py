"""Undirected edges of a triangle mesh, its boundary loops and its orientation.

Face adjacency is built from unordered edge keys, never from half-edge orientation, so
non-orientable surfaces (Möbius strip, Klein bottle) go through the same code. Every other
topological construction (:mod:`descriptors.topology.generators`) and the mesh checks start from
the :class:`EdgeTopology` built here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


@dataclass(frozen=True)
class EdgeTopology:
    """Undirected edges of a triangle mesh and their incidences.

    Attributes
    ----------
    edges : (ne, 2) int64
        Vertex pairs, lower index first.
    face_edges : (m, 3) int64
        ``face_edges[f, i]`` is the edge opposite corner ``i`` of face ``f``.
    edge_faces : (ne, 2) int64
        The (first two) faces of each edge; ``-1`` in the second column for a boundary edge.
    edge_corners : (ne, 2) int64
        The corner opposite the edge in each of ``edge_faces`` (``-1`` where no face).
    edge_face_count : (ne,) int64
        Number of faces containing each edge (1 boundary, 2 interior, >2 non-manifold).
    """

    edges: np.ndarray
    face_edges: np.ndarray
    edge_faces: np.ndarray
    edge_corners: np.ndarray
    edge_face_count: np.ndarray

    @property
    def interior(self) -> np.ndarray:
        """Boolean mask of interior edges (exactly two faces)."""
        return self.edge_face_count == 2

    @property
    def boundary(self) -> np.ndarray:
        """Boolean mask of boundary edges (one face)."""
        return self.edge_face_count == 1


def stable_order(keys: np.ndarray) -> np.ndarray:
    """``np.argsort(keys, kind="stable")`` for non-negative int64 keys, several times faster.

    Each key is widened by its position so that all are distinct, and the plain sort of those
    (vectorized in numpy) already orders equal keys by position; keys too large to widen
    without overflow take the stable argsort.
    """
    n = len(keys)
    if n == 0 or int(keys.max()) >= np.iinfo(np.int64).max // n - 1:
        return np.argsort(keys, kind="stable")
    wide = keys * n + np.arange(n)
    wide.sort()
    return wide % n


def edge_topology(F: np.ndarray) -> EdgeTopology:
    """Undirected edges of ``F`` with face and corner incidences (vectorized).

    Parameters
    ----------
    F : (m, 3) int array

    Returns
    -------
    EdgeTopology
    """
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    a = F[:, [1, 2, 0]].ravel()
    b = F[:, [2, 0, 1]].ravel()
    n = int(F.max()) + 1
    keys = np.minimum(a, b) * n + np.maximum(a, b)
    # corners of an edge in increasing order: the first is that of the lowest face
    order = stable_order(keys)
    skey = keys[order]
    new = np.empty(len(skey), dtype=bool)
    new[:1] = True
    np.not_equal(skey[1:], skey[:-1], out=new[1:])
    starts = np.flatnonzero(new)
    uniq = skey[starts]
    counts = np.diff(np.append(starts, len(skey)))
    inverse = np.empty(len(skey), dtype=np.int64)
    inverse[order] = np.cumsum(new) - 1
    edges = np.column_stack(np.divmod(uniq, n))
    face_edges = inverse.reshape(m, 3)
    first = order[starts]
    second = np.where(counts >= 2, order[np.minimum(starts + 1, len(order) - 1)], -1)
    f0, c0 = np.divmod(first, 3)
    f1, c1 = np.divmod(second, 3)
    boundary = second < 0
    f1[boundary] = c1[boundary] = -1
    edge_faces = np.column_stack([f0, f1])
    edge_corners = np.column_stack([c0, c1])
    return EdgeTopology(edges, face_edges, edge_faces, edge_corners, counts.astype(np.int64))


def boundary_loops(topo: EdgeTopology, n_vertices: int) -> np.ndarray:
    """Label of the boundary loop of every vertex, ``-1`` for interior vertices.

    Loops are numbered in the order of their smallest vertex index (the order used for
    per-loop boundary conditions).
    """
    be = topo.edges[topo.boundary]
    labels = np.full(n_vertices, -1, dtype=np.int64)
    if len(be) == 0:
        return labels
    G = sp.coo_matrix((np.ones(len(be)), (be[:, 0], be[:, 1])), shape=(n_vertices,) * 2)
    _, comp = connected_components(G, directed=False)
    on = np.zeros(n_vertices, dtype=bool)
    on[be.ravel()] = True
    # connected_components numbers components by their smallest node, so relabelling the
    # boundary ones in increasing order keeps "order of smallest vertex"
    _, labels[on] = np.unique(comp[on], return_inverse=True)
    return labels


def orientation(F: np.ndarray, topo: EdgeTopology) -> tuple[bool, np.ndarray | None]:
    """Whether the surface is orientable, and which faces to flip to orient it consistently.

    Works on the orientation double cover: two copies of every face, glued across each interior
    edge so that a path changes sheet exactly when it crosses an edge traversed in the same
    direction by both faces. The surface is orientable iff no face meets its own twin.

    Returns
    -------
    orientable : bool
    flip : (m,) bool array or None
        Faces whose winding must be reversed (relative to face 0 of each component);
        ``None`` if not orientable.
    """
    m = len(F)
    interior = topo.interior
    e = slice(None) if interior.all() else np.flatnonzero(interior)
    f0, f1 = topo.edge_faces[e, 0], topo.edge_faces[e, 1]
    c0, c1 = topo.edge_corners[e, 0], topo.edge_corners[e, 1]
    # the corner after the opposite corner is the start of the directed edge in that face
    corners = np.asarray(F).ravel()
    after = np.array([1, 2, 0])
    d0 = corners[3 * f0 + after[c0]] == topo.edges[e, 0]
    d1 = corners[3 * f1 + after[c1]] == topo.edges[e, 0]
    same = d0 == d1
    if not same.any():
        # the given winding is already consistent: the sheets never meet and nothing flips
        return True, np.zeros(m, dtype=bool)
    rows = np.concatenate([f0, f0 + m])
    cols = np.concatenate([np.where(same, f1 + m, f1), np.where(same, f1, f1 + m)])
    G = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(2 * m, 2 * m))
    _, lab = connected_components(G, directed=False)
    if np.any(lab[:m] == lab[m:]):
        return False, None
    # a component of an orientable surface is two sheets of the cover: the lower sheet label
    # names it; faces on the sheet of the component's first face keep their winding
    comp = np.minimum(lab[:m], lab[m:])
    first_face = np.full(2 * m, m)
    np.minimum.at(first_face, comp, np.arange(m))
    ref = lab[first_face[comp]]
    return True, lab[:m] != ref


def csr_from_sorted(rows: np.ndarray, cols: np.ndarray, values: np.ndarray, n: int):
    """The ``n × n`` CSR matrix of distinct entries given in row-major order.

    The same matrix as ``coo_matrix((values, (rows, cols))).tocsr()``, without its sort.
    """
    # the index type scipy would choose
    itype = np.int32 if max(n, len(rows)) < np.iinfo(np.int32).max else np.int64
    indptr = np.zeros(n + 1, dtype=itype)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return sp.csr_matrix((values, cols.astype(itype), indptr), shape=(n, n))
