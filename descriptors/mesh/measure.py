"""Measurements of triangle meshes: edge lengths, face areas, smallest angles, the edge graph.

Pure functions of plain arrays, no checks: :mod:`descriptors.mesh.validate` uses them to decide
what it refuses, and the FEM takes its face areas from :func:`face_areas_from_lengths`.
Lengths are per face, ``L[f, i]`` the length of the edge opposite corner ``i``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def edge_lengths(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Edge lengths per face, ``L[f, i]`` = length of the edge opposite corner ``i``.

    Returns
    -------
    (m, 3) float64 array
    """
    P = V[F]
    return np.linalg.norm(P[:, [2, 0, 1]] - P[:, [1, 2, 0]], axis=2)


def sorted_rows(L: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Columns of ``np.sort(L, axis=1)`` (smallest, middle, largest), by a sorting network.

    ``L`` is an ``(m, 3)`` array of lengths, or of vertex indices.

    The values are those of the sort, found with a few elementwise minima and maxima instead
    of a sort per row.
    """
    a, b, c = L[:, 0], L[:, 1], L[:, 2]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    small = np.minimum(lo, c)
    rest = np.maximum(lo, c)
    return small, np.minimum(rest, hi), np.maximum(rest, hi)


def smallest_angle(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The angle opposite ``a`` of triangles with sides ``a <= b <= c``."""
    num = np.maximum((a - b + c) * (a + b - c), 0.0)
    return 2.0 * np.arcsin(np.minimum(1.0, np.sqrt(num / (4.0 * b * c))))


def heron(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Areas of triangles with sides ``a >= b >= c`` (Heron's formula in its stable form)."""
    q = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.25 * np.sqrt(np.maximum(q, 0.0))


def min_angles(L: np.ndarray) -> np.ndarray:
    """Smallest angle of each face in radians, from edge lengths ``(m, 3)``.

    The smallest angle is opposite the shortest edge: ``sin(θ/2)`` from the half-angle formula
    is accurate for slivers, where the law of cosines loses all digits.
    """
    return smallest_angle(*sorted_rows(L))


def face_areas_from_lengths(L: np.ndarray) -> np.ndarray:
    """Triangle areas from edge lengths (Heron's formula in its stable, sorted form)."""
    small, mid, large = sorted_rows(L)
    return heron(large, mid, small)


def edge_graph(V: np.ndarray, F: np.ndarray) -> sp.csr_matrix:
    """Symmetric vertex graph of the mesh edges, weighted by edge length (for graph distances).

    Parameters
    ----------
    V : (n, 3) float array
    F : (m, 3) int array

    Returns
    -------
    (n, n) sparse CSR matrix
    """
    E = np.unique(
        np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0
    )
    w = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    n = len(V)
    G = sp.coo_matrix((w, (E[:, 0], E[:, 1])), shape=(n, n))
    return (G + G.T).tocsr()
