"""A connection on a complex line bundle: a transport per edge and a curvature per face.

Representation. Every vertex carries a frame of the bundle (a unit vector of its fibre), so a
section is one complex number per vertex. A :class:`Connection` holds

- ``transport[e]``, a unit complex number: parallel transport along edge ``e`` from the frame
  of its first vertex ``edges[e, 0]`` to the frame of its second (a value ``z`` arrives as
  ``transport[e] · z``; the other way it is multiplied by the conjugate);
- ``curvature[f]``, a real angle ``Ω_f``: transport once around face ``f``, in the order of
  its row ``F[f, 0] → F[f, 1] → F[f, 2] → F[f, 0]``, multiplies a value by ``e^{iΩ_f}``.

The two must agree, the product of the three transports around each face being ``e^{iΩ_f}``
(:func:`face_holonomy_defect`), but ``Ω_f`` itself is a real number, not an angle modulo 2π:
it is the flux through the face, which the finite element of
:mod:`~descriptors.discretization.connection_element` spreads evenly over it. A real line
bundle is a connection with transports ±1 and no curvature, a flat U(1) bundle one with unit
transports and no curvature (:func:`gauge_connection` reads either off its gauge); the
Levi-Civita connection of the tangent bundle and its powers
(:mod:`~descriptors.discretization.tangent_connection`) and the connection of a uniform
magnetic field (:mod:`~descriptors.discretization.magnetic`) have curvature. Tensor products
multiply the transports and add the curvatures (:meth:`Connection.tensor`); a change of the
vertex frames is :meth:`Connection.gauge_transform`.

Gauge. Inside face ``f`` a section is written in the face's own frame, the one transported
radially from the barycentre (the radial gauge of a constant field). The value at local node
``p`` enters face ``f`` multiplied by ``g(f, p)``, the transport from the node's frame into
that face frame (:func:`node_gauge`), the form of :mod:`~descriptors.discretization.transport`.
Along a straight segment from the node ``ν_p`` to a point ``λ`` of the face the radial gauge
turns a value by ``e^{iΩ_f det(c, ν_p, λ)}`` (``c`` the barycentre, barycentric coordinates),
``e^{iΩ_f/3}`` along each edge in the row's order. Edge nodes of P2 and P3 take the frame of
the edge's first vertex transported along the edge, so the interpolant restricted to an edge is
the same from both faces and the element is conforming.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from descriptors.discretization.lagrange_triangle import check_order
from descriptors.topology.edges import EdgeTopology

# Node positions along an edge of the local layout of
# :mod:`~descriptors.discretization.lagrange_triangle`, as the fraction of the way from the
# edge's first corner p = k + 1 to q = k + 2 (P2: the midpoint; P3: nearer p first).
_EDGE_FRACTIONS = {2: (0.5,), 3: (1.0 / 3.0, 2.0 / 3.0)}


class OrientationError(ValueError):
    """A connection with curvature was asked of a non-orientable surface."""


@dataclass(frozen=True)
class Connection:
    """Transport per edge and curvature per face of a complex line bundle.

    Attributes
    ----------
    transport : (ne,) array
        Unit scalars, real (±1) or complex: transport along edge ``e`` from the frame of
        ``edges[e, 0]`` to that of ``edges[e, 1]``.
    curvature : (m,) float array
        ``Ω_f``: the holonomy angle of face ``f`` in the order of its row of ``F``.
    """

    transport: np.ndarray
    curvature: np.ndarray

    @property
    def flat(self) -> bool:
        """No curvature in any face."""
        return not np.any(self.curvature)

    @property
    def real(self) -> bool:
        """A real bundle: flat with real transports (its matrices are real)."""
        return self.flat and not np.iscomplexobj(self.transport)

    def tensor(self, other: Connection) -> Connection:
        """The connection of the tensor product of the two bundles (same mesh)."""
        return Connection(self.transport * other.transport, self.curvature + other.curvature)

    def gauge_transform(self, edges: np.ndarray, angles: np.ndarray) -> Connection:
        """The same connection in the vertex frames turned by ``angles``.

        A value ``z`` in the old frame of vertex ``v`` is ``e^{i angles[v]} z`` in the new one,
        so the transport along ``(u, w)`` becomes ``e^{i(angles[w] − angles[u])}`` times the
        old one. The spectrum does not change.

        Parameters
        ----------
        edges : (ne, 2) int array
            The mesh's edges (:attr:`~descriptors.topology.edges.EdgeTopology.edges`).
        angles : (n,) float array
        """
        a = np.asarray(angles, dtype=np.float64)
        turn = np.exp(1j * (a[edges[:, 1]] - a[edges[:, 0]]))
        return Connection(self.transport * turn, self.curvature)


def trivial_connection(topo: EdgeTopology, m: int) -> Connection:
    """The trivial bundle: transports 1, no curvature."""
    return Connection(np.ones(len(topo.edges)), np.zeros(m))


def face_transports(F: np.ndarray, topo: EdgeTopology, connection: Connection) -> np.ndarray:
    """Transport along the face's sides in the order of its row.

    Returns
    -------
    (m, 3) array
        Column ``p``: from the frame of ``F[f, p]`` to that of ``F[f, p + 1]`` (mod 3).
    """
    # the side from corner p to p + 1 is the edge opposite corner p + 2
    e = topo.face_edges[:, [2, 0, 1]]
    rho = connection.transport[e]
    backwards = np.asarray(F) != topo.edges[e, 0]
    return np.where(backwards, np.conj(rho), rho)


def face_holonomy_defect(F: np.ndarray, topo: EdgeTopology, connection: Connection) -> np.ndarray:
    """How far each face's transports are from closing up with its curvature.

    Returns
    -------
    (m,) float array
        The angle of ``ρ_{20} ρ_{12} ρ_{01} e^{−iΩ_f}`` in (−π, π]: zero for a consistent
        connection.
    """
    rho = face_transports(F, topo, connection)
    return np.angle(rho.prod(axis=1) * np.exp(-1j * connection.curvature))


def corner_gauge(F: np.ndarray, topo: EdgeTopology, connection: Connection) -> np.ndarray:
    """Transport from each vertex frame into the frame of each face containing it.

    In the radial gauge the side from corner ``p`` to ``p + 1`` turns a value by
    ``e^{iΩ_f/3}``, so ``g(f, p + 1) = e^{iΩ_f/3} g(f, p) conj(ρ_{p, p+1})`` from
    ``g(f, 0) = 1``; the third side closes up because the connection is consistent.

    Returns
    -------
    (m, 3) array
        Real ±1 for a real connection, else complex of unit modulus.
    """
    rho = face_transports(F, topo, connection)
    m = len(rho)
    if connection.real:
        g = np.ones((m, 3))
        g[:, 1] = rho[:, 0]
        g[:, 2] = rho[:, 0] * rho[:, 1]
        return g
    step = np.exp(1j * connection.curvature / 3)
    g = np.ones((m, 3), dtype=np.complex128)
    g[:, 1] = step * np.conj(rho[:, 0])
    g[:, 2] = step * g[:, 1] * np.conj(rho[:, 1])
    return g


def node_gauge(F: np.ndarray, topo: EdgeTopology, connection: Connection, order: int) -> np.ndarray:
    """Transport from every local node's frame into its face's frame.

    Vertex nodes: :func:`corner_gauge`. The nodes of an edge take the frame of the edge's first
    vertex (``edges[e, 0]``) transported along the edge; in face ``f`` the point at fraction
    ``t`` from that vertex is reached with ``e^{± iΩ_f t/3}`` (``+`` when the edge runs in the
    row's order from it). Bubble nodes, in one face only, take the face frame (1).

    Parameters
    ----------
    F : (m, 3) int array
    topo : EdgeTopology
    connection : Connection
    order : {1, 2, 3}

    Returns
    -------
    (m, nl) array in the local node order of
    :mod:`~descriptors.discretization.lagrange_triangle`
    """
    check_order(order)
    g = corner_gauge(F, topo, connection)
    if order == 1:
        return g
    F = np.asarray(F)
    cols = []
    for k in range(3):
        p, q = (k + 1) % 3, (k + 2) % 3
        first_is_p = F[:, p] < F[:, q]
        g_first = np.where(first_is_p, g[:, p], g[:, q])
        for t in _EDGE_FRACTIONS[order]:
            if connection.real:
                cols.append(g_first)
                continue
            # fraction from the first vertex, and the sense of the edge in the row's order
            frac = np.where(first_is_p, t, 1.0 - t)
            sense = np.where(first_is_p, 1.0, -1.0)
            cols.append(np.exp(1j * connection.curvature * sense * frac / 3) * g_first)
    parts = [g, np.stack(cols, axis=1)]
    if order == 3:
        parts.append(np.ones((len(g), 1), dtype=g.dtype))
    return np.hstack(parts)


def gauge_connection(F: np.ndarray, topo: EdgeTopology, corner: np.ndarray) -> Connection:
    """The flat connection of a bundle given by its gauge at the vertex corners.

    The gauge of :mod:`~descriptors.discretization.transport` (±1 of a real bundle, the phases
    of a flat U(1) bundle) turns a vertex value into face ``f`` by ``corner[f, c]``; for a
    flat bundle ``corner[f, u] conj(corner[f, w])`` is the same in both faces of an edge
    ``(u, w)``, and it is the transport from ``u`` to ``w``.

    Parameters
    ----------
    F : (m, 3) int array
    topo : EdgeTopology
    corner : (m, 3) array of unit scalars

    Returns
    -------
    Connection
        Real transports for a real gauge; curvature 0.
    """
    F = np.asarray(F)
    f = topo.edge_faces[:, 0]
    rows = F[f]
    cu = np.argmax(rows == topo.edges[:, 0, None], axis=1)
    cw = np.argmax(rows == topo.edges[:, 1, None], axis=1)
    rho = corner[f, cu] * np.conj(corner[f, cw])
    return Connection(rho, np.zeros(len(F)))


def face_zero_counts(
    F: np.ndarray, topo: EdgeTopology, connection: Connection, section: np.ndarray
) -> np.ndarray:
    """Zeros of a section inside each face, counted with their signs, in the row's order.

    Along the side from ``p`` to ``q`` the section turns by
    ``δ_pq = arg(ψ_q / (ρ_pq ψ_p))`` beyond the connection's transport; around the face the
    turns and the curvature add up to ``2π`` times the number of zeros enclosed (the turns of
    an edge cancel between its faces, so on a closed surface the counts add up to the degree).

    Parameters
    ----------
    F : (m, 3) int array
    topo : EdgeTopology
    connection : Connection
    section : (n,) complex array
        Values at the vertices, in the connection's vertex frames.

    Returns
    -------
    (m,) int64 array
        Counted in the order of each face's row (negate for clockwise rows).
    """
    rho = face_transports(F, topo, connection)
    psi = np.asarray(section)[np.asarray(F)]
    turn = np.angle(psi[:, [1, 2, 0]] * np.conj(rho * psi))
    return np.rint((turn.sum(axis=1) + connection.curvature) / (2 * np.pi)).astype(np.int64)
