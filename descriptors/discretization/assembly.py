"""Lagrange P1–P3 finite elements on flat triangles with sign-flipped (bundle) assembly.

Local matrices come from each face's three edge lengths only (the intrinsic metric), using
exact integration of polynomials in barycentric coordinates. Global degrees of freedom:
vertices ``0..n-1``; for P2 one node per edge, ``n + e``; for P3 two nodes per edge,
``n + 2e`` (nearer the lower vertex id) and ``n + 2e + 1``, then one bubble per face,
``n + 2 ne + f``.

Signed assembly: the global entry (p, q) sums σ_p(f) σ_q(f) K_f[p, q] over the faces f that
contain both nodes. Two faces share at most one edge, and across an edge both factors flip
together, so the product is the same in every such face: the bundle matrix is the trivial
one with one sign per nonzero. :class:`Discretization` therefore assembles once and re-signs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from math import factorial

import numpy as np
import scipy.sparse as sp

from descriptors.discretization.gauge import edge_signs, vertex_signs
from descriptors.mesh.validate import face_areas_from_lengths
from descriptors.topology.generators import (
    EdgeTopology,
    boundary_loops,
    edge_topology,
    stable_order,
)

ORDERS = (1, 2, 3)


def _lattice_nodes(order: int) -> list[tuple[int, int, int]]:
    """Barycentric multi-indices of the local nodes in the project's local order."""
    n = order
    nodes = [(n, 0, 0), (0, n, 0), (0, 0, n)]
    if n == 2:
        nodes += [(0, 1, 1), (1, 0, 1), (1, 1, 0)]  # edge k is opposite corner k
    elif n == 3:
        for k in range(3):
            p, q = (k + 1) % 3, (k + 2) % 3
            for near_p in (True, False):  # node nearer corner p first
                a = [0, 0, 0]
                a[p], a[q] = (2, 1) if near_p else (1, 2)
                nodes.append(tuple(a))
        nodes.append((1, 1, 1))
    return nodes


def _poly_mul(p: dict, q: dict) -> dict:
    out: dict = {}
    for ea, ca in p.items():
        for eb, cb in q.items():
            e = (ea[0] + eb[0], ea[1] + eb[1], ea[2] + eb[2])
            out[e] = out.get(e, 0.0) + ca * cb
    return out


def _poly_diff(p: dict, a: int) -> dict:
    out: dict = {}
    for e, c in p.items():
        if e[a]:
            f = list(e)
            f[a] -= 1
            out[tuple(f)] = out.get(tuple(f), 0.0) + c * e[a]
    return out


def _poly_integral(p: dict) -> float:
    """∫_T p(λ) dA / area(T), exact: ∫ λ^α dA = 2A α! / (|α| + 2)!."""
    return sum(
        c * 2.0 * factorial(e[0]) * factorial(e[1]) * factorial(e[2]) / factorial(sum(e) + 2)
        for e, c in p.items()
    )


def lagrange_basis(order: int) -> list[dict]:
    """Lagrange basis of ``order`` in the local node order, as polynomials in barycentrics.

    Each polynomial is a dict mapping exponents ``(i, j, k)`` of ``(λ_0, λ_1, λ_2)`` to
    coefficients.
    """
    basis = []
    for alpha in _lattice_nodes(order):
        phi = {(0, 0, 0): 1.0}
        for a in range(3):
            for j in range(alpha[a]):
                e = [0, 0, 0]
                e[a] = 1
                # factor (order λ_a − j) / (j + 1)
                phi = _poly_mul(phi, {tuple(e): order / (j + 1), (0, 0, 0): -j / (j + 1)})
        basis.append(phi)
    return basis


@cache
def reference_tensors(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Geometry-free parts of the local matrices.

    Returns
    -------
    R : (3, 3, nl, nl) array
        ``R[a, b, p, q] = ∫ ∂_a φ_p ∂_b φ_q dA / area``, derivatives in barycentric λ_a.
    Mref : (nl, nl) array
        ``∫ φ_p φ_q dA / area``.
    """
    if order not in ORDERS:
        raise ValueError(f"element order must be one of {ORDERS}, got {order}")
    basis = lagrange_basis(order)
    nl = len(basis)
    d = [[_poly_diff(phi, a) for a in range(3)] for phi in basis]
    R = np.zeros((3, 3, nl, nl))
    Mref = np.zeros((nl, nl))
    for p in range(nl):
        for q in range(nl):
            Mref[p, q] = _poly_integral(_poly_mul(basis[p], basis[q]))
            for a in range(3):
                for b in range(3):
                    R[a, b, p, q] = _poly_integral(_poly_mul(d[p][a], d[q][b]))
    R.setflags(write=False)
    Mref.setflags(write=False)
    return R, Mref


def local_matrices(
    L: np.ndarray, order: int, area: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and mass matrices of every face from its edge lengths.

    With barycentric gradients, area·∇λ_a·∇λ_a = l_a²/(4A) and, for a ≠ b with c the third
    index, area·∇λ_a·∇λ_b = (l_c² − l_a² − l_b²)/(8A).

    Parameters
    ----------
    L : (m, 3) array
        Edge lengths, ``L[f, i]`` opposite corner ``i``.
    order : {1, 2, 3}
    area : (m,) array, optional
        Face areas, when already computed from ``L`` by
        :func:`~descriptors.mesh.validate.face_areas_from_lengths`.

    Returns
    -------
    K, M : (m, nl, nl) arrays
    """
    R, Mref = reference_tensors(order)
    if area is None:
        area = face_areas_from_lengths(L)
    l2 = L**2
    G = np.empty((len(L), 3, 3))
    for a in range(3):
        G[:, a, a] = l2[:, a] / (4 * area)
        b, c = (a + 1) % 3, (a + 2) % 3
        G[:, a, b] = G[:, b, a] = (l2[:, c] - l2[:, a] - l2[:, b]) / (8 * area)
    K = np.einsum("fab,abpq->fpq", G, R, optimize=True)
    M = area[:, None, None] * Mref[None]
    return K, M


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
        One contributing (face, local row, local column) per nonzero, to read its sign.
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
        """Gauge sign of every local node for transition set ``S`` (``None``: trivial).

        Returns
        -------
        (m, nl) float64 array of ±1
        """
        m, nl = self.dofs.shape
        if S is None or not np.any(S):
            return np.ones((m, nl))
        sv = vertex_signs(self.F, self.topo, S)
        if self.order == 1:
            return sv
        se = edge_signs(self.topo, S, m)
        if self.order == 2:
            return np.hstack([sv, se])
        return np.hstack([sv, np.repeat(se, 2, axis=1), np.ones((m, 1))])

    def matrices(
        self, S: np.ndarray | None = None, signs: np.ndarray | None = None
    ) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """Stiffness A and mass B of the bundle with transition set ``S``.

        ``signs``, if given, are ``node_signs(S)`` computed already (e.g. as the product of
        the generators' signs, see :func:`descriptors.bundles.solve.generator_signs`).
        """
        shape = (self.n_dofs, self.n_dofs)
        if signs is None and (S is None or not np.any(S)):
            sA, sB = self.stiffness, self.mass
        else:
            sig = self.node_signs(S) if signs is None else signs
            s = sig[self.rep_face, self.rep_p] * sig[self.rep_face, self.rep_q]
            sA, sB = self.stiffness * s, self.mass * s
        A = sp.csc_matrix((sA, self.indices, self.indptr), shape=shape)
        B = sp.csc_matrix((sB, self.indices, self.indptr), shape=shape)
        return A, B

    def boundary_dofs(self, loops: np.ndarray | None = None) -> np.ndarray:
        """Global nodes on the boundary (of the given loops only, if ``loops`` is given).

        Loops are numbered as in :func:`descriptors.topology.generators.boundary_loops`.
        """
        n = int(self.F.max()) + 1
        vloop = boundary_loops(self.topo, n)
        vsel = vloop >= 0 if loops is None else np.isin(vloop, loops) & (vloop >= 0)
        out = [np.flatnonzero(vsel)]
        if self.order > 1:
            be = np.flatnonzero(self.topo.boundary & vsel[self.topo.edges[:, 0]])
            if self.order == 2:
                out.append(n + be)
            else:
                out += [n + 2 * be, n + 2 * be + 1]
        return np.sort(np.concatenate(out))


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
        Face areas from ``L`` (:func:`~descriptors.mesh.validate.face_areas_from_lengths`), when
        already computed.

    Returns
    -------
    Discretization
    """
    if order not in ORDERS:
        raise ValueError(f"element order must be one of {ORDERS}, got {order}")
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
        rep_face=rep // (nl * nl),
        rep_p=(rep // nl) % nl,
        rep_q=rep % nl,
    )


def _p1_pattern(F: np.ndarray, L: np.ndarray, area: np.ndarray, topo: EdgeTopology, n: int) -> dict:
    """The P1 CSC pattern, trivial values and representatives, read off the edges.

    The nonzeros of a P1 matrix are the diagonal and both directions of every edge, so the
    pattern needs no sort of the ``9 m`` local entries, and the local matrices need not be
    formed: P1 barycentric gradients make :func:`local_matrices` reduce to its metric terms
    (every other term of the contraction is an exact zero), which are computed here with
    the same operations. Values are summed over faces in increasing face order and the
    representative is the entry of the lowest face, as in the general assembly, to the last
    bit (an edge has at most two faces here).
    """
    ne = len(topo.edges)
    lo, hi = topo.edges[:, 0], topo.edges[:, 1]
    _, Mref = reference_tensors(1)
    l2 = L**2
    # stiffness: l_a²/(4A) on the diagonal; (l_c² − l_a² − l_b²)/(8A) for the edge (a, b)
    # opposite corner c, the same in both directions of the edge
    diag_k = l2 / (4 * area[:, None])
    off_k = (l2 - l2[:, [1, 2, 0]] - l2[:, [2, 0, 1]]) / (8 * area[:, None])
    off_m = np.repeat(area * Mref[0, 1], 3)
    diag_m = np.repeat(area * Mref[0, 0], 3)

    # column j holds rows [lower neighbours], j, [higher neighbours], ascending
    n_low = np.bincount(hi, minlength=n)
    n_up = np.bincount(lo, minlength=n)
    indptr = np.empty(n + 1, dtype=np.int64)
    indptr[0] = 0
    np.cumsum(n_low + 1 + n_up, out=indptr[1:])
    dpos = indptr[:-1] + n_low
    # entry (hi, lo) sits in column lo: edges are sorted by (lo, hi), so rank = e − first of lo
    pos_hl = np.arange(1, ne + 1) + (dpos - (np.cumsum(n_up) - n_up))[lo]
    # entry (lo, hi) sits in column hi, ranked by lo among the edges ending at hi
    by_hi = stable_order(hi)
    pos_lh = np.empty(ne, dtype=np.int64)
    pos_lh[by_hi] = np.arange(ne) + (indptr[:-1] - (np.cumsum(n_low) - n_low))[hi[by_hi]]
    nnz = int(indptr[-1])
    indices = np.empty(nnz, dtype=np.int32)
    indices[dpos] = np.arange(n)
    indices[pos_lh] = lo
    indices[pos_hl] = hi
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

    rep_face = np.empty(nnz, dtype=np.int64)
    rep_p = np.empty(nnz, dtype=np.int64)
    rep_q = np.empty(nnz, dtype=np.int64)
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
        "indptr": indptr.astype(np.int32),
        "indices": indices,
        "stiffness": stiffness,
        "mass": mass,
        "rep_face": rep_face,
        "rep_p": rep_p,
        "rep_q": rep_q,
    }
