"""Real line bundles on a solid: the gauge signs of a transition set of triangles.

A real bundle on a tetrahedral mesh is a Z2 2-chain S of interior triangles with an even number
of them around every interior edge (a relative 2-cycle): moving from a cell to its neighbour
across a triangle of S flips the sign of the local representative of a section. A gauge stores
per cell corner a sign σ(c, i) so that the corners of one vertex agree across triangles not in
S and disagree across triangles in S; the nodes of an edge follow the corner at its lower end
(:func:`~descriptors.discretization.lagrange_tetrahedron.node_gauge`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from descriptors.discretization.lagrange_tetrahedron import n_local_nodes, node_gauge
from descriptors.discretization.transition_signs import BundleError
from descriptors.topology.tetrahedra import LOCAL_TRIANGLES, TetTopology


def solid_vertex_signs(T: np.ndarray, topo: TetTopology, S: np.ndarray) -> np.ndarray:
    """Gauge signs σ(c, i) of the corner nodes for transition set ``S``.

    Works on a double cover of the corners, as
    :func:`descriptors.discretization.transition_signs.vertex_signs` does on a surface: the
    corners of one vertex are joined across each interior triangle holding it, on the same
    sheet when the triangle is not in S and across sheets when it is. The link of a vertex is
    a sphere or a disk, so when S is a relative cycle the two sheets stay apart; a corner's
    sign says on which sheet it lies relative to the lowest corner of its vertex, which is +1.
    Only the triangles at vertices of S are joined: the corners of every other vertex are +1.

    Parameters
    ----------
    T : (m, 4) int array
    topo : TetTopology
    S : (nt,) bool array
        Transition set (interior triangles).

    Returns
    -------
    (m, 4) float64 array of ±1

    Raises
    ------
    BundleError
        If S is not a relative 2-cycle (the sheets meet at some vertex).
    """
    m = len(T)
    n = 4 * m
    at_s = np.zeros(int(T.max()) + 1, dtype=bool)
    at_s[topo.triangles[S].ravel()] = True
    inner = np.flatnonzero(topo.interior & at_s[topo.triangles].any(axis=1))
    c0, c1 = topo.triangle_cells[inner, 0], topo.triangle_cells[inner, 1]
    l0 = LOCAL_TRIANGLES[topo.triangle_corners[inner, 0]]
    l1 = LOCAL_TRIANGLES[topo.triangle_corners[inner, 1]]
    # the same vertex in both cells: both local triples sorted by global vertex
    o0 = np.argsort(T[c0[:, None], l0], axis=1)
    o1 = np.argsort(T[c1[:, None], l1], axis=1)
    a = (4 * c0[:, None] + np.take_along_axis(l0, o0, axis=1)).ravel()
    b = (4 * c1[:, None] + np.take_along_axis(l1, o1, axis=1)).ravel()
    flip = np.repeat(S[inner], 3)
    rows = np.concatenate([a, a + n])
    cols = np.concatenate([np.where(flip, b + n, b), np.where(flip, b, b + n)])
    G = sp.coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(2 * n, 2 * n))
    _, lab = connected_components(G, directed=False)
    clash = np.flatnonzero(lab[:n] == lab[n:])
    if clash.size:
        v = int(T.ravel()[clash[0]])
        raise BundleError(
            f"transition set is not a relative Z2 2-cycle: an odd number of its triangles "
            f"surround an interior edge at vertex {v}"
        )
    return np.where(lab[:n] < lab[n:], 1.0, -1.0).reshape(m, 4)


def solid_transition_gauge(
    T: np.ndarray, topo: TetTopology, order: int, S: np.ndarray | None
) -> np.ndarray:
    """Gauge of the real bundle with transition set ``S`` (``None``: the trivial bundle).

    Returns
    -------
    (m, nl) float64 array of ±1
    """
    if S is None or not np.any(S):
        return np.ones((len(T), n_local_nodes(order)))
    return node_gauge(T, solid_vertex_signs(T, topo, S), order)


def corner_signs_from_bits(corner_bits: np.ndarray, chi_bits: np.ndarray) -> np.ndarray:
    """Corner signs of bundle χ from a packed gauge per generator.

    Parameters
    ----------
    corner_bits : (m, 4, W) uint64 array
        Bit ``i``: the sign of generator ``i``'s bundle at the corner is −1.
    chi_bits : (W,) uint64 array
        The bundle's active generators, packed the same way.

    Returns
    -------
    (m, 4) float64 array of ±1
    """
    x = corner_bits & chi_bits
    parity = np.zeros(x.shape[:2], dtype=np.uint64)
    for w in range(x.shape[2]):
        v = x[:, :, w]
        for shift in (32, 16, 8, 4, 2, 1):  # fold the word onto its lowest bit
            v = v ^ (v >> np.uint64(shift))
        parity ^= v & np.uint64(1)
    return np.where(parity == 0, 1.0, -1.0)


def solid_holonomy(T: np.ndarray, topo: TetTopology, sigma: np.ndarray, loop: np.ndarray) -> int:
    """Holonomy (+1 or −1) of the bundle with corner gauge ``sigma`` along a closed vertex loop.

    Along an edge (a, b), in any cell c holding it, the section's representative keeps its sign
    relative to the gauge iff σ(c, a) σ(c, b) = +1: the cells around an edge are joined across
    triangles holding both ends, where both signs change together.

    Parameters
    ----------
    loop : (p,) int array
        Vertex sequence of a closed loop (first vertex not repeated).
    """
    loop = np.asarray(loop, dtype=np.int64)
    a, b = loop, np.roll(loop, -1)
    n = int(T.max()) + 1
    keys = np.minimum(a, b) * n + np.maximum(a, b)
    ekeys = topo.edges[:, 0] * n + topo.edges[:, 1]
    e = np.minimum(np.searchsorted(ekeys, keys), len(ekeys) - 1)
    if np.any(ekeys[e] != keys):
        raise ValueError("loop contains a pair of consecutive vertices that is not an edge")
    cell_of_edge = np.empty(len(topo.edges), dtype=np.int64)
    flat = topo.cell_edges.ravel()
    cell_of_edge[flat[::-1]] = (np.arange(len(flat)) // 6)[::-1]
    c = cell_of_edge[e]
    sa = sigma[c, np.argmax(T[c] == a[:, None], axis=1)]
    sb = sigma[c, np.argmax(T[c] == b[:, None], axis=1)]
    return int(np.prod(sa * sb))
