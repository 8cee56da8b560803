"""Real line bundles: the gauge signs of a transition set of edges.

A real bundle is a Z2 1-chain S of primal edges: crossing an edge of S (moving from one face to
its neighbour) flips the sign of the local representative of a section. A gauge stores per face
corner a sign σ(f, i) so that the corners of one vertex agree across edges not in S and
disagree across edges in S; edge nodes agree between the two faces unless the edge is in S.
:func:`descriptors.discretization.transport.transition_gauge` lays these signs out on the
local nodes of the element.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from descriptors.topology.edges import EdgeTopology


class BundleError(ValueError):
    """A transition set that is not a relative cycle."""


def _corner_pairs(F: np.ndarray, topo: EdgeTopology, edges: np.ndarray):
    """Corner indices (3 f + i) of both endpoints of ``edges`` in their two faces."""
    f0, f1 = topo.edge_faces[edges, 0], topo.edge_faces[edges, 1]
    out = []
    for end in (0, 1):
        v = topo.edges[edges, end]
        c0 = 3 * f0 + np.argmax(F[f0] == v[:, None], axis=1)
        c1 = 3 * f1 + np.argmax(F[f1] == v[:, None], axis=1)
        out.append((c0, c1))
    return out


def vertex_signs(
    F: np.ndarray, topo: EdgeTopology, S: np.ndarray, only_near_s: bool = False
) -> np.ndarray:
    """Gauge signs σ(f, i) of the vertex nodes for transition set ``S``.

    Works on a double cover of the corners: the corners of one vertex are joined across each
    interior edge of its fan, on the same sheet when the edge is not in S and across sheets when
    it is. Around an interior vertex S has even degree, so the two sheets stay apart; the sign of
    a corner says on which sheet it lies relative to its fan's reference, the fan's corner of
    lowest index, which is +1 (so a fan that S does not touch is +1 throughout).

    Parameters
    ----------
    F : (m, 3) int array
    topo : EdgeTopology
    S : (ne,) bool array
        Transition set.
    only_near_s : bool
        Join only across the edges at the vertices of S: the signs are the same, since every
        other fan is +1 throughout, and a short S costs a few fans instead of the whole mesh.

    Returns
    -------
    (m, 3) float64 array of ±1
    """
    m = len(F)
    n = 3 * m
    inner = topo.interior
    if only_near_s:
        at_s = np.zeros(int(F.max()) + 1, dtype=bool)
        at_s[topo.edges[S].ravel()] = True
        inner = inner & at_s[topo.edges].any(axis=1)
    interior = np.flatnonzero(inner)
    flip = S[interior]
    rows, cols = [], []
    for c0, c1 in _corner_pairs(F, topo, interior):
        rows += [c0, c0 + n]
        cols += [np.where(flip, c1 + n, c1), np.where(flip, c1, c1 + n)]
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    G = sp.coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(2 * n, 2 * n))
    _, lab = connected_components(G, directed=False)
    clash = np.flatnonzero(lab[:n] == lab[n:])
    if clash.size:
        v = int(F.ravel()[clash[0]])
        raise BundleError(
            f"transition set has odd degree at interior vertex {v}: not a relative Z2 cycle"
        )
    return np.where(lab[:n] < lab[n:], 1.0, -1.0).reshape(m, 3)


def edge_signs(topo: EdgeTopology, S: np.ndarray, m: int) -> np.ndarray:
    """Gauge signs of the edge nodes: +1 in an edge's first face, -1 in its second iff in S.

    Returns
    -------
    (m, 3) float64 array of ±1, entry (f, i) for the edge opposite corner i of face f.
    """
    sig = np.ones((m, 3))
    e = np.flatnonzero(topo.interior & S)
    sig[topo.edge_faces[e, 1], topo.edge_corners[e, 1]] = -1.0
    return sig


def holonomy(F: np.ndarray, topo: EdgeTopology, sigma: np.ndarray, loop: np.ndarray) -> int:
    """Holonomy (+1 or -1) of the bundle with vertex gauge ``sigma`` along a closed vertex loop.

    Along an edge (a, b) in any face f containing it, the section's representative keeps its
    sign relative to the gauge iff σ(f, a) σ(f, b) = +1; the product around a closed loop does
    not depend on the faces chosen.

    Parameters
    ----------
    loop : (p,) int array
        Vertex sequence of a closed loop (first vertex not repeated).
    """
    loop = np.asarray(loop, dtype=np.int64)
    a, b = loop, np.roll(loop, -1)
    n = int(F.max()) + 1
    keys = np.minimum(a, b) * n + np.maximum(a, b)
    ekeys = topo.edges[:, 0] * n + topo.edges[:, 1]
    e = np.searchsorted(ekeys, keys)
    if np.any(e >= len(ekeys)) or np.any(ekeys[np.minimum(e, len(ekeys) - 1)] != keys):
        raise ValueError("loop contains a pair of consecutive vertices that is not an edge")
    f = topo.edge_faces[e, 0]
    sa = sigma[f, np.argmax(F[f] == a[:, None], axis=1)]
    sb = sigma[f, np.argmax(F[f] == b[:, None], axis=1)]
    return int(np.prod(sa * sb))
