"""Assembly of a solid's finite element space: the pattern and trivial matrices, once per mesh.

The tetrahedral counterpart of :mod:`descriptors.discretization.assembly`: the element of
:mod:`~descriptors.discretization.lagrange_tetrahedron`, global nodes numbered vertices
``0..n-1`` then (P2) one per edge, ``n + e``, and the trivial bundle's stiffness and mass
assembled on their CSC pattern, keeping for every nonzero one cell that contributes to it.
Every real bundle's matrices are the trivial values times one sign per nonzero, read off its
gauge at that cell (:mod:`descriptors.discretization.transport` explains why one cell does).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from descriptors.discretization.edge_pattern import edge_pattern
from descriptors.discretization.lagrange_tetrahedron import (
    check_order,
    local_matrices,
    metric_entries,
    reference_tensors,
)
from descriptors.discretization.solid_signs import solid_transition_gauge
from descriptors.discretization.transport import gauged_matrices, representative_dtype
from descriptors.mesh.solid_measure import volumes_from_lengths
from descriptors.topology.tetrahedra import (
    LOCAL_EDGES,
    TetTopology,
    boundary_components,
    tet_topology,
)


def solid_dof_map(T: np.ndarray, topo: TetTopology, order: int) -> tuple[np.ndarray, int]:
    """Global node of every local node.

    Returns
    -------
    dofs : (m, nl) int64 array
    n_dofs : int
    """
    n = int(T.max()) + 1
    if order == 1:
        return T.astype(np.int64), n
    return np.hstack([T, n + topo.cell_edges]).astype(np.int64), n + len(topo.edges)


def solid_boundary_dofs(
    T: np.ndarray, topo: TetTopology, order: int, components: np.ndarray | None = None
) -> np.ndarray:
    """Global nodes on the boundary (of the given boundary components only, if given).

    Components are numbered as in :func:`descriptors.topology.tetrahedra.boundary_components`.

    Returns
    -------
    (d,) int array, ascending
    """
    n = int(T.max()) + 1
    label = boundary_components(topo, n)
    vsel = label >= 0 if components is None else np.isin(label, components) & (label >= 0)
    out = [np.flatnonzero(vsel)]
    if order > 1:
        bt = np.flatnonzero(topo.boundary)
        be = np.unique(topo.triangle_edges[bt].ravel())
        out.append(n + be[vsel[topo.edges[be, 0]]])
    return np.sort(np.concatenate(out))


@dataclass(frozen=True)
class SolidDiscretization:
    """A solid's FE space of one order, with the trivial matrices assembled once.

    Attributes
    ----------
    T, L : arrays
        Cells and edge lengths.
    order : int
    topo : TetTopology
    dofs : (m, nl) int64
        Global node of each local node.
    n_dofs : int
    indptr, indices : arrays
        CSC pattern shared by every bundle's matrices.
    stiffness, mass : (nnz,) arrays
        Trivial-bundle values on the pattern.
    rep_cell, rep_p, rep_q : (nnz,) arrays
        One contributing (cell, local row, local column) per nonzero, where a bundle's sign on
        that nonzero is read off its gauge.
    """

    T: np.ndarray
    L: np.ndarray
    order: int
    topo: TetTopology
    dofs: np.ndarray
    n_dofs: int
    indptr: np.ndarray
    indices: np.ndarray
    stiffness: np.ndarray
    mass: np.ndarray
    rep_cell: np.ndarray
    rep_p: np.ndarray
    rep_q: np.ndarray

    def node_signs(self, S: np.ndarray | None) -> np.ndarray:
        """Gauge of the real bundle with transition set ``S`` (``None``: trivial).

        See :func:`descriptors.discretization.solid_signs.solid_transition_gauge`.

        Returns
        -------
        (m, nl) float64 array of ±1
        """
        return solid_transition_gauge(self.T, self.topo, self.order, S)

    def matrices(
        self, S: np.ndarray | None = None, gauge: np.ndarray | None = None
    ) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """Stiffness A and mass B of the real bundle of transition set ``S``, or of a gauge.

        Parameters
        ----------
        S : (nt,) bool array, optional
            Transition set (``None`` with no ``gauge``: the trivial bundle).
        gauge : (m, nl) array, optional
            The bundle's sign per cell and local node, e.g. ``node_signs(S)`` computed already;
            takes precedence over ``S``.

        Returns
        -------
        A, B : csc_matrix
        """
        if gauge is None and S is not None and np.any(S):
            gauge = self.node_signs(S)
        return gauged_matrices(self, self.rep_cell, gauge)

    def boundary_dofs(self, components: np.ndarray | None = None) -> np.ndarray:
        """Global nodes on the boundary (of the given components only, if given).

        See :func:`solid_boundary_dofs`.
        """
        return solid_boundary_dofs(self.T, self.topo, self.order, components)


def discretize_solid(
    T: np.ndarray,
    L: np.ndarray,
    order: int = 1,
    topo: TetTopology | None = None,
    *,
    volume: np.ndarray | None = None,
) -> SolidDiscretization:
    """Build the FE space of ``order`` on a validated solid and assemble its trivial matrices.

    Parameters
    ----------
    T : (m, 4) int array
    L : (m, 6) float array
        Edge lengths, ``L[c, k]`` of the edge joining corners ``LOCAL_EDGES[k]``.
    order : {1, 2}
    topo : TetTopology, optional
    volume : (m,) array, optional
        Cell volumes, when already computed.

    Returns
    -------
    SolidDiscretization
    """
    check_order(order)
    T = np.asarray(T, dtype=np.int64)
    if topo is None:
        topo = tet_topology(T)
    if volume is None:
        volume = volumes_from_lengths(L)
    dofs, n_dofs = solid_dof_map(T, topo, order)
    if order == 1:
        return SolidDiscretization(
            T=T, L=np.asarray(L), order=1, topo=topo, dofs=dofs, n_dofs=n_dofs,
            **_p1_assembly(T, L, volume, topo, n_dofs),
        )  # fmt: skip
    K, M = local_matrices(L, order, volume)
    m, nl = dofs.shape
    rows = np.broadcast_to(dofs[:, :, None], (m, nl, nl)).ravel()
    cols = np.broadcast_to(dofs[:, None, :], (m, nl, nl)).ravel()
    key = cols * n_dofs + rows  # column-major order for CSC
    order_ = np.argsort(key, kind="stable")
    skey = key[order_]
    new = np.empty(len(skey), dtype=bool)
    new[:1] = True
    np.not_equal(skey[1:], skey[:-1], out=new[1:])
    starts = np.flatnonzero(new)
    ukey = skey[starts]
    itype = np.int32 if len(ukey) < np.iinfo(np.int32).max else np.int64
    indices = (ukey % n_dofs).astype(itype)
    indptr = np.zeros(n_dofs + 1, dtype=itype)
    np.cumsum(np.bincount(ukey // n_dofs, minlength=n_dofs), out=indptr[1:])
    rep = order_[starts]
    return SolidDiscretization(
        T=T,
        L=np.asarray(L),
        order=order,
        topo=topo,
        dofs=dofs,
        n_dofs=n_dofs,
        indptr=indptr,
        indices=indices,
        stiffness=np.add.reduceat(K.ravel()[order_], starts),
        mass=np.add.reduceat(M.ravel()[order_], starts),
        rep_cell=(rep // (nl * nl)).astype(representative_dtype(m)),
        rep_p=((rep // nl) % nl).astype(np.int8),
        rep_q=(rep % nl).astype(np.int8),
    )


def _p1_assembly(
    T: np.ndarray, L: np.ndarray, volume: np.ndarray, topo: TetTopology, n: int
) -> dict[str, np.ndarray]:
    """The P1 CSC pattern, trivial values and representatives, read off the edges.

    The pattern comes from :func:`~descriptors.discretization.edge_pattern.edge_pattern`
    (no sort of the ``16 m`` local entries). The values are the local matrices' ten distinct
    entries (:func:`~descriptors.discretization.lagrange_tetrahedron.metric_entries`) summed
    over the cells of each vertex and edge, and the representative of a nonzero is its entry
    in the lowest cell holding both nodes, as in the general assembly.
    """
    ne = len(topo.edges)
    lo = topo.edges[:, 0]
    pat = edge_pattern(topo.edges, n)
    dpos, pos_lh, pos_hl, nnz = pat.diagonal, pat.lo_hi, pat.hi_lo, pat.nnz

    diagonal, off = metric_entries(L)
    _, Mref = reference_tensors(1)
    corners, cell_edges = T.ravel(), topo.cell_edges.ravel()
    stiffness, mass = np.empty(nnz), np.empty(nnz)
    stiffness[dpos] = np.bincount(corners, (volume[:, None] * diagonal).ravel(), n)
    mass[dpos] = np.bincount(corners, np.repeat(volume * Mref[0, 0], 4), n)
    stiffness[pos_lh] = stiffness[pos_hl] = np.bincount(
        cell_edges, (volume[:, None] * off).ravel(), ne
    )
    mass[pos_lh] = mass[pos_hl] = np.bincount(cell_edges, np.repeat(volume * Mref[0, 1], 6), ne)

    # the first corner of every vertex and the first slot (6 c + k) of every edge
    first_corner = np.full(n, len(corners), dtype=np.int64)
    np.minimum.at(first_corner, corners, np.arange(len(corners)))
    first_slot = np.full(ne, len(cell_edges), dtype=np.int64)
    np.minimum.at(first_slot, cell_edges, np.arange(len(cell_edges)))
    cell, k = np.divmod(first_slot, 6)
    a, b = LOCAL_EDGES[k, 0], LOCAL_EDGES[k, 1]
    lo_at_a = T[cell, a] == lo
    p_lo, p_hi = np.where(lo_at_a, a, b), np.where(lo_at_a, b, a)
    rep_cell = np.empty(nnz, dtype=representative_dtype(len(T)))
    rep_p = np.empty(nnz, dtype=np.int8)
    rep_q = np.empty(nnz, dtype=np.int8)
    rep_cell[dpos] = first_corner // 4
    rep_p[dpos] = rep_q[dpos] = first_corner % 4
    rep_cell[pos_lh] = rep_cell[pos_hl] = cell
    rep_p[pos_lh] = rep_q[pos_hl] = p_lo
    rep_q[pos_lh] = rep_p[pos_hl] = p_hi
    return {
        "indptr": pat.indptr,
        "indices": pat.indices,
        "stiffness": stiffness,
        "mass": mass,
        "rep_cell": rep_cell,
        "rep_p": rep_p,
        "rep_q": rep_q,
    }
