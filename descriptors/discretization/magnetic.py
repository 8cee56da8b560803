"""A U(1) connection of degree D with constant curvature: the magnetic field of total flux 2πD.

Curvature. Face ``f`` receives the flux ``Ω_f = 2πD area_f / area`` (a uniform field
``2πD / area``, signed by the orientation of :func:`descriptors.topology.edges.orientation`).
On a closed surface the flux of any connection is 2π times an integer, the degree of the
bundle (Chern–Weil), so D is an integer and names the bundle; on a surface with boundary every
flux is possible, every bundle is trivial, and D only measures the flux.

Transports. Edge angles ``θ_e`` (``ρ_e = e^{iθ_e}``) whose sum around each face is its flux
modulo 2π: on a closed surface the fluxes add up to 2πD, and transports close up around the
whole surface, so one face carries ``Ω_f − 2πD`` instead (the same holonomy). The angles are
the smallest solution of ``d θ = Ω − 2πk`` (``θ = dᵀu`` with ``d dᵀ u = Ω − 2πk``, the dual
graph's Laplacian, one face pinned on a closed surface), a gauge in which the
transports vary smoothly except near the face carrying the integer flux, face 0.

Flat part. On a surface of genus g ≥ 1 connections of the same curvature differ by flat
ones (a holonomy per generator): this construction fixes one of them, the one of the smallest
``θ`` for the integer flux at face 0; other holonomies are a flat connection's
(:func:`~descriptors.discretization.connection.gauge_connection`) tensored with it.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from descriptors.discretization.connection import Connection, OrientationError
from descriptors.linalg.factorization import factorize
from descriptors.mesh.measure import face_areas_from_lengths
from descriptors.topology.edges import EdgeTopology, orientation


def coboundary(F: np.ndarray, topo: EdgeTopology) -> sp.csr_matrix:
    """The matrix ``d`` of face ``f`` and edge ``e``: ±1 when the row's side runs along e.

    ``(d θ)_f`` is the sum of the edge angles around face ``f`` in the order of its row,
    ``+θ_e`` where the side runs from ``edges[e, 0]`` to ``edges[e, 1]``.
    """
    F = np.asarray(F)
    m = len(F)
    e = topo.face_edges[:, [2, 0, 1]]  # side p -> p + 1 is opposite corner p + 2
    sign = np.where(F == topo.edges[e, 0], 1.0, -1.0)
    rows = np.repeat(np.arange(m), 3)
    return sp.csr_matrix((sign.ravel(), (rows, e.ravel())), shape=(m, len(topo.edges)))


def magnetic_connection(
    F: np.ndarray,
    L: np.ndarray,
    topo: EdgeTopology,
    degree: int,
    area: np.ndarray | None = None,
) -> Connection:
    """The U(1) connection of degree ``degree`` with constant curvature ``2π degree / area``.

    Parameters
    ----------
    F : (m, 3) int array
    L : (m, 3) array
        Edge lengths.
    topo : EdgeTopology
    degree : int
        ``D``: the total flux is ``2πD``.
    area : (m,) array, optional
        Face areas from ``L``.

    Returns
    -------
    Connection
        Complex transports; the trivial connection for ``D = 0``.

    Raises
    ------
    OrientationError
        ``D ≠ 0`` on a non-orientable surface (the flux has no sign there).
    """
    m = len(F)
    if degree == 0:
        return Connection(np.ones(len(topo.edges), dtype=np.complex128), np.zeros(m))
    ok, flip = orientation(F, topo)
    if not ok:
        raise OrientationError("a bundle of nonzero degree needs an orientable surface")
    if area is None:
        area = face_areas_from_lengths(L)
    sign = np.where(flip, -1.0, 1.0)
    omega = sign * (2 * np.pi * degree) * area / area.sum()
    rhs = omega.copy()
    d = coboundary(F, topo)
    closed = not topo.boundary.any()
    if closed:
        rhs[0] -= sign[0] * 2 * np.pi * degree
    lap = (d @ d.T).tocsc()
    keep = slice(1, None) if closed else slice(None)
    u = np.zeros(m)
    u[keep] = factorize(lap[keep, keep].tocsc()).solve(rhs[keep])
    theta = d.T @ u
    return Connection(np.exp(1j * theta), omega)
