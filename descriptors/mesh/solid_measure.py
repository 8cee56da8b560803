"""Measurements of tetrahedral meshes: edge lengths, the metric of each cell, volumes.

Pure functions of plain arrays, no checks. Lengths are per cell, ``L[c, k]`` the length of the
edge joining the corners ``LOCAL_EDGES[k]`` of :mod:`descriptors.topology.tetrahedra`, so a
cell's geometry is intrinsic: the finite elements and the checks use nothing else, and a mesh
given only by lengths (a flat 3-torus) goes through the same code.
"""

from __future__ import annotations

import numpy as np

from descriptors.topology.tetrahedra import LOCAL_EDGES


def _corner_coordinates(V: np.ndarray, T: np.ndarray) -> list[np.ndarray]:
    """The x, y and z coordinates of every cell's corners, three (m, 4) arrays.

    Gathered one coordinate at a time: the arithmetic on them then runs on contiguous columns
    instead of the strided (m, 4, 3) array of corner points.
    """
    return [np.ascontiguousarray(V[:, i])[T] for i in range(3)]


def cell_edge_lengths(V: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Edge lengths per cell, ``L[c, k]`` of the edge joining corners ``LOCAL_EDGES[k]``.

    Returns
    -------
    (m, 6) float64 array
    """
    a, b = LOCAL_EDGES[:, 0], LOCAL_EDGES[:, 1]
    squared = 0.0
    for x in _corner_coordinates(V, T):
        d = x[:, b] - x[:, a]
        squared = squared + d * d
    return np.sqrt(squared)


def signed_volumes(V: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Signed volumes ``det(v1 − v0, v2 − v0, v3 − v0) / 6``: positive for a right-handed cell."""
    x, y, z = _corner_coordinates(V, T)
    a = [w[:, 1] - w[:, 0] for w in (x, y, z)]
    b = [w[:, 2] - w[:, 0] for w in (x, y, z)]
    c = [w[:, 3] - w[:, 0] for w in (x, y, z)]
    cross = (b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0])
    return (a[0] * cross[0] + a[1] * cross[1] + a[2] * cross[2]) / 6.0


def cell_gram(L: np.ndarray) -> np.ndarray:
    """Gram matrices of the edge vectors from corner 0 of every cell, from its edge lengths.

    ``G[c, i, j] = (v_{i+1} − v0)·(v_{j+1} − v0) = (l_{0,i+1}² + l_{0,j+1}² − l_{i+1,j+1}²) / 2``.

    Returns
    -------
    (m, 3, 3) float64 array
    """
    l2 = np.asarray(L, dtype=np.float64) ** 2
    d = l2[:, :3]  # |v1 − v0|², |v2 − v0|², |v3 − v0|²
    G = np.empty((len(l2), 3, 3))
    G[:, 0, 0], G[:, 1, 1], G[:, 2, 2] = d[:, 0], d[:, 1], d[:, 2]
    for (i, j), k in (((0, 1), 3), ((0, 2), 4), ((1, 2), 5)):
        G[:, i, j] = G[:, j, i] = 0.5 * (d[:, i] + d[:, j] - l2[:, k])
    return G


def volumes_from_lengths(L: np.ndarray) -> np.ndarray:
    """Cell volumes ``sqrt(det G) / 6`` from edge lengths; 0 where the lengths fit no cell."""
    det = np.linalg.det(cell_gram(L))
    return np.sqrt(np.maximum(det, 0.0)) / 6.0


def triangle_areas(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Areas of triangles with sides ``a``, ``b``, ``c`` (Heron's formula in its stable form)."""
    s = np.sort(np.column_stack([a, b, c]), axis=1)
    z, y, x = s[:, 0], s[:, 1], s[:, 2]  # x >= y >= z
    q = (x + (y + z)) * (z - (x - y)) * (z + (x - y)) * (x + (y - z))
    return 0.25 * np.sqrt(np.maximum(q, 0.0))
