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


def _unique_rows(rows: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of ascending vertex tuples, in increasing order, and the inverse map."""
    _, first, inverse = np.unique(_row_key(rows, n), return_index=True, return_inverse=True)
    return rows[first], inverse.reshape(-1)


def _row_key(rows: np.ndarray, n: int) -> np.ndarray:
    """One integer per row of vertex indices below ``n``, equal for equal rows, ordered as the
    rows are lexicographically.

    Directly ``Σ_j rows[:, j] n^(w−1−j)`` when that fits in int64; else the leading columns
    are numbered first and the number combined with the last column.
    """
    width = rows.shape[1]
    if float(n) ** width < 2.0**62:
        key = rows[:, 0].astype(np.int64)
        for j in range(1, width):
            key = key * n + rows[:, j]
        return key
    _, head = np.unique(_row_key(rows[:, :-1], n), return_inverse=True)
    return head.reshape(-1).astype(np.int64) * n + rows[:, -1]


def tet_topology(T: np.ndarray) -> TetTopology:
    """Edges and triangles of the cells ``T`` with their incidences (vectorized).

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
    pairs = np.sort(T[:, LOCAL_EDGES].reshape(-1, 2), axis=1)
    edges, cell_edges = _unique_rows(pairs, n)
    cell_edges = cell_edges.reshape(m, 6)
    triples = np.sort(T[:, LOCAL_TRIANGLES].reshape(-1, 3), axis=1)
    triangles, inverse = _unique_rows(triples, n)
    nt = len(triangles)
    cell_triangles = inverse.reshape(m, 4)
    # the slots (4 c + k) of each triangle in increasing order: the first is its lowest cell
    order = np.argsort(inverse, kind="stable")
    count = np.bincount(inverse, minlength=nt)
    start = np.zeros(nt, dtype=np.int64)
    np.cumsum(count[:-1], out=start[1:])
    first = order[start]
    second = np.where(count >= 2, order[np.minimum(start + 1, len(order) - 1)], -1)
    c0, k0 = np.divmod(first, 4)
    c1, k1 = np.divmod(second, 4)
    c1[second < 0] = k1[second < 0] = -1
    tri_edges = np.sort(cell_edges[c0[:, None], LOCAL_TRIANGLE_EDGES[k0]], axis=1)
    return TetTopology(
        edges=edges,
        cell_edges=cell_edges,
        triangles=triangles,
        cell_triangles=cell_triangles,
        triangle_cells=np.column_stack([c0, c1]),
        triangle_corners=np.column_stack([k0, k1]),
        triangle_cell_count=count.astype(np.int64),
        triangle_edges=tri_edges,
    )


def face_orientation(T: np.ndarray, cells: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Sign (±1) of the orientation cell ``cells`` induces on its triangle opposite ``corners``.

    The boundary of ``[v0 v1 v2 v3]`` is ``Σ_k (−1)^k [v0 … v̂k … v3]``; the sign is that
    coefficient times the parity of the permutation sorting the triangle's vertices. Two cells
    sharing a triangle are consistently oriented iff their signs on it differ.
    """
    tri = T[cells[:, None], LOCAL_TRIANGLES[corners]]
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    inversions = (a > b).astype(np.int64) + (a > c) + (b > c)
    return np.where((inversions + corners) % 2 == 0, 1, -1)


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
    # every cell joined to the first cell of each of its triangles (also of those in more
    # than two cells)
    rows = np.repeat(np.arange(m), 4)
    cols = topo.triangle_cells[topo.cell_triangles.ravel(), 0]
    G = sp.coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(m, m))
    n, labels = connected_components(G, directed=False)
    return int(n), labels.astype(np.int64)
