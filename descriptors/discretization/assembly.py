"""Assembly of a mesh's finite element space: the pattern and trivial matrices, once per mesh.

:func:`discretize` builds the space of one order (element of
:mod:`~descriptors.discretization.lagrange_triangle`, numbering of
:mod:`~descriptors.discretization.dofs`) and assembles the trivial bundle's stiffness and mass
on their CSC pattern, keeping for every nonzero one face that contributes to it. Every flat
bundle's matrices are then the trivial values times one unit factor per nonzero, read off the
bundle's gauge at that face (:mod:`descriptors.discretization.transport`):
:meth:`Discretization.matrices`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from descriptors.discretization.dofs import boundary_dofs, dof_map
from descriptors.discretization.edge_pattern import edge_pattern
from descriptors.discretization.lagrange_triangle import (
    check_order,
    local_matrices,
    reference_tensors,
)
from descriptors.discretization.transport import (
    gauged_matrices,
    representative_dtype,
    transition_gauge,
)
from descriptors.mesh.measure import face_areas_from_lengths
from descriptors.topology.edges import EdgeTopology, edge_topology, stable_order


@dataclass(frozen=True)
class Discretization:
    """A mesh's FE space of one order, with the trivial matrices assembled once.

    Attributes
    ----------
    F, L : arrays
        Faces and edge lengths.
    order : int
    topo : EdgeTopology
    dofs : (m, nl) int64
        Global node of each local node.
    n_dofs : int
    indptr, indices : arrays
        CSC pattern shared by every bundle's matrices.
    stiffness, mass : (nnz,) arrays
        Trivial-bundle values on the pattern.
    rep_face, rep_p, rep_q : (nnz,) arrays
        One contributing (face, local row, local column) per nonzero, where a bundle's factor
        on that nonzero is read off its gauge.
    """

    F: np.ndarray
    L: np.ndarray
    order: int
    topo: EdgeTopology
    dofs: np.ndarray
    n_dofs: int
    indptr: np.ndarray
    indices: np.ndarray
    stiffness: np.ndarray
    mass: np.ndarray
    rep_face: np.ndarray
    rep_p: np.ndarray
    rep_q: np.ndarray

    def node_signs(self, S: np.ndarray | None) -> np.ndarray:
        """Gauge of the real bundle with transition set ``S`` (``None``: trivial).

        See :func:`descriptors.discretization.transport.transition_gauge`.

        Returns
        -------
        (m, nl) float64 array of ±1
        """
        return transition_gauge(self.F, self.topo, self.order, S)

    def matrices(
        self, S: np.ndarray | None = None, gauge: np.ndarray | None = None
    ) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """Stiffness A and mass B of a bundle: the real one of transition set ``S``, or any
        flat bundle given by its gauge.

        Parameters
        ----------
        S : (ne,) bool array, optional
            Transition set of a real bundle (``None`` with no ``gauge``: the trivial bundle).
        gauge : (m, nl) array, optional
            The bundle's unit scalar per face and local node
            (:mod:`descriptors.discretization.transport`), real or complex: e.g.
            ``node_signs(S)`` computed already, or a U(1) bundle's phases. Takes precedence
            over ``S``.

        Returns
        -------
        A, B : csc_matrix
            Real symmetric for a real gauge, complex Hermitian for a complex one.
        """
        if gauge is None and S is not None and np.any(S):
            gauge = self.node_signs(S)
        return gauged_matrices(self, self.rep_face, gauge)

    def boundary_dofs(self, loops: np.ndarray | None = None) -> np.ndarray:
        """Global nodes on the boundary (of the given loops only, if ``loops`` is given).

        See :func:`descriptors.discretization.dofs.boundary_dofs`.
        """
        return boundary_dofs(self.F, self.topo, self.order, loops)


def discretize(
    F: np.ndarray,
    L: np.ndarray,
    order: int = 1,
    topo: EdgeTopology | None = None,
    *,
    area: np.ndarray | None = None,
) -> Discretization:
    """Build the FE space of ``order`` on a validated mesh and assemble its trivial matrices.

    Parameters
    ----------
    F : (m, 3) int array
    L : (m, 3) float array
        Edge lengths, ``L[f, i]`` opposite corner ``i``.
    order : {1, 2, 3}
    topo : EdgeTopology, optional
    area : (m,) array, optional
        Face areas from ``L`` (:func:`~descriptors.mesh.measure.face_areas_from_lengths`), when
        already computed.

    Returns
    -------
    Discretization
    """
    check_order(order)
    if topo is None:
        topo = edge_topology(F)
    if area is None:
        area = face_areas_from_lengths(L)
    if (
        order == 1
        and (topo.edges[:, 0] < topo.edges[:, 1]).all()
        and topo.edge_face_count.max() <= 2
    ):
        dofs, n_dofs = dof_map(F, topo, order)
        pattern = _p1_pattern(F, L, area, topo, n_dofs)
        return Discretization(F=F, L=L, order=order, topo=topo, dofs=dofs, n_dofs=n_dofs, **pattern)
    K, M = local_matrices(L, order, area)
    dofs, n_dofs = dof_map(F, topo, order)
    m, nl = dofs.shape
    rows = np.broadcast_to(dofs[:, :, None], (m, nl, nl)).ravel()
    cols = np.broadcast_to(dofs[:, None, :], (m, nl, nl)).ravel()
    key = cols * n_dofs + rows  # column-major order for CSC
    order_ = np.argsort(key, kind="stable")
    skey = key[order_]
    starts = np.flatnonzero(np.concatenate([[True], skey[1:] != skey[:-1]]))
    ukey = skey[starts]
    indices = (ukey % n_dofs).astype(np.int32)
    colcount = np.bincount(ukey // n_dofs, minlength=n_dofs)
    indptr = np.concatenate([[0], np.cumsum(colcount)]).astype(np.int32)
    stiffness = np.add.reduceat(K.ravel()[order_], starts)
    mass = np.add.reduceat(M.ravel()[order_], starts)
    rep = order_[starts]
    return Discretization(
        F=F,
        L=L,
        order=order,
        topo=topo,
        dofs=dofs,
        n_dofs=n_dofs,
        indptr=indptr,
        indices=indices,
        stiffness=stiffness,
        mass=mass,
        rep_face=(rep // (nl * nl)).astype(representative_dtype(m)),
        rep_p=((rep // nl) % nl).astype(np.int8),
        rep_q=(rep % nl).astype(np.int8),
    )


def _p1_pattern(F: np.ndarray, L: np.ndarray, area: np.ndarray, topo: EdgeTopology, n: int) -> dict:
    """The P1 CSC pattern, trivial values and representatives, read off the edges.

    The pattern comes from :func:`~descriptors.discretization.edge_pattern.edge_pattern`,
    and the local matrices need not be formed: P1 barycentric gradients make
    :func:`~descriptors.discretization.lagrange_triangle.local_matrices` reduce to its metric terms
    (every other term of the contraction is an exact zero), which are computed here with
    the same operations. Values are summed over faces in increasing face order and the
    representative is the entry of the lowest face, as in the general assembly, to the last
    bit (an edge has at most two faces here).
    """
    ne = len(topo.edges)
    lo = topo.edges[:, 0]
    _, Mref = reference_tensors(1)
    l2 = L**2
    # stiffness: l_a²/(4A) on the diagonal; (l_c² − l_a² − l_b²)/(8A) for the edge (a, b)
    # opposite corner c, the same in both directions of the edge
    diag_k = l2 / (4 * area[:, None])
    off_k = (l2 - l2[:, [1, 2, 0]] - l2[:, [2, 0, 1]]) / (8 * area[:, None])
    off_m = np.repeat(area * Mref[0, 1], 3)
    diag_m = np.repeat(area * Mref[0, 0], 3)

    pat = edge_pattern(topo.edges, n)
    dpos, pos_lh, pos_hl, nnz = pat.diagonal, pat.lo_hi, pat.hi_lo, pat.nnz
    stiffness, mass = np.empty(nnz), np.empty(nnz)
    # np.add.reduceat sums a long run pairwise: the diagonal is summed the same way as before
    corners = F.ravel()
    by_vertex = stable_order(corners)
    starts = np.empty(n, dtype=np.int64)
    starts[0] = 0
    np.cumsum(np.bincount(corners, minlength=n)[:-1], out=starts[1:])
    stiffness[dpos] = np.add.reduceat(diag_k.ravel()[by_vertex], starts)
    mass[dpos] = np.add.reduceat(diag_m[by_vertex], starts)
    fe = topo.face_edges.ravel()
    stiffness[pos_lh] = stiffness[pos_hl] = np.bincount(fe, weights=off_k.ravel(), minlength=ne)
    mass[pos_lh] = mass[pos_hl] = np.bincount(fe, weights=off_m, minlength=ne)

    rep_face = np.empty(nnz, dtype=representative_dtype(len(F)))
    rep_p = np.empty(nnz, dtype=np.int8)
    rep_q = np.empty(nnz, dtype=np.int8)
    first_corner = by_vertex[starts]
    rep_face[dpos] = first_corner // 3
    rep_p[dpos] = rep_q[dpos] = first_corner % 3
    # local nodes of the edge in its lowest face: the two corners after the opposite one,
    # as (lower, higher) vertex id
    f0, k0 = topo.edge_faces[:, 0], topo.edge_corners[:, 0]
    a, b = np.array([1, 2, 0])[k0], np.array([2, 0, 1])[k0]
    lo_at_a = corners[3 * f0 + a] == lo
    pl = np.where(lo_at_a, a, b)
    ph = np.where(lo_at_a, b, a)
    rep_face[pos_lh] = rep_face[pos_hl] = f0
    rep_p[pos_lh] = rep_q[pos_hl] = pl
    rep_q[pos_lh] = rep_p[pos_hl] = ph
    return {
        "indptr": pat.indptr,
        "indices": pat.indices,
        "stiffness": stiffness,
        "mass": mass,
        "rep_face": rep_face,
        "rep_p": rep_p,
        "rep_q": rep_q,
    }
