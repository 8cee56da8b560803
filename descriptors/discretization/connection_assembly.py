"""Hermitian stiffness and mass of a line bundle with a connection: a sum over faces.

With curvature the transport factors differ between the faces at a nonzero, and the local
matrices are complex, so a nonzero is no longer a trivial entry times one factor
(:mod:`~descriptors.discretization.transport`): every face's local matrices
(:mod:`~descriptors.discretization.connection_element`), turned into the vertex frames by the
gauge of :func:`~descriptors.discretization.connection.node_gauge`, are summed on the mesh's
pattern (that of the :class:`~descriptors.discretization.assembly.Discretization`, so the
matrices share its symbolic factorization).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from descriptors.discretization.assembly import Discretization
from descriptors.discretization.connection import Connection, node_gauge
from descriptors.discretization.connection_element import connection_local_matrices
from descriptors.mesh.measure import face_areas_from_lengths


def pattern_positions(disc: Discretization) -> np.ndarray:
    """Position in the CSC value array of every local entry ``(f, p, q)`` (row p, column q).

    Returns
    -------
    (m, nl, nl) int64 array
    """
    n = disc.n_dofs
    cols = np.repeat(np.arange(n, dtype=np.int64), np.diff(disc.indptr))
    keys = cols * n + disc.indices  # ascending: columns in order, sorted rows within each
    dofs = disc.dofs
    local = dofs[:, None, :] * n + dofs[:, :, None]
    return np.searchsorted(keys, local)


def connection_matrices(
    disc: Discretization, connection: Connection
) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """Stiffness ``A`` and mass ``B`` of the bundle with this connection.

    Face ``f`` adds ``conj(g_p) g_q K_f(Ω_f)[p, q]`` to the entry of its nodes ``(p, q)``, and
    likewise for the mass, ``g`` being the connection's node gauge: the quadratic form of
    ``A`` is ``Σ_f ∫_f |∇ψ|²`` of the interpolated section, that of ``B`` its ``L²`` norm.

    Parameters
    ----------
    disc : Discretization
        The mesh's finite element space (its order, pattern and numbering are used).
    connection : Connection

    Returns
    -------
    A, B : csc_matrix
        Complex Hermitian; real symmetric for a real connection (±1 transports, no
        curvature).
    """
    g = node_gauge(disc.F, disc.topo, connection, disc.order)
    area = face_areas_from_lengths(disc.L)
    K, M = connection_local_matrices(disc.L, connection.curvature, disc.order, area)
    if np.iscomplexobj(g) or np.iscomplexobj(K):
        factor = np.conj(g)[:, :, None] * g[:, None, :]
    else:
        factor = g[:, :, None] * g[:, None, :]
    pos = pattern_positions(disc).ravel()
    nnz = len(disc.indices)
    shape = (disc.n_dofs, disc.n_dofs)
    out = []
    for local in (K, M):
        X = (factor * local).ravel()
        vals = np.bincount(pos, weights=X.real, minlength=nnz)
        if np.iscomplexobj(X):
            vals = vals + 1j * np.bincount(pos, weights=X.imag, minlength=nnz)
        out.append(sp.csc_matrix((vals, disc.indices, disc.indptr), shape=shape))
    return out[0], out[1]
