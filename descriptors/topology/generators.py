"""The relative tree–cotree generators of H_1(M, ∂M; Z2) and their dual loops.

One generator per independent relative Z2 cycle (a closed loop, or a path with both ends on the
boundary). A real line bundle is named by the generators across which its sections change sign:
the χ strings of :mod:`descriptors.topology.classes`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, dijkstra, minimum_spanning_tree

from descriptors.topology.edges import EdgeTopology, csr_from_sorted, edge_topology, stable_order

GENERATOR_METHODS = ("shortest", "bfs")


class TopologyError(RuntimeError):
    """The tree–cotree construction found a count that contradicts the Euler characteristic."""


@dataclass(frozen=True)
class Generator:
    """One generator of H_1(M, ∂M; Z2).

    Attributes
    ----------
    index : int
    kind : str
        ``"loop"`` (closed) or ``"path"`` (both ends on the boundary).
    vertices : (p,) int64
        Vertex sequence; for a loop the first vertex is not repeated at the end.
    edges : (q,) int64
        Indices (into ``EdgeTopology.edges``) of the edges it runs along.
    """

    index: int
    kind: str
    vertices: np.ndarray
    edges: np.ndarray

    def as_dict(self) -> dict:
        """JSON form: one entry of ``generators`` in the command line's JSON output."""
        return {"index": self.index, "kind": self.kind, "vertices": self.vertices.tolist()}


@dataclass(frozen=True)
class Generators:
    """A tree–cotree basis of H_1(M, ∂M; Z2) and its dual basis.

    Attributes
    ----------
    generators : tuple of Generator
    edge_sets : (beta, ne) sparse int8 matrix
        Row i is the edge indicator of generator i.
    dual_cycles : (ne, beta) sparse int8 matrix
        Column j is the indicator of the edges crossed by the closed dual loop through the
        cotree closed by leftover edge j. Generator i crosses dual loop j iff i == j, so the
        class of any relative Z2 cycle C is ``C @ dual_cycles % 2``.
    method : str
    root : int
        Base vertex for a closed surface, ``-1`` when the boundary is the root.
    """

    generators: tuple[Generator, ...]
    edge_sets: sp.csr_matrix
    dual_cycles: sp.csc_matrix
    method: str
    root: int

    @property
    def beta(self) -> int:
        return len(self.generators)


def _dedupe_pairs(u: np.ndarray, w: np.ndarray, weight: np.ndarray, n: int):
    """Keep one edge (smallest weight) per unordered node pair: sparse builders sum duplicates."""
    lo, hi = np.minimum(u, w), np.maximum(u, w)
    key = lo * n + hi
    order = stable_order(key)
    skey = key[order]
    if not (skey[1:] == skey[:-1]).any():
        return order, skey
    order = np.lexsort((weight, key))
    _, first = np.unique(key[order], return_index=True)
    keep = order[first]
    return keep, key[keep]


def tree_cotree(
    F: np.ndarray,
    L: np.ndarray,
    topo: EdgeTopology | None = None,
    method: str = "shortest",
    root: int | None = None,
    connected_beta: int | None = None,
) -> Generators:
    """Relative tree–cotree generators (Erickson–Whittlesey).

    All boundary vertices are contracted into one root (a closed surface uses ``root``, default
    vertex 0). Primal tree T: shortest-path tree by edge length (``"shortest"``) or breadth-first
    tree (``"bfs"``) from the root over interior edges. Dual tree T*: over faces adjacent across
    interior edges not in T, a maximum spanning tree with the weight of an edge = the length of
    the cycle it closes in T (``"shortest"``), or a breadth-first tree (``"bfs"``). Each of the
    ``beta`` leftover edges closes one loop, or one boundary-to-boundary path, in T.

    Parameters
    ----------
    F : (m, 3) int array
    L : (m, 3) float array
        Edge lengths, ``L[f, i]`` opposite corner ``i``.
    topo : EdgeTopology, optional
    method : {"shortest", "bfs"}
    root : int, optional
        Base vertex of a closed surface.
    connected_beta : int, optional
        β of the mesh when the caller knows it is connected (e.g. after validation): 0 returns
        the empty basis without building the trees (a third of ``prepare`` on a 100k sphere).

    Returns
    -------
    Generators
    """
    if method not in GENERATOR_METHODS:
        raise ValueError(f"unknown generator method {method!r}; choose from {GENERATOR_METHODS}")
    if topo is None:
        topo = edge_topology(F)
    nv = int(F.max()) + 1
    ne, m = len(topo.edges), len(F)
    elen = np.zeros(ne)
    elen[topo.face_edges.ravel()] = L.ravel()
    on_boundary = np.zeros(nv, dtype=bool)
    on_boundary[topo.edges[topo.boundary].ravel()] = True
    has_boundary = bool(on_boundary.any())
    if has_boundary:
        root_node = nv
        if root is not None:
            raise ValueError("root applies to closed surfaces only: the boundary is the root")
    else:
        root_node = 0 if root is None else int(root)
        if not 0 <= root_node < nv:
            raise ValueError(f"root {root_node} out of range for {nv} vertices")
    if connected_beta == 0:
        empty = sp.csr_matrix((0, ne), dtype=np.int8)
        return Generators((), empty, sp.csc_matrix((ne, 0), dtype=np.int8), method,
                          -1 if has_boundary else root_node)  # fmt: skip
    node = np.where(on_boundary, root_node, np.arange(nv))
    n_nodes = nv + 1

    interior = np.flatnonzero(topo.interior)
    if has_boundary:
        u, w = node[topo.edges[interior, 0]], node[topo.edges[interior, 1]]
        proper = u != w  # edges with both ends on the boundary are root self-loops
        cand = interior[proper]
        keep, key = _dedupe_pairs(u[proper], w[proper], elen[cand], n_nodes)
        pe = cand[keep]
        pu, pw = node[topo.edges[pe, 0]], node[topo.edges[pe, 1]]
        values = elen[pe] if method == "shortest" else np.ones(len(pe))
        G = sp.coo_matrix((values, (pu, pw)), shape=(n_nodes,) * 2).tocsr()
    else:
        # no contraction: the edges are distinct node pairs, already in (lower, higher)
        # order, which is the row-major order of the sparse matrix they form
        pe = interior
        pu, pw = topo.edges[pe, 0], topo.edges[pe, 1]
        key = pu * n_nodes + pw
        values = elen[pe] if method == "shortest" else np.ones(len(pe))
        G = csr_from_sorted(pu, pw, values, n_nodes)
    if method == "shortest":
        dist, pred = dijkstra(G, directed=False, indices=root_node, return_predecessors=True)
    else:
        _, pred = breadth_first_order(G, root_node, directed=False, return_predecessors=True)
        dist = None
    # csgraph hands back int32 indices: widen before forming pair keys (n² overflows int32)
    pred = pred.astype(np.int64)
    children = np.flatnonzero(pred >= 0)
    ck = np.minimum(children, pred[children]) * n_nodes + np.maximum(children, pred[children])
    tree_edges_of_node = np.full(n_nodes, -1, dtype=np.int64)
    tree_edges_of_node[children] = pe[np.searchsorted(key, ck)]
    in_tree = np.zeros(ne, dtype=bool)
    in_tree[tree_edges_of_node[children]] = True

    dual = interior[~in_tree[interior]]
    df0, df1 = topo.edge_faces[dual, 0], topo.edge_faces[dual, 1]
    if method == "shortest":
        dist = np.where(np.isfinite(dist), dist, 0.0)
        a, b = node[topo.edges[dual, 0]], node[topo.edges[dual, 1]]
        weight = dist[a] + dist[b] + elen[dual]
        # maximum spanning tree as a minimum one on positive reversed weights (zeros are
        # "no edge" to scipy)
        cost = weight.max() + 1.0 - weight if len(weight) else weight
    else:
        cost = np.ones(len(dual))
    dkeep, dkey = _dedupe_pairs(df0, df1, cost, m)
    de = dual[dkeep]
    # an edge's first face is its lower one, so the sorted keys are in row-major order
    d0, d1 = topo.edge_faces[de, 0], topo.edge_faces[de, 1]
    if (d0 < d1).all():
        D = csr_from_sorted(d0, d1, cost[dkeep], m)
    else:
        D = sp.coo_matrix((cost[dkeep], (d0, d1)), shape=(m, m)).tocsr()
    if method == "shortest":
        Tst = minimum_spanning_tree(D)
        Tcoo = Tst.tocoo()
        r, c = Tcoo.row.astype(np.int64), Tcoo.col.astype(np.int64)
        cotree = de[np.searchsorted(dkey, r * m + c)]
        # the dual tree as parent pointers over faces, for the dual loops (a tree has one
        # parent per node, whatever the traversal)
        _, fpred = breadth_first_order(Tst, 0, directed=False, return_predecessors=True)
        fpred = fpred.astype(np.int64)
        # of the two faces of a tree edge, the child is the one whose parent is the other
        child = np.where(fpred[r] == c, r, c)
        face_parent_edge = np.full(m, -1, dtype=np.int64)
        face_parent_edge[child] = cotree
    else:
        _, fpred = breadth_first_order(D, 0, directed=False, return_predecessors=True)
        fpred = fpred.astype(np.int64)
        kids = np.flatnonzero(fpred >= 0)
        tk = np.minimum(kids, fpred[kids]) * m + np.maximum(kids, fpred[kids])
        cotree = de[np.searchsorted(dkey, tk)]
        face_parent_edge = np.full(m, -1, dtype=np.int64)
        face_parent_edge[kids] = cotree
    in_cotree = np.zeros(ne, dtype=bool)
    in_cotree[cotree] = True
    leftover = interior[~in_tree[interior] & ~in_cotree[interior]]

    chi_euler = nv - ne + m
    beta_expected = (1 - chi_euler) if has_boundary else (2 - chi_euler)
    if len(leftover) != beta_expected or len(cotree) != m - 1:
        raise TopologyError(
            f"tree-cotree found {len(leftover)} generators (expected {beta_expected}) and a "
            f"dual tree of {len(cotree)} edges (expected {m - 1}); is the mesh connected?"
        )

    gens, rows_g, cols_g, rows_d, cols_d = [], [], [], [], []
    for j, e in enumerate(leftover):
        a, b = topo.edges[e]
        pa_v, pa_e = _walk_to_root(a, node, pred, tree_edges_of_node, topo, root_node)
        pb_v, pb_e = _walk_to_root(b, node, pred, tree_edges_of_node, topo, root_node)
        # drop the common part above the lowest common ancestor
        common = 0
        while (
            common < min(len(pa_e), len(pb_e))
            and pa_e[len(pa_e) - 1 - common] == pb_e[len(pb_e) - 1 - common]
        ):
            common += 1
        pa_e, pb_e = pa_e[: len(pa_e) - common], pb_e[: len(pb_e) - common]
        pa_v, pb_v = pa_v[: len(pa_v) - common], pb_v[: len(pb_v) - common]
        if pa_v[-1] == pb_v[-1] and not on_boundary[pa_v[-1]]:
            kind, verts = "loop", pa_v[::-1] + pb_v[:-1]
        else:  # both halves end on the boundary: a relative cycle
            kind, verts = "path", pa_v[::-1] + pb_v
        edges_j = np.array(pa_e + pb_e + [int(e)], dtype=np.int64)
        gens.append(Generator(j, kind, np.array(verts, dtype=np.int64), edges_j))
        rows_g.append(np.full(len(edges_j), j))
        cols_g.append(edges_j)
        dual_e = _dual_loop(topo.edge_faces[e], fpred, face_parent_edge) + [int(e)]
        rows_d.append(np.array(dual_e, dtype=np.int64))
        cols_d.append(np.full(len(dual_e), j))
    beta = len(gens)
    cat = (lambda xs: np.concatenate(xs)) if beta else (lambda xs: np.zeros(0, np.int64))
    edge_sets = sp.coo_matrix(
        (np.ones(sum(map(len, cols_g)), np.int8), (cat(rows_g), cat(cols_g))), shape=(beta, ne)
    ).tocsr()
    dual_cycles = sp.coo_matrix(
        (np.ones(sum(map(len, rows_d)), np.int8), (cat(rows_d), cat(cols_d))), shape=(ne, beta)
    ).tocsc()
    return Generators(
        tuple(gens), edge_sets, dual_cycles, method, -1 if has_boundary else root_node
    )


def _walk_to_root(v, node, pred, tree_edge, topo, root_node):
    """Vertices and tree edges from vertex ``v`` up to the root (a boundary vertex or the base)."""
    verts, edges = [int(v)], []
    cur = int(v)
    while node[cur] != root_node:
        e = int(tree_edge[node[cur]])
        a, b = topo.edges[e]
        cur = int(b if a == cur else a)
        verts.append(cur)
        edges.append(e)
    return verts, edges


def _dual_loop(faces, fpred, face_parent_edge):
    """Cotree edges on the dual-tree path between the two faces of a leftover edge."""
    up = []
    seen = {}
    f = int(faces[0])
    while f >= 0:
        seen[f] = len(up)
        up.append(f)
        f = int(fpred[f])
    path_b = []
    g = int(faces[1])
    while g not in seen:
        path_b.append(int(face_parent_edge[g]))
        g = int(fpred[g])
    path_a = [int(face_parent_edge[x]) for x in up[: seen[g]]]
    return path_a + path_b
