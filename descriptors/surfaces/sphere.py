"""The unit sphere as a mesh: the icosphere, and the Fibonacci-lattice sphere of any size."""

from __future__ import annotations

import igl
import numpy as np
import scipy.spatial

__all__ = ["sphere", "fibonacci_sphere"]


def sphere(
    n_subdiv: int | None = None, target_vertices: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: a midpoint-subdivided icosahedron projected onto the sphere.

    Parameters
    ----------
    n_subdiv : int, optional
        Subdivision levels (``10·4^n + 2`` vertices). Default 3.
    target_vertices : int, optional
        Instead of ``n_subdiv``: the smallest level with at least this many vertices.

    Returns
    -------
    V : numpy.ndarray
        (n, 3) float64 positions on the unit sphere.
    F : numpy.ndarray
        (m, 3) int64 outward-oriented faces.
    """
    if n_subdiv is not None and target_vertices is not None:
        raise ValueError("give n_subdiv or target_vertices, not both")
    if target_vertices is not None:
        n_subdiv = max(0, int(np.ceil(np.log((max(target_vertices, 12) - 2) / 10) / np.log(4))))
    n_subdiv = 3 if n_subdiv is None else int(n_subdiv)
    phi = (1 + np.sqrt(5)) / 2
    pm = np.array([[s, t] for s in (-1, 1) for t in (-1, 1)], dtype=float)
    V = np.concatenate(
        [
            np.column_stack([np.zeros(4), pm[:, 0], phi * pm[:, 1]]),
            np.column_stack([pm[:, 0], phi * pm[:, 1], np.zeros(4)]),
            np.column_stack([phi * pm[:, 1], np.zeros(4), pm[:, 0]]),
        ]
    )
    F = scipy.spatial.ConvexHull(V).simplices.astype(np.int64)
    F = _orient_outward_convex(V, F)
    for _ in range(n_subdiv):
        V, F = igl.upsample(V, F)
        V = V / np.linalg.norm(V, axis=1, keepdims=True)
    V = V / np.linalg.norm(V, axis=1, keepdims=True)
    return np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int64)


def fibonacci_sphere(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit sphere through ``n`` Fibonacci-lattice points (their convex hull), any vertex count.

    :func:`sphere` only has ``10·4^j + 2`` vertices (40962, 163842), which does not hit 100k or
    200k.

    Parameters
    ----------
    n : int
        Number of vertices (at least 4).

    Returns
    -------
    V : numpy.ndarray
        (n, 3) float64 positions on the unit sphere.
    F : numpy.ndarray
        (2n − 4, 3) int64 outward-oriented faces.
    """
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z**2)
    phi = np.pi * (1.0 + np.sqrt(5.0)) * i
    V = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    F = scipy.spatial.ConvexHull(V).simplices.astype(np.int64)
    P = V[F]
    flip = np.einsum("ij,ij->i", np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), P[:, 0]) < 0
    F[flip] = F[flip][:, ::-1]
    return V, F


def _orient_outward_convex(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Flip faces of a convex polyhedron around its centroid whose normal points inward."""
    P = V[F] - V.mean(axis=0)
    n = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    inward = np.einsum("ij,ij->i", n, P.mean(axis=1)) < 0
    F = F.copy()
    F[inward] = F[inward][:, ::-1]
    return F
