"""Global numbering of the nodes of the Lagrange P1–P3 spaces on a triangle mesh.

Vertices are ``0..n-1``; for P2 one node per edge, ``n + e``; for P3 two nodes per edge,
``n + 2e`` (nearer the lower vertex id) and ``n + 2e + 1``, then one bubble per face,
``n + 2 ne + f``. Local nodes are in the order of
:mod:`descriptors.discretization.lagrange_triangle`.
"""

from __future__ import annotations

import numpy as np

from descriptors.topology.edges import EdgeTopology, boundary_loops


def dof_map(F: np.ndarray, topo: EdgeTopology, order: int) -> tuple[np.ndarray, int]:
    """Global degree of freedom of every local node.

    Returns
    -------
    dofs : (m, nl) int64 array
    n_dofs : int
    """
    n = int(F.max()) + 1
    ne = len(topo.edges)
    if order == 1:
        return F.astype(np.int64), n
    if order == 2:
        return np.hstack([F, n + topo.face_edges]).astype(np.int64), n + ne
    m = len(F)
    cols = [F]
    for k in range(3):
        e = topo.face_edges[:, k]
        p, q = F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        # the edge's first global node is the one nearer its lower vertex id
        near_p = n + 2 * e + (p > q)
        near_q = n + 2 * e + (p < q)
        cols += [near_p[:, None], near_q[:, None]]
    cols.append((n + 2 * ne + np.arange(m))[:, None])
    return np.hstack(cols).astype(np.int64), n + 2 * ne + m


def boundary_dofs(
    F: np.ndarray, topo: EdgeTopology, order: int, loops: np.ndarray | None = None
) -> np.ndarray:
    """Global nodes on the boundary (of the given loops only, if ``loops`` is given).

    Loops are numbered as in :func:`descriptors.topology.edges.boundary_loops`.

    Returns
    -------
    (d,) int array, ascending
    """
    n = int(F.max()) + 1
    vloop = boundary_loops(topo, n)
    vsel = vloop >= 0 if loops is None else np.isin(vloop, loops) & (vloop >= 0)
    out = [np.flatnonzero(vsel)]
    if order > 1:
        be = np.flatnonzero(topo.boundary & vsel[topo.edges[:, 0]])
        if order == 2:
            out.append(n + be)
        else:
            out += [n + 2 * be, n + 2 * be + 1]
    return np.sort(np.concatenate(out))
