"""Check that a triangle mesh is a closed, oriented manifold of a given Euler characteristic."""

from __future__ import annotations

import igl
import numpy as np

__all__ = ["check_closed_manifold"]


def _undirected_edges(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges and how many face sides use each."""
    E = np.sort(np.concatenate([F[:, [1, 2]], F[:, [2, 0]], F[:, [0, 1]]]), axis=1)
    return np.unique(E, axis=0, return_counts=True)


def check_closed_manifold(F: np.ndarray, euler: int | None = None) -> None:
    """Raise ``ValueError`` unless ``F`` is a closed, oriented, edge- and vertex-manifold mesh.

    Parameters
    ----------
    F : numpy.ndarray
        (m, 3) faces; every index below ``F.max() + 1`` must be referenced.
    euler : int, optional
        Required Euler characteristic.
    """
    _, counts = _undirected_edges(F)
    if np.any(counts != 2):
        raise ValueError(f"not closed/edge-manifold: {np.sum(counts != 2)} edges with != 2 faces")
    if not igl.is_edge_manifold(F)[0]:
        raise ValueError("faces are not consistently oriented")
    if not np.all(igl.is_vertex_manifold(F)):
        raise ValueError("mesh has non-manifold vertices")
    if euler is not None:
        chi = igl.euler_characteristic(F)
        if chi != euler:
            raise ValueError(f"Euler characteristic {chi}, expected {euler}")
