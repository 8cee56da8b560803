"""A line bundle on the finite element space: one unit scalar per face and local node.

Representation. A bundle is given by its local gauge ``g``, an ``(m, nl)`` array holding one
unit scalar per face ``f`` and local node ``p``: ±1 for a real bundle, ``e^{iθ}`` for a U(1)
bundle. The global basis function of a node is ``g(f, p) φ_p`` in every face ``f`` that
contains it, so face ``f`` adds ``conj(g_p) g_q K_f[p, q]`` to the global entry of nodes
``(p, q)``, and likewise for the mass. Across an edge from face ``f`` to face ``f'``, the ratio
``g(f', p) / g(f, p)`` at the edge's nodes is the bundle's transport across that edge.

One factor per nonzero. For the flat bundles built here the transport across an edge is the
same for all of its nodes, so ``conj(g_p) g_q`` is the same in every face that contains both
nodes (two faces share at most one edge, across which both factors change by the same unit).
A bundle's matrix is then the trivial one with the unit factor of :func:`gauge_factors` on
each nonzero, read in one representative face: a
:class:`~descriptors.discretization.assembly.Discretization` assembles the trivial matrices
once and rescales them for every bundle.

Constructors. Both build the same form: a unit value at every vertex corner (the corners of one
vertex agree except across the edges where the bundle jumps) and a transport per edge, carried
by the edge's nodes in its second face (1 in its first), laid out on the element's local nodes
by :func:`~descriptors.discretization.lagrange_triangle.node_gauge`.

- :func:`transition_gauge`: a real bundle from its transition set S, with the corner signs of
  :mod:`descriptors.discretization.transition_signs` and the transport −1 across S;
- :func:`phase_gauge`: a flat U(1) bundle from one phase ``a_i`` per generator,
  ``e^{2πi Σ_i a_i n_i(f, c)}`` at the corners and ``e^{2πi Σ_i a_i c_i(e)}`` across edge
  ``e``, with the integers ``n_i``, ``c_i`` of :mod:`descriptors.discretization.generator_phases`.

Connections with curvature. The Levi-Civita connection of the tangent bundle and its powers, or
a U(1) connection with a magnetic field, is a transport per edge (a unit ``ρ_e``: the rotation
between the frames of the edge's two faces, to the N-th power; or the field's phase) and a
curvature per face (the angle ``Ω_f`` by which transport around the face fails to close: its
share of the angle defect, or the flux through it): a
:class:`~descriptors.discretization.connection.Connection`. It keeps this form: per face and
local node the transport from the node's frame into the face's frame, ``g(f, p)``
(:func:`~descriptors.discretization.connection.node_gauge`), plus ``Ω_f``, and the local
matrices of the connection inside the face, ``conj(g_p) g_q K_f(Ω_f)[p, q]`` with
``K_f(0) = K_f`` (curvature spread evenly over the face, as in Knöppel, Crane, Pinkall,
Schröder, *Globally optimal direction fields*, 2013:
:mod:`~descriptors.discretization.connection_element`). Then the factors differ between the two
faces at an edge and ``K_f(Ω_f)`` is complex, so the entries are no longer trivial entries times
one factor: such a bundle is assembled by summing its faces' local matrices on the same pattern
(:mod:`~descriptors.discretization.connection_assembly`).

Tetrahedra. A tetrahedral element (a module beside
:mod:`~descriptors.discretization.lagrange_triangle` with its own node layout) keeps the
representation: one unit scalar per cell and local node, a real bundle's transition set being
a set of triangles (those a generator's dual loop crosses). One factor per nonzero still holds
for flat bundles: the cells that contain two nodes are joined through triangles containing
both, across which both factors change together.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from descriptors.discretization.lagrange_triangle import n_local_nodes, node_gauge
from descriptors.discretization.transition_signs import edge_signs, vertex_signs
from descriptors.topology.edges import EdgeTopology


def transition_gauge(
    F: np.ndarray, topo: EdgeTopology, order: int, S: np.ndarray | None
) -> np.ndarray:
    """Gauge of the real bundle with transition set ``S`` (``None``: the trivial bundle).

    Parameters
    ----------
    F : (m, 3) int array
    topo : EdgeTopology
    order : {1, 2, 3}
    S : (ne,) bool array or None

    Returns
    -------
    (m, nl) float64 array of ±1
    """
    m = len(F)
    if S is None or not np.any(S):
        return np.ones((m, n_local_nodes(order)))
    corner = vertex_signs(F, topo, S)
    edge = None if order == 1 else edge_signs(topo, S, m)
    return node_gauge(corner, edge, order)


def phase_gauge(
    corner_exponents: np.ndarray,
    crossings: np.ndarray,
    topo: EdgeTopology,
    order: int,
    phases: np.ndarray,
) -> np.ndarray:
    """Gauge of the flat U(1) bundle with one phase per generator.

    Parameters
    ----------
    corner_exponents : (m, 3, beta) int array
        ``n_i(f, c)``: the corner's value is ``e^{2πi Σ_i a_i n_i(f, c)}``.
    crossings : (ne, beta) int array
        ``c_i(e)``: the signed crossing of generator ``i`` from edge ``e``'s first face to its
        second; the edge's nodes carry ``e^{2πi Σ_i a_i c_i(e)}`` in its second face.
    topo : EdgeTopology
    order : {1, 2, 3}
    phases : (beta,) array
        ``a_i``, fractions of a turn.

    Returns
    -------
    (m, nl) complex128 array of unit modulus
    """
    a = np.asarray(phases, dtype=np.float64)
    corner = np.exp(2j * np.pi * (corner_exponents.astype(np.float64) @ a))
    if order == 1:
        return corner
    theta = crossings.astype(np.float64) @ a  # per edge, first face -> second
    edge = np.ones((len(corner), 3), dtype=np.complex128)
    e = np.flatnonzero(topo.interior & (theta != 0))
    edge[topo.edge_faces[e, 1], topo.edge_corners[e, 1]] = np.exp(2j * np.pi * theta[e])
    return node_gauge(corner, edge, order)


def representative_dtype(count: int) -> type:
    """The integer type of representative face (or cell) indices below ``count``.

    Every nonzero of a matrix keeps one (nnz,) array of them and two of its local nodes
    (int8: at most ten nodes per element); int32 where it can hold the indices halves the
    first and saves a few per cent of a large mesh's peak memory.
    """
    return np.int32 if count < np.iinfo(np.int32).max else np.int64


def gauge_factors(
    gauge: np.ndarray, rep_face: np.ndarray, rep_p: np.ndarray, rep_q: np.ndarray
) -> np.ndarray:
    """``conj(g_p) g_q`` of every nonzero, read at its representative face and local nodes.

    Parameters
    ----------
    gauge : (m, nl) array
        Real ±1 or complex unit scalars.
    rep_face, rep_p, rep_q : (nnz,) int arrays
        One face containing each nonzero's two nodes (:func:`representative_dtype`), and
        their local indices in it (int8).

    Returns
    -------
    (nnz,) array, of the dtype of ``gauge``
    """
    # one expression, conj(g_p) on the left: a complex product (fused multiply-adds) depends
    # on the operand order in its last bit, and numpy may reuse a temporary operand in place
    if np.iscomplexobj(gauge):
        return np.conj(gauge[rep_face, rep_p]) * gauge[rep_face, rep_q]
    return gauge[rep_face, rep_p] * gauge[rep_face, rep_q]


def gauged_matrices(
    disc, rep_cell: np.ndarray, gauge: np.ndarray | None
) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """Stiffness A and mass B of the bundle of ``gauge`` on a discretization's pattern.

    Parameters
    ----------
    disc : Discretization or SolidDiscretization
        Its ``n_dofs``, ``indptr``, ``indices``, trivial ``stiffness`` and ``mass`` and local
        representatives ``rep_p``, ``rep_q``.
    rep_cell : (nnz,) int array
        The representative face or cell of every nonzero.
    gauge : (m, nl) array or None
        The bundle's unit scalar per face (or cell) and local node; None: the trivial bundle.

    Returns
    -------
    A, B : csc_matrix
        Real symmetric for a real gauge, complex Hermitian for a complex one.
    """
    sA, sB = disc.stiffness, disc.mass
    if gauge is not None:
        w = gauge_factors(gauge, rep_cell, disc.rep_p, disc.rep_q)
        sA, sB = sA * w, sB * w
    shape = (disc.n_dofs, disc.n_dofs)
    A = sp.csc_matrix((sA, disc.indices, disc.indptr), shape=shape)
    B = sp.csc_matrix((sB, disc.indices, disc.indptr), shape=shape)
    return A, B
