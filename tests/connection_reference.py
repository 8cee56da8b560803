"""References for the connection tests: geometry-central's connection Laplacian (potpourri3d), a
Möbius band, the error measure, and the closed-form spectra under the names the tests use."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from descriptors.linalg.eigen import eigensolve
from descriptors.surfaces.connection_references import landau_levels  # noqa: F401
from descriptors.surfaces.connection_references import (
    sphere_bundle_eigenvalues as sphere_eigenvalues,  # noqa: F401
)


def rel_err(lam: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(lam - ref) / np.maximum(np.abs(ref), 1.0)))


def moebius_band(n: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A Möbius band in space: three rows of vertices, the ends glued with a half twist."""
    u = 2 * np.pi * np.arange(n) / n
    v = np.array([-0.3, 0.0, 0.3])
    U, W = np.meshgrid(u, v, indexing="ij")
    X = np.stack(
        [
            (1 + W * np.cos(U / 2)) * np.cos(U),
            (1 + W * np.cos(U / 2)) * np.sin(U),
            W * np.sin(U / 2),
        ],
        axis=-1,
    ).reshape(-1, 3)
    i = np.arange(n)[:, None]
    j = np.arange(2)[None, :]
    nxt = (i + 1) % n
    twist = i == n - 1

    def vid(ii, jj, at_end):
        return np.where(at_end, ii * 3 + (2 - jj), ii * 3 + jj)

    a, b = i * 3 + j, i * 3 + j + 1
    c, d = vid(nxt, j + 1, twist), vid(nxt, j, twist)
    F = np.concatenate([np.stack([a, d, c], -1), np.stack([a, c, b], -1)]).reshape(-1, 3)
    return X, F


def geometry_central_laplacian(V: np.ndarray, F: np.ndarray, N: int):
    """geometry-central's connection Laplacian of ``TM^{⊗N}`` and its lumped mass.

    Its off-diagonal entries are ``−w_ij r_ij`` with a weight ``w_ij`` (of the sign of the
    cotan weight; its own magnitude, ``|entry|``) and the unit transport ``r_ij``; the power N
    raises ``r_ij`` to the N-th power. Zero entries carry no transport.
    """
    pp3d = pytest.importorskip("potpourri3d")
    Lc = sp.coo_matrix(pp3d.MeshVectorHeatSolver(V, F).get_connection_laplacian())
    cot = np.asarray(sp.csr_matrix(pp3d.cotan_laplacian(V, F))[Lc.row, Lc.col]).ravel()
    off = (Lc.row != Lc.col) & (np.abs(Lc.data) > 0)
    w = np.where(cot[off] <= 0, 1.0, -1.0) * np.abs(Lc.data[off])
    vals = Lc.data.copy()
    vals[off] = -w * (-Lc.data[off] / w) ** N
    A = sp.csc_matrix((vals, (Lc.row, Lc.col)), shape=Lc.shape)
    M = sp.diags(pp3d.vertex_areas(V, F)).astype(np.complex128).tocsc()
    return A, M


def geometry_central_spectrum(V: np.ndarray, F: np.ndarray, N: int, k: int) -> np.ndarray:
    """Eigenvalues of :func:`geometry_central_laplacian`."""
    return eigensolve(*geometry_central_laplacian(V, F, N), k, -1e-2).eigenvalues
