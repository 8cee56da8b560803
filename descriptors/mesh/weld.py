"""Welding: merge vertices that lie closer together than a tolerance.

Meshes written as a triangle soup (three fresh vertices per face) or with their vertices
duplicated along UV seams describe a connected surface with disconnected vertex lists: every
face, or every chart, is a connected component of its own, and the topology (hence β and the
bundles) is wrong. :func:`weld_vertices` merges every vertex into the lowest-numbered vertex
within ``tolerance × bounding-box diagonal`` of it (transitively), drops the faces that collapse
(two corners merged), and compacts the vertex list.

Default tolerance, :data:`DEFAULT_WELD_TOLERANCE` = 1e-6 of the bounding-box diagonal:

- large enough for copies of a vertex that went through single precision (relative rounding
  6e-8) or through a text format with 6–7 significant digits (relative rounding 5e-7);
- far below any real edge: on the 25 meshes of the curated collection ``data/meshes`` is taken
  from, the closest pair of distinct vertices is 5.1e-4 of the diagonal (teapot), and 1.1e-3 on
  the meshes shipped in ``data/meshes``, so a default weld merges none of their vertices.

The neighbour search is scipy's KD-tree (``cKDTree.query_pairs``), which finds exactly the
pairs within the distance. libigl's ``remove_duplicate_vertices`` is not used: it rounds the
coordinates to a grid of the tolerance's size, so two vertices a hair apart on either side of a
grid plane stay separate, while vertices up to √3 tolerances apart in one cell merge.
"""

from __future__ import annotations

import logging
import math
import numbers
from dataclasses import dataclass

import numpy as np

from descriptors.mesh.errors import MeshError

log = logging.getLogger(__name__)

DEFAULT_WELD_TOLERANCE = 1e-6


@dataclass(frozen=True)
class WeldResult:
    """A welded mesh and what welding did to it.

    Attributes
    ----------
    V : (n', 3) float64 array
        Positions of the vertices still referenced, each at the position of the lowest-numbered
        vertex of its group (so exact duplicates give exactly the original coordinates).
    F : (m', 3) int64 array
        Faces on the new vertex numbering, collapsed faces removed, in their original order.
    merged : int
        Vertices merged into another one (referenced vertices before minus after).
    collapsed : int
        Faces dropped because two or three of their corners were merged.
    tolerance : float
        Relative tolerance used (fraction of the bounding-box diagonal).
    distance : float
        Absolute merge distance, ``tolerance × diagonal``.
    """

    V: np.ndarray
    F: np.ndarray
    merged: int
    collapsed: int
    tolerance: float
    distance: float

    def summary(self) -> str:
        """One line for a log or a terminal."""
        return (
            f"welded {self.merged} vertices into others (tolerance {self.tolerance:g} of the "
            f"bounding-box diagonal = {self.distance:.3g}); {len(self.V)} vertices remain, "
            f"{self.collapsed} collapsed faces dropped"
        )


def weld_tolerance(value: object) -> float | None:
    """The relative weld tolerance a ``weld`` argument asks for.

    Parameters
    ----------
    value : None, bool, number or str
        ``None`` or ``False``: no welding. ``True``: :data:`DEFAULT_WELD_TOLERANCE`. A number
        (or its text) ``>= 0``: that fraction of the bounding-box diagonal (0 merges exact
        duplicates only).

    Returns
    -------
    float or None
        ``None`` when welding is off.

    Raises
    ------
    ValueError
        A negative, NaN or infinite number, or text that is not a number.
    """
    if value is None or value is False:
        return None
    if value is True:
        return DEFAULT_WELD_TOLERANCE
    if isinstance(value, str):
        try:
            tol = float(value.strip())
        except ValueError:
            raise ValueError(
                f"weld tolerance must be a number (a fraction of the bounding-box diagonal), "
                f"got {value!r}"
            ) from None
    elif isinstance(value, numbers.Real):
        tol = float(value)
    else:
        raise ValueError(f"weld tolerance must be a number, got {value!r}")
    if not math.isfinite(tol) or tol < 0:
        raise ValueError(
            f"weld tolerance must be a finite number >= 0 (a fraction of the bounding-box "
            f"diagonal), got {value!r}"
        )
    return tol


def _checked(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arrays in the expected form, plus the mask of referenced vertices; raises MeshError."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"vertex array must have shape (n, 3), got {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3 or F.shape[0] == 0:
        raise MeshError(f"face array must have shape (m, 3) with m > 0, got {F.shape}")
    if not np.issubdtype(F.dtype, np.integer):
        raise MeshError("face indices must be integers")
    F = F.astype(np.int64)
    if F.min() < 0 or F.max() >= len(V):
        raise MeshError(f"face indices out of range for {len(V)} vertices")
    used = np.zeros(len(V), dtype=bool)
    used[F.ravel()] = True
    bad = np.flatnonzero(used & ~np.isfinite(V).all(axis=1))
    if bad.size:
        raise MeshError(f"vertex {int(bad[0])} has a NaN or Inf coordinate ({bad.size} such)")
    return V, F, used


def _groups(P: np.ndarray, distance: float) -> np.ndarray:
    """Label of each point's group: points within ``distance`` of each other, transitively."""
    # imported here: the command line imports this module to build its parser, and should
    # start without scipy
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    # exact duplicates first: a soup's corners are mostly exact copies, and collapsing them
    # by sorting keeps the KD-tree's pair list small (a pile of k equal points is k² pairs)
    U, inverse = np.unique(P, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    if distance > 0 and len(U) > 1:
        pairs = cKDTree(U).query_pairs(distance, output_type="ndarray")
    else:
        pairs = np.zeros((0, 2), dtype=np.int64)
    if len(pairs) == 0:
        return inverse
    n = len(U)
    G = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), (n, n))
    _, label = connected_components(G, directed=False)
    return label[inverse]


def _diagonal(V: np.ndarray, used: np.ndarray) -> float:
    return float(np.linalg.norm(np.ptp(V[used], axis=0)))


def weld_vertices(
    V: np.ndarray,
    F: np.ndarray,
    tolerance: float = DEFAULT_WELD_TOLERANCE,
    name: str | None = None,
) -> WeldResult:
    """Merge vertices closer than ``tolerance`` × the bounding-box diagonal.

    Parameters
    ----------
    V : (n, 3) array
        Vertex positions (finite for every referenced vertex).
    F : (m, 3) int array
        Triangles, indices in range (what :func:`descriptors.mesh.readers.read_mesh` returns).
    tolerance : float
        Fraction of the bounding-box diagonal of the referenced vertices; see
        :data:`DEFAULT_WELD_TOLERANCE`. Vertices within it of each other are merged,
        transitively (a chain of close vertices becomes one).
    name : str, optional
        Mesh name for the log line.

    Returns
    -------
    WeldResult
        Unreferenced vertices are dropped as well.

    Raises
    ------
    MeshError
        Malformed arrays, indices out of range, or a NaN/Inf coordinate.
    ValueError
        A negative or non-finite tolerance.
    """
    tol = weld_tolerance(tolerance)
    if tol is None:
        raise ValueError("weld_vertices needs a tolerance (a number >= 0)")
    V, F, used = _checked(V, F)
    distance = tol * _diagonal(V, used)
    idx = np.flatnonzero(used)
    label = _groups(V[idx], distance)
    # every group is represented by its lowest-numbered vertex: idx is ascending, so the first
    # occurrence of each label is that vertex
    _, first = np.unique(label, return_index=True)
    rep_of_label = np.empty(label.max() + 1, dtype=np.int64)
    rep_of_label[label[first]] = idx[first]
    rep = np.arange(len(V), dtype=np.int64)
    rep[idx] = rep_of_label[label]
    G = rep[F]
    keep = (G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 2] != G[:, 0])
    G = G[keep]
    alive = np.zeros(len(V), dtype=bool)
    alive[G.ravel()] = True
    remap = np.cumsum(alive) - 1
    result = WeldResult(
        V=np.ascontiguousarray(V[alive]),
        F=np.ascontiguousarray(remap[G]),
        merged=int(len(idx) - len(first)),
        collapsed=int((~keep).sum()),
        tolerance=tol,
        distance=distance,
    )
    if len(result.F) == 0:
        raise MeshError(
            f"{name + ': ' if name else ''}welding at tolerance {tol:g} collapsed every face"
        )
    log.info("%s%s", f"{name}: " if name else "", result.summary())
    return result


def coincident_vertices(
    V: np.ndarray, F: np.ndarray, tolerance: float = DEFAULT_WELD_TOLERANCE
) -> int:
    """How many referenced vertices :func:`weld_vertices` would merge at ``tolerance``.

    For error messages: a mesh that falls apart into components because its vertex list was
    split (a soup, UV seams) has many; a mesh of genuinely separate parts usually has none.
    Returns 0 for arrays welding could not take (they are reported elsewhere).
    """
    try:
        V, F, used = _checked(V, F)
    except MeshError:
        return 0
    idx = np.flatnonzero(used)
    label = _groups(V[idx], float(tolerance) * _diagonal(V, used))
    return int(len(idx) - len(np.unique(label)))
