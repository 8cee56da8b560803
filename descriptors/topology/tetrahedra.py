"""Triangles and edges of a tetrahedral mesh, their incidences, and the boundary surface.

The combinatorial counterpart of :mod:`descriptors.topology.edges` one dimension up: every
construction on a solid (its checks in :mod:`descriptors.mesh.solid_validate`, its generators in
:mod:`descriptors.topology.solid_generators`, its finite elements) starts from the
:class:`TetTopology` built here. Adjacency is built from unordered vertex keys, never from the
winding of the cells, so an inconsistently oriented mesh goes through the same code.

Local numbering of a cell ``(v0, v1, v2, v3)``: edge ``k`` joins the corners
``LOCAL_EDGES[k]``, in the order (0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3); triangle ``k``
is the one opposite corner ``k``, with corners ``LOCAL_TRIANGLES[k]`` and edges
``LOCAL_TRIANGLE_EDGES[k]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from descriptors.topology.edges import stable_order

LOCAL_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])
LOCAL_TRIANGLES = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
LOCAL_TRIANGLE_EDGES = np.array([[3, 4, 5], [1, 2, 5], [0, 2, 4], [0, 1, 3]])
LOCAL_EDGES.setflags(write=False)
LOCAL_TRIANGLES.setflags(write=False)
LOCAL_TRIANGLE_EDGES.setflags(write=False)


@dataclass(frozen=True)
class TetTopology:
    """Edges and triangles of a tetrahedral mesh and their incidences.

    Attributes
    ----------
    edges : (ne, 2) int64
        Vertex pairs, lower index first, in increasing order.
    cell_edges : (m, 6) int64
        ``cell_edges[c, k]`` is the edge joining the corners ``LOCAL_EDGES[k]`` of cell ``c``.
    triangles : (nt, 3) int64
        Vertex triples, ascending within a row, rows in increasing order.
    cell_triangles : (m, 4) int64
        ``cell_triangles[c, k]`` is the triangle opposite corner ``k`` of cell ``c``.
    triangle_cells : (nt, 2) int64
        The (first two) cells of each triangle, lower index first; ``-1`` in the second column
        for a boundary triangle.
    triangle_corners : (nt, 2) int64
        The corner opposite the triangle in each of ``triangle_cells`` (``-1`` where no cell).
    triangle_cell_count : (nt,) int64
        Cells containing each triangle (1 boundary, 2 interior, more: not a manifold).
    triangle_edges : (nt, 3) int64
        The edges of each triangle, in increasing order of edge index.
    """

    edges: np.ndarray
    cell_edges: np.ndarray
    triangles: np.ndarray
    cell_triangles: np.ndarray
    triangle_cells: np.ndarray
    triangle_corners: np.ndarray
    triangle_cell_count: np.ndarray
    triangle_edges: np.ndarray

    @property
    def interior(self) -> np.ndarray:
        """Boolean mask of interior triangles (exactly two cells)."""
        return self.triangle_cell_count == 2

    @property
    def boundary(self) -> np.ndarray:
        """Boolean mask of boundary triangles (one cell)."""
        return self.triangle_cell_count == 1


# The same numbering on the corners of a cell sorted by vertex index: edge (i, j) of sorted
# positions i < j is sorted edge _SORTED_EDGE[i, j]; the triangle opposite sorted position r
# has the sorted positions LOCAL_TRIANGLES[r], its lowest two joined by sorted edge
# _TRIANGLE_HEAD[r].
_SORTED_EDGE = np.full((4, 4), -1, dtype=np.int64)
_SORTED_EDGE[LOCAL_EDGES[:, 0], LOCAL_EDGES[:, 1]] = np.arange(6)
_SORTED_EDGE[LOCAL_EDGES[:, 1], LOCAL_EDGES[:, 0]] = np.arange(6)
_TRIANGLE_HEAD = _SORTED_EDGE[LOCAL_TRIANGLES[:, 0], LOCAL_TRIANGLES[:, 1]]


def corner_ranks(T: np.ndarray) -> np.ndarray:
    """Rank of every corner's vertex among the four of its cell (0 for the lowest).

    Returns
    -------
    (m, 4) int64 array, a permutation of 0..3 in every row (the vertices are distinct)
    """
    T = np.asarray(T)
    rank = np.zeros(T.shape, dtype=np.int64)
    for i, j in LOCAL_EDGES:
        below = T[:, i] > T[:, j]
        rank[:, i] += below
        rank[:, j] += ~below
    return rank


def cell_parity(T: np.ndarray) -> np.ndarray:
    """Parity (0 or 1) of the permutation sorting every cell's vertices: its inversions mod 2."""
    T = np.asarray(T)
    inversions = np.zeros(len(T), dtype=np.int64)
    for i, j in LOCAL_EDGES:
        inversions += T[:, i] > T[:, j]
    return inversions & 1


def orientation_signs(
    parity: np.ndarray, ranks: np.ndarray, cells: np.ndarray, corners: np.ndarray
) -> np.ndarray:
    """:func:`face_orientation` from :func:`cell_parity` and :func:`corner_ranks` of all cells.

    Sorting the cell with its corner ``k`` first moved to sorted position ``r`` costs
    ``k + r`` transpositions (mod 2) more than sorting the other three, so the sign
    ``(−1)^k × parity(triangle)`` is ``(−1)^(parity(cell) + r)``.
    """
    return np.where((parity[cells] + ranks[cells, corners]) & 1, -1, 1)


def _distinct(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct keys (ascending), the index of each key among them, and the stable order."""
    order = stable_order(keys)
    skeys = keys[order]
    new = np.empty(len(skeys), dtype=bool)
    new[:1] = True
    np.not_equal(skeys[1:], skeys[:-1], out=new[1:])
    inverse = np.empty(len(keys), dtype=np.int64)
    inverse[order] = np.cumsum(new) - 1
    return skeys[new], inverse, order


def tet_topology(T: np.ndarray) -> TetTopology:
    """Edges and triangles of the cells ``T`` with their incidences (vectorized).

    Everything is numbered on the corners sorted by vertex index first, where an edge or a
    triangle lists its vertices in ascending order without a sort of its own, and mapped back
    to the cells' own corners at the end.

    Parameters
    ----------
    T : (m, 4) int array
        Cells as vertex indices, four distinct vertices each.

    Returns
    -------
    TetTopology
    """
    T = np.asarray(T, dtype=np.int64)
    m = len(T)
    n = int(T.max()) + 1
    rank = corner_ranks(T)
    perm = np.argsort(T, axis=1, kind="stable")  # perm[c, r]: the corner of sorted position r
    S = np.take_along_axis(T, perm, axis=1)
    # edges: keys lo n + hi, distinct in increasing order
    ekey = S[:, LOCAL_EDGES[:, 0]] * n + S[:, LOCAL_EDGES[:, 1]]
    ukey, sorted_edges, _ = _distinct(ekey.ravel())
    edges = np.column_stack([ukey // n, ukey % n])
    sorted_edges = sorted_edges.reshape(m, 6)
    # triangles: keys (edge of the lowest two) n + highest, ordered as the vertex triples
    tkey = sorted_edges[:, _TRIANGLE_HEAD] * n + S[:, LOCAL_TRIANGLES[:, 2]]
    ukey, inverse, order = _distinct(tkey.ravel())
    nt = len(ukey)
    head = ukey // n
    triangles = np.column_stack([edges[head], ukey % n])
    # the slots (4 c + r) of each triangle in increasing order: the first is its lowest cell
    count = np.bincount(inverse, minlength=nt)
    start = np.zeros(nt, dtype=np.int64)
    np.cumsum(count[:-1], out=start[1:])
    first = order[start]
    second = np.where(count >= 2, order[np.minimum(start + 1, len(order) - 1)], -1)
    c0, r0 = np.divmod(first, 4)
    c1, r1 = np.divmod(second, 4)
    k0 = perm[c0, r0]
    k1 = np.where(second >= 0, perm[c1, r1], -1)
    c1[second < 0] = -1
    # the edges of a triangle (a, b, c) in increasing order: (a, b), (a, c), (b, c)
    lo_hi = sorted_edges[c0, _SORTED_EDGE[LOCAL_TRIANGLES[r0, 0], LOCAL_TRIANGLES[r0, 2]]]
    mid_hi = sorted_edges[c0, _SORTED_EDGE[LOCAL_TRIANGLES[r0, 1], LOCAL_TRIANGLES[r0, 2]]]
    # back to the cells' corners: corner k has sorted position rank[c, k]
    cell_edges = np.take_along_axis(
        sorted_edges, _SORTED_EDGE[rank[:, LOCAL_EDGES[:, 0]], rank[:, LOCAL_EDGES[:, 1]]], axis=1
    )
    return TetTopology(
        edges=edges,
        cell_edges=cell_edges,
        triangles=triangles,
        cell_triangles=np.take_along_axis(inverse.reshape(m, 4), rank, axis=1),
        triangle_cells=np.column_stack([c0, c1]),
        triangle_corners=np.column_stack([k0, k1]),
        triangle_cell_count=count.astype(np.int64),
        triangle_edges=np.column_stack([head, lo_hi, mid_hi]),
    )


def face_orientation(T: np.ndarray, cells: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Sign (±1) of the orientation cell ``cells`` induces on its triangle opposite ``corners``.

    The boundary of ``[v0 v1 v2 v3]`` is ``Σ_k (−1)^k [v0 … v̂k … v3]``; the sign is that
    coefficient times the parity of the permutation sorting the triangle's vertices. Two cells
    sharing a triangle are consistently oriented iff their signs on it differ.
    """
    P = np.asarray(T)[cells]
    local = np.arange(len(P))
    return orientation_signs(cell_parity(P), corner_ranks(P), local, np.asarray(corners))


def boundary_components(topo: TetTopology, n_vertices: int) -> np.ndarray:
    """Component of the boundary surface of every vertex, ``-1`` for interior vertices.

    Components are numbered in the order of their smallest vertex index (the order used for
    per-component boundary conditions), as :func:`descriptors.topology.edges.boundary_loops`
    numbers the boundary loops of a surface.
    """
    bt = topo.triangles[topo.boundary]
    labels = np.full(n_vertices, -1, dtype=np.int64)
    if len(bt) == 0:
        return labels
    rows = np.concatenate([bt[:, 0], bt[:, 1]])
    cols = np.concatenate([bt[:, 1], bt[:, 2]])
    G = sp.coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(n_vertices,) * 2)
    _, comp = connected_components(G, directed=False)
    on = np.zeros(n_vertices, dtype=bool)
    on[bt.ravel()] = True
    # components come numbered by their smallest node, so the order of smallest vertex stays
    _, labels[on] = np.unique(comp[on], return_inverse=True)
    return labels


def cell_components(topo: TetTopology, m: int) -> tuple[int, np.ndarray]:
    """Components of cells joined across their shared triangles.

    Returns
    -------
    n : int
    labels : (m,) int array
        Numbered in the order of each component's first cell.
    """
    if topo.triangle_cell_count.max() <= 2:
        inner = topo.interior
        rows, cols = topo.triangle_cells[inner, 0], topo.triangle_cells[inner, 1]
    else:
        # every cell joined to the first cell of each of its triangles (also of those in
        # more than two cells)
        rows = np.repeat(np.arange(m), 4)
        cols = topo.triangle_cells[topo.cell_triangles.ravel(), 0]
    G = sp.coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(m, m))
    n, labels = connected_components(G, directed=False)
    return int(n), labels.astype(np.int64)
