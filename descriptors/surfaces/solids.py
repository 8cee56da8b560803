"""Solids with known spectra for tests: the flat 3-torus and the solid torus of revolution.

The flat 3-torus is a periodic box given by identifications and intrinsic lengths (an abstract
triangulation: ``V`` holds the box coordinates for display only), with every bundle's spectrum
in closed form (:func:`three_torus_eigenvalues`). The solid torus is embedded, and
:func:`solid_torus` also builds its double cover along the core loop as a mesh of its own
whose cells are those of the solid torus traversed twice: its trivial spectrum is the union of
the solid torus's two bundles' spectra, without any bundle machinery.

Both tile a structured grid with tetrahedra: a box cell by the six cells along its main
diagonal (the Freudenthal triangulation, the same in every box cell, so that neighbours match),
a triangular prism by three cells whose diagonals on the side quads run from the lower vertex
index at the bottom to the higher one at the top (again the same from either side of a quad).
"""

from __future__ import annotations

from itertools import permutations

import numpy as np
from scipy.spatial import Delaunay

from descriptors.topology.tetrahedra import LOCAL_EDGES

__all__ = ["flat_three_torus", "three_torus_eigenvalues", "solid_torus"]


def _freudenthal() -> tuple[np.ndarray, np.ndarray]:
    """Corner offsets (6, 4, 3) of the six right-handed cells of the unit cube."""
    cells, signs = [], []
    for perm in permutations(range(3)):
        corners = [np.zeros(3, dtype=np.int64)]
        for axis in perm:
            corners.append(corners[-1] + np.eye(3, dtype=np.int64)[axis])
        cells.append(corners)
        inversions = sum(perm[i] > perm[j] for i in range(3) for j in range(i + 1, 3))
        signs.append(-1 if inversions % 2 else 1)
    cells = np.array(cells)
    odd = np.array(signs) < 0
    cells[odd] = cells[odd][:, [0, 1, 3, 2]]  # reversed: right-handed like the others
    return cells, odd


def flat_three_torus(
    lengths: tuple[float, float, float], cells: tuple[int, int, int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The flat 3-torus ``[0, L1] × [0, L2] × [0, L3]`` with opposite faces glued.

    Vertex ``(i, j, k)`` (``i < n1`` …) has index ``(i n2 + j) n3 + k``.

    Parameters
    ----------
    lengths : (L1, L2, L3)
        Side lengths, the lengths of the three closed geodesics along the axes.
    cells : (n1, n2, n3)
        Box cells along each axis (at least 3, so that the gluing gives a simplicial complex).

    Returns
    -------
    V : (n1 n2 n3, 3) array
        Box coordinates of the vertices, for display only.
    T : (6 n1 n2 n3, 4) int64 array
    L : (6 n1 n2 n3, 6) array
        Intrinsic edge lengths, ``L[c, k]`` of the edge joining corners ``LOCAL_EDGES[k]``.
    """
    n = np.array(cells, dtype=np.int64)
    if (n < 3).any():
        raise ValueError(f"need at least 3 cells along every axis, got {tuple(cells)}")
    h = np.asarray(lengths, dtype=np.float64) / n
    offsets, _ = _freudenthal()
    base = np.stack(np.meshgrid(*[np.arange(k) for k in n], indexing="ij"), -1).reshape(-1, 3)
    P = base[:, None, None, :] + offsets[None]  # (boxes, 6, 4, 3) unwrapped grid nodes
    P = P.reshape(-1, 4, 3)
    W = P % n
    T = (W[..., 0] * n[1] + W[..., 1]) * n[2] + W[..., 2]
    D = (P[:, LOCAL_EDGES[:, 1]] - P[:, LOCAL_EDGES[:, 0]]) * h
    V = base * h
    return V.astype(np.float64), T.astype(np.int64), np.linalg.norm(D, axis=2)


def three_torus_eigenvalues(
    lengths: tuple[float, float, float], chi: tuple[int, int, int], k: int
) -> np.ndarray:
    """First ``k`` eigenvalues of the bundle with holonomy ``(-1)^chi[i]`` along axis ``i``.

    ``λ = 4π² Σ_i ((m_i + χ_i / 2) / L_i)²`` over ``m ∈ Z³``, with multiplicity.
    """
    L = np.asarray(lengths, dtype=np.float64)
    c = np.asarray(chi, dtype=np.float64) / 2
    # enough lattice points: λ_k ≲ 4π² (k / V)^(2/3) scale, every axis needs m up to that
    reach = int(np.ceil(2 * (k ** (1 / 3)) * L.max() / L.min())) + 2
    m = np.arange(-reach, reach + 1)
    g = np.stack(np.meshgrid(m, m, m, indexing="ij"), -1).reshape(-1, 3)
    lam = 4 * np.pi**2 * (((g + c) / L) ** 2).sum(axis=1)
    return np.sort(lam)[:k]


def _disk(radius: float, rings: int) -> tuple[np.ndarray, np.ndarray]:
    """A triangulated disk: a centre and ``rings`` rings of ``6 j`` points (Delaunay)."""
    pts = [np.zeros((1, 2))]
    for j in range(1, rings + 1):
        t = 2 * np.pi * (np.arange(6 * j) + 0.5 * (j % 2)) / (6 * j)
        pts.append(radius * j / rings * np.column_stack([np.cos(t), np.sin(t)]))
    P = np.vstack(pts)
    return P, np.sort(Delaunay(P).simplices.astype(np.int64), axis=1)


def solid_torus(
    major: float, minor: float, slices: int, rings: int, cover: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """A tetrahedral mesh of a solid torus of revolution, or of its ``cover``-fold cover.

    The cross-section, a disk of radius ``minor`` centred at distance ``major`` from the axis
    (``z``), is triangulated with ``rings`` rings; ``slices`` prisms of it around the axis are
    split into three cells each. With ``cover = 2`` the mesh runs twice around the axis: the
    double cover along the core loop, whose cells repeat the solid torus's ones (vertices
    coincide in space, but not in the mesh).

    Returns
    -------
    V : (cover · slices · p, 3) array
    T : (3 · cover · slices · t, 4) int64 array
    """
    if slices < 3 or rings < 1:
        raise ValueError(f"need slices >= 3 and rings >= 1, got {slices}, {rings}")
    P, tri = _disk(minor, rings)
    p = len(P)
    layers = cover * slices
    phi = 2 * np.pi * np.arange(layers) / slices
    rho = major + P[:, 0]
    V = np.column_stack(
        [
            (rho[None] * np.cos(phi)[:, None]).ravel(),
            (rho[None] * np.sin(phi)[:, None]).ravel(),
            np.tile(P[:, 1], layers),
        ]
    )
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    k = np.arange(layers)[:, None]
    lo, hi = k * p, ((k + 1) % layers) * p  # bottom and top layer offsets
    cells = [
        [lo + a, lo + b, lo + c, hi + c],
        [lo + a, lo + b, hi + b, hi + c],
        [lo + a, hi + a, hi + b, hi + c],
    ]
    T = np.stack([np.stack(cell, axis=-1).reshape(-1, 4) for cell in cells], axis=1)
    return V, T.reshape(-1, 4).astype(np.int64)
