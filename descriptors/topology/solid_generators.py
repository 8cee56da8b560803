"""Generators of H_1(M; Z2) of a tetrahedral mesh and the transition sets of its bundles.

A real line bundle on a solid is named, as on a surface, by a χ string: character ``i`` is
``'1'`` when a section comes back with the opposite sign after running once along generator
loop ``i``. Its transition set is a set of interior triangles, a relative Z2 2-cycle (every
interior edge lies on an even number of them): crossing one of them from cell to cell flips
the sign of the local representative of a section.

Construction, the tree–cotree of surfaces one dimension up:

1. a spanning tree of the vertices over the edges, the shortest-path tree by edge length
   (``"shortest"``) or a breadth-first tree (``"bfs"``); every other edge closes one loop in it;
2. the triangles as relations among those loops (a triangle's three loops sum to zero),
   solved by :func:`descriptors.topology.z2_quotient.quotient_basis`: the ``β`` shortest loops
   that stay independent are the generators, and every edge gets its class, a Z2 1-cocycle per
   generator (zero on the tree);
3. the cocycles as a gauge per cell corner (the class of the edge from the cell's first
   corner), made constant across the triangles of a breadth-first spanning tree of the cells
   over interior triangles; the triangles where it still jumps, the cut surfaces where the
   fronts of that tree meet, are the transition sets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from descriptors.topology.classes import parse_chi
from descriptors.topology.edges import csr_from_sorted
from descriptors.topology.generators import GENERATOR_METHODS, Generator
from descriptors.topology.tetrahedra import TetTopology, corner_ranks, tet_topology
from descriptors.topology.z2_quotient import quotient_basis, unpack_bits


@dataclass(frozen=True)
class SolidGenerators:
    """A basis of H_1(M; Z2) of a tetrahedral mesh and the transition sets dual to it.

    Attributes
    ----------
    generators : tuple of Generator
        Closed loops along edges (``kind == "loop"``), shortest first.
    triangle_sets : (beta, nt) sparse int8 matrix
        Row ``i``: the transition set of the bundle that flips along generator ``i`` only.
    corner_bits : (m, 4, W) uint64 array
        The gauge these transition sets come from: bit ``i`` of corner ``(c, k)`` is set when
        the sign of bundle ``i`` at that corner is −1 (packed as by
        :func:`~descriptors.topology.z2_quotient.pack_bits`).
    method : str
    root : int
        Root vertex of the spanning tree.
    """

    generators: tuple[Generator, ...]
    triangle_sets: sp.csr_matrix
    corner_bits: np.ndarray
    method: str
    root: int

    @property
    def beta(self) -> int:
        return len(self.generators)


def solid_transition_set(gens: SolidGenerators, chi: str | np.ndarray) -> np.ndarray:
    """Triangles where a section of bundle χ changes sign: the XOR of the generators' sets.

    Returns
    -------
    (nt,) bool array
    """
    bits = parse_chi(chi, gens.beta) if isinstance(chi, str) else np.asarray(chi, np.int8)
    if gens.beta == 0:
        return np.zeros(gens.triangle_sets.shape[1], dtype=bool)
    return (np.asarray(gens.triangle_sets.T @ bits.astype(np.int64)).ravel() % 2).astype(bool)


def _tree(graph, root: int, shortest: bool) -> tuple[np.ndarray, np.ndarray]:
    """Predecessors (int64, ``-1`` at the root) and distances of a spanning tree of ``graph``.

    Distances are path lengths for the shortest-path tree, hop counts for the breadth-first one.
    """
    if shortest:
        dist, pred = dijkstra(graph, directed=False, indices=root, return_predecessors=True)
        pred = pred.astype(np.int64)
    else:
        order, pred = breadth_first_order(graph, root, directed=False, return_predecessors=True)
        pred = pred.astype(np.int64)
        pred[pred < 0] = -1
        dist = _depths(pred, order)
    pred[pred < 0] = -1
    return pred, dist


def _depths(pred: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Hop count to the root of every node of a tree (``inf`` where not reached).

    Pointer doubling: ``depth[v]`` is the number of hops from ``v`` to ``ptr[v]``, and both jump
    twice as far each round.
    """
    n = len(pred)
    ptr = np.where(pred >= 0, pred, np.arange(n))
    depth = (pred >= 0).astype(np.float64)
    while True:
        nxt = ptr[ptr]
        if np.array_equal(nxt, ptr):
            break
        depth = depth + depth[ptr]
        ptr = nxt
    reached = np.zeros(n, dtype=bool)
    reached[order] = True
    depth[~reached] = np.inf
    return depth


def _path_xor(pred: np.ndarray, step: np.ndarray) -> np.ndarray:
    """XOR of ``step`` over every node's path to the root of a tree, by pointer doubling.

    ``pred`` is ``-1`` at the root; ``step[v]`` (words per node) belongs to the tree edge from
    ``v`` to its parent and is zero at the root.
    """
    n = len(pred)
    ptr = np.where(pred >= 0, pred, np.arange(n))
    acc = step.copy()
    while True:
        nxt = ptr[ptr]
        if np.array_equal(nxt, ptr):
            break
        # a node that points at a root already adds the root's word, zero: no mask needed
        acc ^= acc[ptr]
        ptr = nxt
    return acc


def _walk_to_root(v: int, pred: np.ndarray, tree_edge: np.ndarray) -> tuple[list, list]:
    """Vertices and tree edges from ``v`` up to the root."""
    verts, edges = [int(v)], []
    while pred[verts[-1]] >= 0:
        edges.append(int(tree_edge[verts[-1]]))
        verts.append(int(pred[verts[-1]]))
    return verts, edges


def _loop(
    index: int, e: int, topo: TetTopology, pred: np.ndarray, tree_edge: np.ndarray
) -> Generator:
    """The closed loop of non-tree edge ``e`` through the tree (without the common stem)."""
    a, b = (int(x) for x in topo.edges[e])
    pa_v, pa_e = _walk_to_root(a, pred, tree_edge)
    pb_v, pb_e = _walk_to_root(b, pred, tree_edge)
    common = 0
    while common < min(len(pa_e), len(pb_e)) and pa_e[-1 - common] == pb_e[-1 - common]:
        common += 1
    pa_v, pa_e = pa_v[: len(pa_v) - common], pa_e[: len(pa_e) - common]
    pb_v, pb_e = pb_v[: len(pb_v) - common], pb_e[: len(pb_e) - common]
    verts = pa_v[::-1] + pb_v[:-1]
    edges = np.array(pa_e + pb_e + [e], np.int64)
    return Generator(index, "loop", np.array(verts, np.int64), edges)


def solid_tree_cotree(
    T: np.ndarray,
    L: np.ndarray,
    topo: TetTopology | None = None,
    method: str = "shortest",
    root: int | None = None,
) -> SolidGenerators:
    """Generators of H_1(M; Z2) and their dual transition sets on a connected solid.

    Parameters
    ----------
    T : (m, 4) int array
        Cells of a validated mesh (:func:`descriptors.mesh.solid_validate.validate_solid`).
    L : (m, 6) float array
        Edge lengths, ``L[c, k]`` of the edge joining corners ``LOCAL_EDGES[k]``.
    topo : TetTopology, optional
    method : {"shortest", "bfs"}
        Spanning tree of the vertices: shortest paths by edge length, or breadth-first.
    root : int, optional
        Root vertex of the tree (default 0).

    Returns
    -------
    SolidGenerators
    """
    if method not in GENERATOR_METHODS:
        raise ValueError(f"unknown generator method {method!r}; choose from {GENERATOR_METHODS}")
    T = np.asarray(T, dtype=np.int64)
    if topo is None:
        topo = tet_topology(T)
    n, m, ne, nt = int(T.max()) + 1, len(T), len(topo.edges), len(topo.triangles)
    root_v = 0 if root is None else int(root)
    if not 0 <= root_v < n:
        raise ValueError(f"root {root_v} out of range for {n} vertices")
    elen = np.zeros(ne)
    elen[topo.cell_edges.ravel()] = np.asarray(L, dtype=np.float64).ravel()

    # 1. the spanning tree of the vertices
    lo, hi = topo.edges[:, 0], topo.edges[:, 1]
    shortest = method == "shortest"
    G = csr_from_sorted(lo, hi, elen if shortest else np.ones(ne), n)
    pred, dist = _tree(G, root_v, shortest)
    children = np.flatnonzero(pred >= 0)
    ekey = lo * n + hi
    ck = np.minimum(children, pred[children]) * n + np.maximum(children, pred[children])
    tree_edge = np.full(n, -1, dtype=np.int64)
    tree_edge[children] = np.searchsorted(ekey, ck)
    in_tree = np.zeros(ne, dtype=bool)
    in_tree[tree_edge[children]] = True

    # 2. the loops of the other edges, with the triangles as relations
    loose = np.flatnonzero(~in_tree)
    column = np.full(ne, -1, dtype=np.int64)
    column[loose] = np.arange(len(loose))
    weight = (dist[lo] + dist[hi] + (elen if shortest else 1.0))[loose]
    basis, classes = quotient_basis(column[topo.triangle_edges], len(loose), weight)
    beta = len(basis)
    edge_bits = np.zeros((ne, classes.shape[1]), dtype=np.uint64)
    edge_bits[loose] = classes

    # 3. the cocycles as a gauge per corner, made constant across a spanning tree of the cells
    words = classes.shape[1]
    corner = np.zeros((m, 4, words), dtype=np.uint64)
    corner[:, 1:] = edge_bits[topo.cell_edges[:, :3]]
    inner = np.flatnonzero(topo.interior)
    c0, c1 = topo.triangle_cells[inner, 0], topo.triangle_cells[inner, 1]
    # the corner of a triangle's lowest vertex in each of its cells: sorted position 0, or 1
    # in the cell whose lowest vertex is the opposite corner
    ranks = corner_ranks(T).ravel()
    by_rank = np.argsort(T, axis=1, kind="stable").ravel()
    s0 = 4 * c0 + by_rank[4 * c0 + (ranks[4 * c0 + topo.triangle_corners[inner, 0]] == 0)]
    s1 = 4 * c1 + by_rank[4 * c1 + (ranks[4 * c1 + topo.triangle_corners[inner, 1]] == 0)]
    slots = corner.reshape(4 * m, words)
    jump = slots[s1] ^ slots[s0]
    D = sp.coo_matrix((inner + 1, (c0, c1)), shape=(m, m)).tocsr()
    root_cell = int(np.flatnonzero(T.ravel() == root_v)[0]) // 4
    _, cpred = breadth_first_order(D, root_cell, directed=False, return_predecessors=True)
    cpred = cpred.astype(np.int64)
    cpred[cpred < 0] = -1
    kids = np.flatnonzero(cpred >= 0)
    # the triangle between a cell and its parent: the one of the cell's four whose other
    # cell is the parent
    tri = topo.cell_triangles[kids]
    across = topo.triangle_cells[:, 0][tri] + topo.triangle_cells[:, 1][tri] - kids[:, None]
    parent_tri = tri[np.arange(len(kids)), np.argmax(across == cpred[kids, None], axis=1)]
    interior_index = np.cumsum(topo.interior) - 1
    step = np.zeros((m, words), dtype=np.uint64)
    step[kids] = jump[interior_index[parent_tri]]
    flip = _path_xor(cpred, step)
    corner ^= flip[:, None, :]
    jump ^= flip[c0] ^ flip[c1]

    bits = unpack_bits(jump, beta)  # (interior, beta)
    r, c = np.nonzero(bits.T)
    triangle_sets = sp.csr_matrix(
        (np.ones(len(r), np.int8), (r, inner[c])), shape=(beta, nt), dtype=np.int8
    )
    gens = tuple(_loop(i, int(loose[col]), topo, pred, tree_edge) for i, col in enumerate(basis))
    return SolidGenerators(gens, triangle_sets, corner, method, root_v)
