"""Zero sets of bundle sections and their Z2 homology classes.

A section of bundle χ is stored in the gauge of its transition set S: in face ``f`` the local
value at local node ``p`` is ``node_signs(S)[f, p] * x[dofs[f, p]]``. The zero set is extracted
face by face from these local values, so the sign flips across S create no false crossings
(the paper §4.1.2).

Extraction
----------
Each face is cut into ``s²`` sub-triangles by the barycentric lattice with ``s`` steps per edge
(``s = 1`` for P1, default ``2 * order`` for P2/P3). The local polynomial is evaluated at the
lattice points and the zero set of its piecewise-linear interpolant is taken on the sub-triangles
(a crossing point on every sub-edge whose endpoint values differ in sign; a sub-triangle then
holds 0 or 2 crossings, so there are no ambiguous "saddle" cases; a saddle of a P2/P3 polynomial
inside a face is resolved by the lattice at the resolution ``s``).

Consistency across faces: a lattice point on a mesh edge belongs to two faces. Its value is
computed once, in the frame of the edge's first face, and copied to the other face with the
relative gauge sign of the two frames (the sign ratio of a common vertex), so both faces agree
exactly on which sub-edges are crossed and where. A crossing point is identified by its global
sub-edge (mesh edge and position along it from the lower vertex id, or face and local sub-edge),
never by coordinates.

Exact zeros: a global degree of freedom equal to 0, or a lattice value equal to 0, is replaced by
``eps = ZERO_EPS * max|x|`` (in the global/edge-canonical frame, so every face sees the same
perturbed sign). This moves the zero set by a negligible amount and makes it a 1-manifold.

Homology class
--------------
A component is pushed to a homotopic primal edge walk: at each crossed mesh edge pick its lower
vertex, and join consecutive picks (both are vertices of the face the curve passes through
between them, so they are equal or an edge of that face). Any choice of endpoint works, with no
side to track: the piece "pick → crossing → curve inside the face → crossing → next pick" lies
in one closed triangle, a disk, so it is homotopic rel endpoints to the edge joining the picks,
and the walk is freely homotopic to the curve. For an open chain (ending on the boundary) the
walk is a relative cycle. :func:`descriptors.topology.classes.homology_class` then gives its
class from
mod-2 intersections with the tree–cotree dual loops.

The zero set of any section of χ with transverse zeros is homologous (relative to the boundary)
to the active generators; on the discrete side this is exact: crossings of the zero set with a
closed edge loop count, mod 2, the bundle's holonomy along it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from descriptors.discretization.assembly import Discretization
from descriptors.discretization.lagrange_triangle import lagrange_basis
from descriptors.topology.classes import format_chi, homology_class
from descriptors.topology.generators import Generators

#: Relative size of the perturbation applied to exact zeros (times max |x|).
ZERO_EPS = 1e-12


@dataclass(frozen=True)
class ZeroComponent:
    """One connected component of a zero set.

    Attributes
    ----------
    closed : bool
        A closed loop (``False``: an open chain whose two ends lie on the boundary).
    length : float
        Sum of the 3-D segment lengths (including the closing segment of a loop).
    points : (k, 3) float64
        Polyline vertices in order (a loop's first point is not repeated).
    edges : (k, 2) int64
        Mesh vertex pair (lower id first) of the mesh edge each point lies on; ``(-1, -1)`` for
        a point strictly inside a face (P2/P3 subdivision only).
    faces : (k,) int64
        A face containing each point.
    mesh_edges : (k,) int64
        Index into ``EdgeTopology.edges`` of the edge of each point, ``-1`` inside a face.
    chain : (ne,) bool
        Homotopic primal Z2 edge cycle (relative cycle for an open chain).
    cls : (beta,) int8
        Homology class bits in the generator basis.
    """

    closed: bool
    length: float
    points: np.ndarray
    edges: np.ndarray
    faces: np.ndarray
    mesh_edges: np.ndarray
    chain: np.ndarray
    cls: np.ndarray

    @property
    def chi(self) -> str:
        """Class as a χ string."""
        return format_chi(self.cls)

    def as_dict(self) -> dict:
        """JSON form (``bundledna cycles`` contract, plus ``class`` and ``faces``)."""
        return {
            "closed": bool(self.closed),
            "length": float(self.length),
            "points": self.points.tolist(),
            "edges": self.edges.tolist(),
            "class": self.chi,
            "faces": self.faces.tolist(),
        }


@dataclass(frozen=True)
class ZeroSet:
    """The zero set of one section.

    Attributes
    ----------
    chi : str
        Bundle of the section (its χ string).
    eigenvalue : float
        Eigenvalue of the section (``nan`` if not an eigenfunction).
    components : tuple of ZeroComponent
        Sorted by decreasing length.
    cls : (beta,) int8
        Class of the union (XOR of the components' classes).
    subdivisions : int
        Lattice steps per mesh edge used for the extraction.
    """

    chi: str
    eigenvalue: float
    components: tuple[ZeroComponent, ...]
    cls: np.ndarray
    subdivisions: int

    @property
    def length(self) -> float:
        """Total length of all components."""
        return float(sum(c.length for c in self.components))

    @property
    def class_chi(self) -> str:
        """Class of the union as a χ string."""
        return format_chi(self.cls)

    def polylines(self) -> list[np.ndarray]:
        """Component polylines as (k, 3) arrays; loops repeat their first point at the end."""
        return [
            np.vstack([c.points, c.points[:1]]) if c.closed else c.points for c in self.components
        ]

    def as_dict(self) -> dict:
        """JSON form of one entry of ``"bundles"`` of ``bundledna cycles``."""
        return {
            "chi": self.chi,
            "eigenvalue": float(self.eigenvalue),
            "length": self.length,
            "class": self.class_chi,
            "subdivisions": self.subdivisions,
            "components": [c.as_dict() for c in self.components],
        }


# ---------------------------------------------------------------------------------------------
# reference lattice


@dataclass(frozen=True)
class _Lattice:
    bary: np.ndarray  # (npts, 3) barycentric coordinates
    ijk: np.ndarray  # (npts, 3) integer lattice coordinates (sum s)
    subedges: np.ndarray  # (nse, 2) local point pairs
    subtris: np.ndarray  # (nst, 3) local sub-edge indices of each sub-triangle
    on_edge: np.ndarray  # (nse,) mesh edge (opposite corner k) a sub-edge lies on, -1 inside
    edge_pos: np.ndarray  # (nse, 3) position along edge k measured from corner (k+1)%3
    interior_index: np.ndarray  # (nse,) rank among interior sub-edges, -1 on the boundary


@cache
def _lattice(s: int) -> _Lattice:
    ijk = np.array(
        [(i, j, s - i - j) for i in range(s, -1, -1) for j in range(s - i, -1, -1)], np.int64
    )
    index = {tuple(p): n for n, p in enumerate(ijk.tolist())}
    # "upward" sub-triangles (i+j+k = s-1) and "downward" ones (i+j+k = s-2): s² in all
    tris = []
    for i in range(s):
        for j in range(s - i):
            k = s - 1 - i - j
            tris.append((index[(i + 1, j, k)], index[(i, j + 1, k)], index[(i, j, k + 1)]))
    for i in range(s - 1):
        for j in range(s - 1 - i):
            k = s - 2 - i - j
            tris.append(
                (index[(i + 1, j + 1, k)], index[(i + 1, j, k + 1)], index[(i, j + 1, k + 1)])
            )
    tris = np.array(tris, np.int64)
    pairs = np.sort(tris[:, [[1, 2], [2, 0], [0, 1]]].reshape(-1, 2), axis=1)
    subedges, inv = np.unique(pairs, axis=0, return_inverse=True)
    subtris = inv.reshape(-1, 3)
    a, b = ijk[subedges[:, 0]], ijk[subedges[:, 1]]
    on_edge = np.full(len(subedges), -1, np.int64)
    for k in range(3):
        on_edge[(a[:, k] == 0) & (b[:, k] == 0)] = k
    # position along edge k from corner p = (k+1)%3: s - max(a_p, b_p) in 0..s-1
    edge_pos = np.zeros((len(subedges), 3), np.int64)
    for k in range(3):
        p = (k + 1) % 3
        edge_pos[:, k] = s - np.maximum(a[:, p], b[:, p])
    interior = on_edge < 0
    interior_index = np.full(len(subedges), -1, np.int64)
    interior_index[interior] = np.arange(int(interior.sum()))
    return _Lattice(ijk / s, ijk, subedges, subtris, on_edge, edge_pos, interior_index)


@cache
def _basis_at(order: int, s: int) -> np.ndarray:
    """(npts, nl) values of the local Lagrange basis at the lattice points."""
    lat = _lattice(s)
    basis = lagrange_basis(order)
    Phi = np.zeros((len(lat.bary), len(basis)))
    for q, phi in enumerate(basis):
        for e, c in phi.items():
            Phi[:, q] += c * np.prod(lat.bary ** np.array(e), axis=1)
    # snap to exact 0/1 where the basis is exactly so (vertex nodes, points off a node's support)
    Phi[np.abs(Phi) < 1e-13] = 0.0
    Phi[np.abs(Phi - 1) < 1e-13] = 1.0
    return Phi


# ---------------------------------------------------------------------------------------------
# extraction


def _local_values(
    disc: Discretization, x: np.ndarray, S: np.ndarray, s: int
) -> tuple[np.ndarray, np.ndarray]:
    """Local section values at the lattice points of every face, consistent across edges.

    Returns
    -------
    G : (m, npts) values in each face's frame (no exact zeros)
    vsig : (m, 3) vertex gauge signs
    """
    F, topo = disc.F, disc.topo
    m = len(F)
    sig = disc.node_signs(S)
    scale = float(np.max(np.abs(x))) if x.size else 0.0
    if scale == 0.0:
        raise ValueError("the section is identically zero: no zero set to extract")
    eps = ZERO_EPS * scale
    x = np.where(x == 0.0, eps, x)
    g = sig * x[disc.dofs]
    Phi = _basis_at(disc.order, s)
    G = g @ Phi.T
    G[G == 0.0] = eps
    lat = _lattice(s)
    # vertex lattice points: exact gauge values of the vertex nodes
    for c in range(3):
        pt = int(np.flatnonzero(lat.ijk[:, c] == s)[0])
        G[:, pt] = g[:, c]
    if s > 1:
        # edge lattice points: copy the first face's value with the relative frame sign (the
        # sign ratio of the edge's lower vertex in both faces; all nodes of an edge flip together)
        vsig = sig[:, :3]
        tab = _edge_point_table(s)
        for k in range(3):
            p, q = (k + 1) % 3, (k + 2) % 3
            e = topo.face_edges[:, k]
            fo = np.flatnonzero(topo.edge_faces[e, 0] != np.arange(m))
            if not fo.size:
                continue
            eo = e[fo]
            f0, k0 = topo.edge_faces[eo, 0], topo.edge_corners[eo, 0]
            lo = topo.edges[eo, 0]
            lo_is_p = F[fo, p] == lo
            c_rep = np.argmax(F[f0] == lo[:, None], axis=1)
            rel = vsig[fo, np.where(lo_is_p, p, q)] * vsig[f0, c_rep]
            lo_is_p0 = F[f0, (k0 + 1) % 3] == lo
            for t in range(1, s):  # t steps from the lower vertex
                self_pt = tab[k, np.where(lo_is_p, s - t, t)]
                rep_pt = tab[k0, np.where(lo_is_p0, s - t, t)]
                G[fo, self_pt] = rel * G[f0, rep_pt]
    return G, sig[:, :3]


@cache
def _edge_point_table(s: int) -> np.ndarray:
    """table[k, a] = local index of the lattice point on edge k with corner (k+1)%3 weight a."""
    lat = _lattice(s)
    index = {tuple(p): n for n, p in enumerate(lat.ijk.tolist())}
    tab = np.zeros((3, s + 1), np.int64)
    for k in range(3):
        p, q = (k + 1) % 3, (k + 2) % 3
        for a in range(s + 1):
            c = [0, 0, 0]
            c[p], c[q] = a, s - a
            tab[k, a] = index[tuple(c)]
    return tab


def zero_set(
    V: np.ndarray,
    disc: Discretization,
    x: np.ndarray,
    S: np.ndarray | None,
    generators: Generators,
    *,
    chi: str | None = None,
    eigenvalue: float = float("nan"),
    subdivisions: int | None = None,
) -> ZeroSet:
    """Zero set of a section of the bundle with transition set ``S``.

    Parameters
    ----------
    V : (n, 3) float array
        Vertex positions (for the 3-D points and lengths).
    disc : Discretization
        FE space of the section (``disc.F``, ``disc.topo``, ``disc.dofs``).
    x : (n_dofs,) float array
        Global coefficients in the gauge of ``S``.
    S : (ne,) bool array or None
        Transition set (``None``: trivial bundle).
    generators : Generators
        Basis for the homology classes.
    chi : str, optional
        Label stored in the result (default: the class of the union).
    eigenvalue : float, optional
        Stored in the result.
    subdivisions : int, optional
        Lattice steps per mesh edge (default 1 for P1, ``2 * order`` otherwise).

    Returns
    -------
    ZeroSet
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    if x.shape != (disc.n_dofs,):
        raise ValueError(f"section has {x.size} coefficients, the FE space has {disc.n_dofs}")
    s = (1 if disc.order == 1 else 2 * disc.order) if subdivisions is None else int(subdivisions)
    if s < 1:
        raise ValueError(f"subdivisions must be positive, got {s}")
    F, topo = disc.F, disc.topo
    m, ne = len(F), len(topo.edges)
    if S is None:
        S = np.zeros(ne, dtype=bool)
    lat = _lattice(s)
    G, _ = _local_values(disc, x, S, s)

    # global id of every sub-edge: mesh-edge sub-edges e*s + pos (pos from the lower vertex),
    # face-interior ones after them
    nse = len(lat.subedges)
    n_int = int((lat.on_edge < 0).sum())
    gid = np.empty((m, nse), np.int64)
    inside = lat.on_edge < 0
    gid[:, inside] = ne * s + np.arange(m)[:, None] * n_int + lat.interior_index[inside][None]
    for k in range(3):
        cols = np.flatnonzero(lat.on_edge == k)
        if not cols.size:
            continue
        p, q = (k + 1) % 3, (k + 2) % 3
        e = topo.face_edges[:, k]
        pos_from_p = lat.edge_pos[cols, k][None, :]
        lower_is_p = (F[:, p] < F[:, q])[:, None]
        pos = np.where(lower_is_p, pos_from_p, s - 1 - pos_from_p)
        gid[:, cols] = e[:, None] * s + pos

    ga, gb = G[:, lat.subedges[:, 0]], G[:, lat.subedges[:, 1]]
    cross = (ga > 0) != (gb > 0)  # (m, nse)
    tri_cross = cross[:, lat.subtris]  # (m, nst, 3)
    ncross = tri_cross.sum(axis=2)
    if np.any(ncross == 1) or np.any(ncross == 3):
        raise RuntimeError("inconsistent sub-triangle crossings (internal error)")
    fi, ti = np.nonzero(ncross == 2)
    se_local = lat.subtris[ti]  # (ns, 3)
    tc = tri_cross[fi, ti]  # (ns, 3) exactly two True
    order_ = np.argsort(~tc, axis=1, kind="stable")[:, :2]
    seg_local = np.take_along_axis(se_local, order_, axis=1)  # (ns, 2) local sub-edges
    seg_gid = gid[fi[:, None], seg_local]  # (ns, 2)
    if seg_gid.size == 0:
        return ZeroSet(
            chi or format_chi(np.zeros(generators.beta)),
            eigenvalue,
            (),
            np.zeros(generators.beta, np.int8),
            s,
        )

    # crossing points: one per crossed global sub-edge (first occurrence gives the coordinates)
    uniq, first, node_of = np.unique(seg_gid.ravel(), return_index=True, return_inverse=True)
    node_of = node_of.reshape(-1, 2)
    occ_face = np.repeat(fi, 2)[first]
    occ_se = seg_local.ravel()[first]
    ua, ub = lat.subedges[occ_se, 0], lat.subedges[occ_se, 1]
    va, vb = G[occ_face, ua], G[occ_face, ub]
    t = va / (va - vb)
    Vf = V[F[occ_face]]  # (np, 3, 3)
    Pa = np.einsum("nc,ncd->nd", lat.bary[ua], Vf)
    Pb = np.einsum("nc,ncd->nd", lat.bary[ub], Vf)
    P = Pa + t[:, None] * (Pb - Pa)
    npts = len(uniq)
    mesh_edge = np.where(uniq < ne * s, uniq // s, -1)
    point_face = occ_face

    # group segments into components, then order each (linear walk)
    A = sp.coo_matrix((np.ones(len(node_of)), (node_of[:, 0], node_of[:, 1])), shape=(npts, npts))
    ncomp, label = connected_components(A, directed=False)
    nb = np.full((npts, 2), -1, np.int64)
    deg = np.zeros(npts, np.int64)
    for a, b in node_of.tolist():
        nb[a, deg[a]] = b
        deg[a] += 1
        nb[b, deg[b]] = a
        deg[b] += 1
    if np.any(deg > 2):
        raise RuntimeError("zero-set point of degree > 2 (non-manifold mesh edge?)")
    start = np.full(ncomp, -1, np.int64)
    ends = np.flatnonzero(deg == 1)
    start[label[ends]] = ends  # an open chain starts at one of its ends
    nostart = start < 0
    if nostart.any():
        firsts = np.full(ncomp, npts, np.int64)
        np.minimum.at(firsts, label, np.arange(npts))
        start[nostart] = firsts[nostart]

    n_v = int(F.max()) + 1
    ekeys = topo.edges[:, 0] * n_v + topo.edges[:, 1]
    comps = []
    for c in range(ncomp):
        seq = _walk(int(start[c]), nb)
        closed = bool(deg[seq[0]] == 2)
        pts = P[seq]
        d = np.diff(np.vstack([pts, pts[:1]]) if closed else pts, axis=0)
        length = float(np.linalg.norm(d, axis=1).sum())
        me = mesh_edge[seq]
        ev = np.where(me[:, None] >= 0, topo.edges[np.maximum(me, 0)], -1)
        chain = _edge_walk_chain(me[me >= 0], topo, ekeys, n_v, closed)
        cls = homology_class(generators, chain)
        comps.append(ZeroComponent(closed, length, pts, ev, point_face[seq], me, chain, cls))
    comps.sort(key=lambda z: -z.length)
    total = (np.sum([z.cls for z in comps], axis=0) % 2).astype(np.int8)
    return ZeroSet(
        chi if chi is not None else format_chi(total), eigenvalue, tuple(comps), total, s
    )


def _walk(start: int, nb: np.ndarray) -> np.ndarray:
    """Points of one component in order, from ``start`` (an end for an open chain)."""
    seq = [start]
    prev, cur = -1, start
    while True:
        a, b = nb[cur]
        nxt = a if a != prev else b
        if nxt < 0 or nxt == start:
            break
        seq.append(int(nxt))
        prev, cur = cur, int(nxt)
    return np.array(seq, np.int64)


def _edge_walk_chain(
    mesh_edges: np.ndarray, topo, ekeys: np.ndarray, n_v: int, closed: bool
) -> np.ndarray:
    """Primal Z2 chain of the edge walk through the lower vertices of the crossed edges."""
    ne = len(topo.edges)
    chain = np.zeros(ne, np.int64)
    if len(mesh_edges) < 2:
        return chain.astype(bool)
    picks = topo.edges[mesh_edges, 0]
    a = picks
    b = np.roll(picks, -1) if closed else picks[1:]
    a = a if closed else a[:-1]
    step = a != b
    a, b = a[step], b[step]
    keys = np.minimum(a, b) * n_v + np.maximum(a, b)
    idx = np.searchsorted(ekeys, keys)
    if np.any(idx >= ne) or np.any(ekeys[np.minimum(idx, ne - 1)] != keys):
        raise RuntimeError("consecutive zero-set picks are not joined by an edge (internal)")
    np.add.at(chain, idx, 1)
    return (chain % 2).astype(bool)


# ---------------------------------------------------------------------------------------------
# eigenfunctions of solved bundles


def bundle_zero_set(problem, bundle, index: int = 0, subdivisions: int | None = None) -> ZeroSet:
    """Zero set of eigenfunction ``index`` of a solved bundle.

    Parameters
    ----------
    problem : descriptors.bundles.problem.BundleProblem
    bundle : descriptors.bundles.solve.BundleSpectrum
    index : int
        Which eigenfunction (0 = first).
    subdivisions : int, optional
        See :func:`zero_set`.
    """
    return zero_set(
        problem.V,
        problem.discretization,
        bundle.eigenvectors[:, index],
        bundle.transition,
        problem.generators,
        chi=bundle.chi,
        eigenvalue=float(bundle.eigenvalues[index]),
        subdivisions=subdivisions,
    )
