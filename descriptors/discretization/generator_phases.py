"""Flat U(1) bundles: the integer data of the oriented generators, and the gauge of phases.

A real line bundle multiplies the local representative of a section by −1 when it crosses the
transition set of an active generator. A flat complex line bundle multiplies it by
``e^{2πi a_i}`` when it crosses generator ``i``'s transition set from the right of the
(oriented) generator to its left, and by ``e^{−2πi a_i}`` the other way; ``a_i = ½`` is the
sign flip, so the real bundles are the points of the torus of phases with every ``a_i`` in
{0, ½}. This needs an orientation of the surface (left and right of a loop).

Gauge. Every face corner carries a unit complex number ``g(f, c) = e^{2πi Σ_i a_i n_i(f, c)}``
with integer exponents ``n_i``: around each vertex on generator ``i``, the corners on one side
of the loop (the side :func:`descriptors.discretization.transition_signs.vertex_signs` gives
the sign −1) have ``n_i = ±1``, the sign being that of the crossing from the other side, and
all other corners ``n_i = 0``. Edge nodes carry ``e^{2πi Σ_i a_i c_i(e)}`` in an edge's second
face, where ``c_i(e) ∈ {−1, 0, 1}`` is the signed crossing of generator ``i`` from the edge's
first face to its second. Bubble nodes carry 1. :class:`HolonomyStructure` holds the integers
``n_i`` and ``c_i``, shared by every choice of phases;
:func:`descriptors.discretization.transport.phase_gauge` turns them into the gauge of given
phases, and the bundle's Hermitian matrices are assembled from it like a real bundle's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from descriptors.discretization.assembly import Discretization
from descriptors.discretization.transition_signs import vertex_signs
from descriptors.discretization.transport import phase_gauge
from descriptors.topology.edges import EdgeTopology, orientation
from descriptors.topology.generators import Generators


class HolonomyError(ValueError):
    """Phases that do not fit the mesh (count, values, orientability), or generators whose
    signed crossings do not close up."""


@dataclass(frozen=True)
class HolonomyStructure:
    """Integer data of the oriented generators, shared by every choice of phases.

    Attributes
    ----------
    orientable : bool
    crossings : (ne, beta) int8 array
        ``c_i(e)``: +1 when moving from edge ``e``'s first face to its second crosses
        generator ``i`` from its right to its left, −1 the other way, 0 if ``e`` is not on
        generator ``i`` (or on the boundary).
    corner_exponents : (m, 3, beta) int8 array
        ``n_i(f, c)``: the vertex corner's phase is ``e^{2πi Σ_i a_i n_i(f, c)}``.
    """

    orientable: bool
    crossings: np.ndarray | None
    corner_exponents: np.ndarray | None

    @property
    def beta(self) -> int:
        return 0 if self.crossings is None else self.crossings.shape[1]


def oriented_faces(F: np.ndarray, topo: EdgeTopology) -> np.ndarray | None:
    """Faces with a consistent winding (``None`` if the surface is not orientable)."""
    ok, flip = orientation(F, topo)
    if not ok:
        return None
    Fo = np.array(F, dtype=np.int64, copy=True)
    Fo[flip] = Fo[flip][:, [0, 2, 1]]
    return Fo


def _edge_index(topo: EdgeTopology, a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """Indices of the edges ``{a, b}`` (every pair must be an edge)."""
    keys = np.minimum(a, b) * n + np.maximum(a, b)
    ekeys = topo.edges[:, 0] * n + topo.edges[:, 1]
    e = np.searchsorted(ekeys, keys)
    e = np.minimum(e, len(ekeys) - 1)
    if np.any(ekeys[e] != keys):
        raise ValueError("a pair of consecutive vertices is not an edge of the mesh")
    return e


def _contains_directed(Fo: np.ndarray, f: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether oriented face ``f`` runs along ``a → b`` (the face lies to the left of it)."""
    rows = Fo[f]
    nxt = rows[:, [1, 2, 0]]
    return np.any((rows == a[:, None]) & (nxt == b[:, None]), axis=1)


def holonomy_structure(
    F: np.ndarray, topo: EdgeTopology, generators: Generators
) -> HolonomyStructure:
    """Oriented crossings and corner exponents of every generator.

    Each generator is oriented along its vertex sequence (``Generator.vertices``); the faces
    are oriented consistently by :func:`descriptors.topology.edges.orientation`.

    Parameters
    ----------
    F : (m, 3) int array
    topo : EdgeTopology
    generators : descriptors.topology.generators.Generators

    Returns
    -------
    HolonomyStructure
        With ``crossings`` and ``corner_exponents`` ``None`` on a non-orientable surface.

    Raises
    ------
    HolonomyError
        If a generator's signed crossings do not close up around a vertex (it passes through
        a vertex more than once), so no phase other than 0 and ½ is consistent.
    """
    Fo = oriented_faces(F, topo)
    if Fo is None:
        return HolonomyStructure(False, None, None)
    F = np.asarray(F, dtype=np.int64)
    m, n = len(F), int(F.max()) + 1
    ne = len(topo.edges)
    beta = generators.beta
    crossings = np.zeros((ne, beta), dtype=np.int8)
    corner_exp = np.zeros((m, 3, beta), dtype=np.int8)
    for i, g in enumerate(generators.generators):
        verts = np.asarray(g.vertices, dtype=np.int64)
        a = verts if g.kind == "loop" else verts[:-1]
        b = np.roll(verts, -1) if g.kind == "loop" else verts[1:]
        e = _edge_index(topo, a, b, n)
        inner = topo.interior[e]
        a, b, e = a[inner], b[inner], e[inner]
        f0, f1 = topo.edge_faces[e, 0], topo.edge_faces[e, 1]
        # moving from f0 to f1 crosses a -> b from right to left iff f1 is on its left
        c = np.where(_contains_directed(Fo, f1, a, b), 1, -1).astype(np.int8)
        crossings[e, i] = c
        S = np.zeros(ne, dtype=bool)
        S[e] = True
        sigma = vertex_signs(F, topo, S, only_near_s=True)
        # the side of each fan with sign -1 is reached from the +1 side across one crossing
        # of the generator: its exponent is that crossing's sign seen from the +1 side
        vs, nvs = [], []
        for v in (a, b):
            s0 = sigma[f0, np.argmax(F[f0] == v[:, None], axis=1)]
            vs.append(v)
            nvs.append(np.where(s0 > 0, c, -c).astype(np.int64))
        v, nv = np.concatenate(vs), np.concatenate(nvs)
        hi = np.full(n, -2, dtype=np.int64)
        lo = np.full(n, 2, dtype=np.int64)
        np.maximum.at(hi, v, nv)
        np.minimum.at(lo, v, nv)
        bad = np.flatnonzero((hi >= -1) & (hi != lo))
        if bad.size:
            raise HolonomyError(
                f"generator {i} passes twice through vertex {int(bad[0])}: its signed "
                "crossings do not close up, so only phases 0 and 1/2 are defined"
            )
        vals = np.where(hi >= -1, hi, 0)
        corner_exp[:, :, i] = np.where(sigma < 0, vals[F], 0)
    return HolonomyStructure(True, crossings, corner_exp)


def node_phases(
    structure: HolonomyStructure, disc: Discretization, phases: np.ndarray
) -> np.ndarray:
    """Unit complex gauge of every local node for the given phases.

    See :func:`descriptors.discretization.transport.phase_gauge`.

    Returns
    -------
    (m, nl) complex array
    """
    return phase_gauge(
        structure.corner_exponents, structure.crossings, disc.topo, disc.order, phases
    )


def hermitian_matrices(
    structure: HolonomyStructure, disc: Discretization, phases: np.ndarray
) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """Hermitian stiffness and mass of the flat U(1) bundle with the given phases."""
    return disc.matrices(gauge=node_phases(structure, disc, phases))


def loop_exponents(
    structure: HolonomyStructure, F: np.ndarray, topo: EdgeTopology, loop: np.ndarray
) -> np.ndarray:
    """Integer exponents of the holonomy along a closed vertex loop, one per generator.

    The holonomy of the bundle with phases ``a`` along the loop (transport of a section's
    representative along its edges, in any face containing each edge) is
    ``e^{2πi a · exponents}``; the exponents are the algebraic intersection numbers of the
    loop with the generators (up to a common sign convention).

    Parameters
    ----------
    loop : (p,) int array
        Vertex sequence of a closed loop (first vertex not repeated).

    Returns
    -------
    (beta,) int64 array
    """
    loop = np.asarray(loop, dtype=np.int64)
    a, b = loop, np.roll(loop, -1)
    n = int(np.asarray(F).max()) + 1
    e = _edge_index(topo, a, b, n)
    f = topo.edge_faces[e, 0]
    Fa = np.asarray(F)[f]
    ca = np.argmax(Fa == a[:, None], axis=1)
    cb = np.argmax(Fa == b[:, None], axis=1)
    N = structure.corner_exponents.astype(np.int64)
    return (N[f, cb] - N[f, ca]).sum(axis=0)


def vertex_defects(structure: HolonomyStructure, F: np.ndarray, topo: EdgeTopology) -> np.ndarray:
    """Sum of the signed crossings around every vertex, per generator (the cocycle test).

    Walking once around an interior vertex in the positive sense, the crossings of each
    generator add up to 0 exactly when the gauge around it closes up (holonomy 1 around
    every vertex). Boundary vertices have open fans and are reported as 0.

    Returns
    -------
    (n, beta) int64 array
    """
    Fo = oriented_faces(F, topo)
    n = int(np.asarray(F).max()) + 1
    e = np.flatnonzero(topo.interior)
    lo, hi = topo.edges[e, 0], topo.edges[e, 1]
    f1 = topo.edge_faces[e, 1]
    # around lo the positive sense crosses e from the right of lo -> hi to its left; around
    # hi, from the left of lo -> hi to its right
    to_left_is_f1 = _contains_directed(Fo, f1, lo, hi)
    c = structure.crossings[e].astype(np.int64)  # f0 -> f1
    s = np.where(to_left_is_f1, 1, -1)[:, None] * c  # right -> left of lo -> hi
    out = np.zeros((n, structure.beta), dtype=np.int64)
    np.add.at(out, lo, s)
    np.add.at(out, hi, -s)
    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[topo.edges[topo.boundary].ravel()] = True
    out[on_boundary] = 0
    return out
