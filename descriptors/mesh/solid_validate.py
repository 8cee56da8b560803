"""Validating tetrahedral meshes (files are read by :mod:`descriptors.mesh.solid_readers`).

Everything downstream trusts what :func:`validate_solid` hands out: ``V`` an ``(n, 3)``
float64 array of finite coordinates, ``T`` an ``(m, 4)`` int64 array of cells with four
distinct in-range vertices, positive volume and one orientation throughout (right-handed when
there are coordinates), every vertex referenced, and a connected 3-manifold with boundary:
every triangle in at most two cells, the cells around every edge one fan, and the link of
every vertex a sphere (inside) or a disk (on the boundary). :func:`solid_info` then gives the
counts and invariants of such a mesh.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from descriptors.mesh.errors import MeshError
from descriptors.mesh.solid_measure import (
    cell_edge_lengths,
    signed_volumes,
    triangle_areas,
    volumes_from_lengths,
)
from descriptors.topology.tetrahedra import (
    LOCAL_TRIANGLE_EDGES,
    LOCAL_TRIANGLES,
    TetTopology,
    boundary_components,
    cell_components,
    cell_parity,
    corner_ranks,
    orientation_signs,
    tet_topology,
)

log = logging.getLogger(__name__)

# A cell whose volume is below this fraction of the cubed bounding-box diagonal is degenerate
# for the FEM (the surfaces' threshold on areas, one dimension up).
DEGENERATE_VOLUME = 1e-15

# Intrinsic lengths of one edge given by its cells may differ by rounding, not more.
LENGTH_AGREEMENT = 1e-9

# Swapping corners 2 and 3 reverses a cell: its local edges (0, 2) <-> (0, 3), (1, 2) <-> (1, 3).
_SWAP_EDGES = np.array([0, 2, 1, 4, 3, 5])


@dataclass(frozen=True)
class SolidInfo:
    """Counts and invariants of a validated tetrahedral mesh.

    ``beta`` is the rank of H^1(M; Z2), so the solid carries ``2**beta`` real line bundles;
    ``boundary_genus`` lists the genus of each boundary component, in the order of
    :func:`descriptors.topology.tetrahedra.boundary_components`.
    """

    vertices: int
    tetrahedra: int
    boundary_triangles: int
    boundary_components: int
    boundary_genus: tuple[int, ...]
    euler_characteristic: int
    beta: int
    volume: float
    boundary_area: float

    def as_dict(self) -> dict:
        """The JSON form: the ``mesh`` object of the command line's JSON output."""
        return {
            "cells": "tetrahedra",
            "vertices": self.vertices,
            "tetrahedra": self.tetrahedra,
            "boundary_triangles": self.boundary_triangles,
            "boundary_components": self.boundary_components,
            "boundary_genus": list(self.boundary_genus),
            "euler_characteristic": self.euler_characteristic,
            "orientable": True,
            "beta": self.beta,
            "volume": self.volume,
            "boundary_area": self.boundary_area,
        }


def _check_arrays(V: np.ndarray, T: np.ndarray, intrinsic: bool) -> tuple[np.ndarray, np.ndarray]:
    V = np.asarray(V)
    T = np.asarray(T)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"vertex array must have shape (n, 3), got {V.shape}")
    if T.size == 0:
        raise MeshError("mesh has no tetrahedra")
    if T.ndim != 2 or T.shape[1] != 4:
        raise MeshError(f"cell array must have shape (m, 4), got {T.shape}")
    if not np.issubdtype(T.dtype, np.integer):
        if not np.all(np.isfinite(T)) or np.any(T != np.round(T)):
            raise MeshError("cell indices must be integers")
    T = T.astype(np.int64)
    V = V.astype(np.float64)
    bad = np.flatnonzero(((T < 0) | (T >= len(V))).any(axis=1))
    if bad.size:
        c = int(bad[0])
        raise MeshError(
            f"tetrahedron {c} indexes vertex {int(T[c][(T[c] < 0) | (T[c] >= len(V))][0])}, "
            f"out of range for {len(V)} vertices ({bad.size} such tetrahedra)"
        )
    if not intrinsic:
        bad = np.flatnonzero(~np.isfinite(V).all(axis=1))
        if bad.size:
            raise MeshError(f"vertex {int(bad[0])} has a NaN or Inf coordinate ({bad.size} such)")
    srt = np.sort(T, axis=1)
    rep = np.flatnonzero((srt[:, 1:] == srt[:, :-1]).any(axis=1))
    if rep.size:
        raise MeshError(f"tetrahedron {int(rep[0])} repeats a vertex {T[rep[0]].tolist()}")
    if _may_repeat(srt, len(V)):
        order = np.lexsort(srt.T[::-1])
        same = np.flatnonzero((srt[order[1:]] == srt[order[:-1]]).all(axis=1))
        if same.size:
            c = int(min(order[same[0]], order[same[0] + 1]))
            raise MeshError(f"tetrahedron {c} {T[c].tolist()} appears more than once")
    return V, T


def _may_repeat(rows: np.ndarray, n: int) -> bool:
    """Whether two rows of vertex indices below ``n`` may be equal: equal rows have equal keys.

    The key is the rows' digits in base ``n`` modulo 2**64, one-to-one for n < 2**16 and a
    hash beyond; a collision only means that the rows are compared in full.
    """
    key = np.zeros(len(rows), dtype=np.uint64)
    base = np.uint64(n)
    for j in range(rows.shape[1]):  # wraps around silently, as unsigned array arithmetic does
        key = key * base + rows[:, j].astype(np.uint64)
    key.sort()
    return bool(np.any(key[1:] == key[:-1]))


def _drop_unused(V: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    used = np.zeros(len(V), dtype=bool)
    used[T.ravel()] = True
    if used.all():
        return V, T
    log.info("dropping %d vertices no tetrahedron references", int((~used).sum()))
    return V[used], (np.cumsum(used) - 1)[T]


def _orientation_flips(
    T: np.ndarray, topo: TetTopology, parity: np.ndarray, ranks: np.ndarray
) -> np.ndarray | None:
    """Cells to reverse for one orientation throughout, or None if the mesh is not orientable.

    ``parity`` and ``ranks`` are :func:`~descriptors.topology.tetrahedra.cell_parity` and
    :func:`~descriptors.topology.tetrahedra.corner_ranks` of ``T``. When every interior
    triangle is already consistent nothing is reversed; otherwise the orientation double cover
    of the cells decides, as :func:`descriptors.topology.edges.orientation` builds it for faces.
    """
    m = len(T)
    inner = np.flatnonzero(topo.interior)
    c0, c1 = topo.triangle_cells[inner, 0], topo.triangle_cells[inner, 1]
    s0 = orientation_signs(parity, ranks, c0, topo.triangle_corners[inner, 0])
    s1 = orientation_signs(parity, ranks, c1, topo.triangle_corners[inner, 1])
    same = s0 == s1
    if not same.any():
        return np.zeros(m, dtype=bool)
    rows = np.concatenate([c0, c0 + m])
    cols = np.concatenate([np.where(same, c1 + m, c1), np.where(same, c1, c1 + m)])
    G = sp.coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(2 * m, 2 * m))
    _, lab = connected_components(G, directed=False)
    if np.any(lab[:m] == lab[m:]):
        return None
    return lab[:m] != lab[0]


def _one_fan(groups: int, labels: np.ndarray, owner: np.ndarray, n: int) -> np.ndarray:
    """Owners (edges or vertices) whose slots fall into more than one group."""
    group_owner = np.empty(groups, dtype=np.int64)
    group_owner[labels] = owner
    return np.flatnonzero(np.bincount(group_owner, minlength=n) > 1)


def _vertex_fans(T: np.ndarray, topo: TetTopology, ranks: np.ndarray, n: int) -> np.ndarray:
    """Vertices whose cells fall into more than one fan across the triangles holding them.

    The slots are the corners numbered by sorted position (``4 c + rank``), so that the
    triangle opposite sorted position ``r`` has its vertices, in ascending order, at the
    sorted positions ``LOCAL_TRIANGLES[r]`` of both its cells: no sort matches them.
    """
    m = len(T)
    inner = np.flatnonzero(topo.interior)
    c0, c1 = topo.triangle_cells[inner, 0], topo.triangle_cells[inner, 1]
    r0 = ranks[c0, topo.triangle_corners[inner, 0]]
    r1 = ranks[c1, topo.triangle_corners[inner, 1]]
    a = (4 * c0[:, None] + LOCAL_TRIANGLES[r0]).ravel()
    b = (4 * c1[:, None] + LOCAL_TRIANGLES[r1]).ravel()
    G = sp.coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(4 * m, 4 * m))
    groups, labels = connected_components(G, directed=False)
    return _one_fan(groups, labels, np.sort(T, axis=1).ravel(), n)


def _bad_links(T: np.ndarray, topo: TetTopology, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices whose link has the wrong Euler characteristic, and the link's of all of them.

    With one fan everywhere, the link of a vertex is a connected surface: a sphere inside and a
    disk on the boundary are the ones of Euler characteristic 2 and 1.
    """
    link = (
        np.bincount(topo.edges.ravel(), minlength=n)
        - np.bincount(topo.triangles.ravel(), minlength=n)
        + np.bincount(T.ravel(), minlength=n)
    )
    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[topo.triangles[topo.boundary].ravel()] = True
    return np.flatnonzero(link != np.where(on_boundary, 1, 2)), link, on_boundary


def _check_manifold(T: np.ndarray, topo: TetTopology, ranks: np.ndarray, n: int) -> None:
    """Refuse non-manifold triangles, edges and vertices, naming the first one.

    One fan of cells around every vertex and links of the right Euler characteristic make
    every link a sphere or a disk, and then the cells around every edge one fan too (a second
    fan around an edge would pinch the link of its ends); the edges' fans are looked at only
    to name the culprit of a mesh that fails.
    """
    over = np.flatnonzero(topo.triangle_cell_count > 2)
    if over.size:
        raise MeshError(
            f"non-manifold triangle {topo.triangles[over[0]].tolist()} shared by "
            f"{int(topo.triangle_cell_count[over[0]])} tetrahedra ({over.size} such triangles)"
        )
    fans = _vertex_fans(T, topo, ranks, n)
    bad_link, link, on_boundary = _bad_links(T, topo, n)
    if not (fans.size or bad_link.size):
        return
    _check_edge_fans(T, topo)
    if fans.size:
        raise MeshError(
            f"non-manifold vertex {int(fans[0])}: its tetrahedra form more than one fan "
            f"({fans.size} such vertices)"
        )
    v = int(bad_link[0])
    raise MeshError(
        f"non-manifold vertex {v}: its link is not a "
        f"{'disk' if on_boundary[v] else 'sphere'} (Euler characteristic {int(link[v])}; "
        f"{bad_link.size} such vertices)"
    )


def _check_edge_fans(T: np.ndarray, topo: TetTopology) -> None:
    """Refuse an edge whose cells form more than one fan across the triangles holding it."""
    m = len(T)
    inner = np.flatnonzero(topo.interior)
    c0, c1 = topo.triangle_cells[inner, 0], topo.triangle_cells[inner, 1]
    k0, k1 = topo.triangle_corners[inner, 0], topo.triangle_corners[inner, 1]
    # slots (cell, local edge) joined across triangles holding the edge, matched by edge index
    le0, le1 = LOCAL_TRIANGLE_EDGES[k0], LOCAL_TRIANGLE_EDGES[k1]
    e0 = topo.cell_edges[c0[:, None], le0]
    e1 = topo.cell_edges[c1[:, None], le1]
    o0, o1 = np.argsort(e0, axis=1), np.argsort(e1, axis=1)
    a = (6 * c0[:, None] + np.take_along_axis(le0, o0, axis=1)).ravel()
    b = (6 * c1[:, None] + np.take_along_axis(le1, o1, axis=1)).ravel()
    G = sp.coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(6 * m, 6 * m))
    groups, labels = connected_components(G, directed=False)
    bad = _one_fan(groups, labels, topo.cell_edges.ravel(), len(topo.edges))
    if bad.size:
        a, b = topo.edges[bad[0]]
        raise MeshError(
            f"non-manifold edge ({int(a)}, {int(b)}): its tetrahedra form more than one fan "
            f"({bad.size} such edges)"
        )


def _check_agreement(L: np.ndarray, topo: TetTopology) -> None:
    """Refuse intrinsic lengths that give one edge different lengths in different cells."""
    ne = len(topo.edges)
    lo, hi = np.full(ne, np.inf), np.zeros(ne)
    np.minimum.at(lo, topo.cell_edges.ravel(), L.ravel())
    np.maximum.at(hi, topo.cell_edges.ravel(), L.ravel())
    bad = np.flatnonzero(hi - lo > LENGTH_AGREEMENT * hi)
    if bad.size:
        a, b = topo.edges[bad[0]]
        raise MeshError(
            f"edge ({int(a)}, {int(b)}) has different lengths in different tetrahedra "
            f"({lo[bad[0]]:.6g} to {hi[bad[0]]:.6g}; {bad.size} such edges)"
        )


def validate_solid(
    V: np.ndarray,
    T: np.ndarray,
    lengths: np.ndarray | None = None,
    largest_component: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, TetTopology, np.ndarray]:
    """Check a tetrahedral mesh and bring it into the form the rest of the package expects.

    Unreferenced vertices are dropped and left-handed cells reversed (with log lines); with
    ``largest_component`` all but the component with the most cells are dropped too. Anything
    else the FEM cannot take raises.

    Parameters
    ----------
    V : (n, 3) array
        Vertex positions (unused for the geometry when ``lengths`` is given).
    T : (m, 4) array
        Cells as vertex indices.
    lengths : (m, 6) array, optional
        Intrinsic edge lengths, ``lengths[c, k]`` of the edge joining corners
        ``LOCAL_EDGES[k]``; replaces the lengths from ``V`` (abstract triangulations such as a
        periodic cube).
    largest_component : bool
        Keep only the largest connected component instead of refusing several.

    Returns
    -------
    V, T : arrays
        Cleaned arrays.
    L : (m, 6) array
        Edge lengths used.
    topo : TetTopology
    volume : (m,) array
        Cell volumes.

    Raises
    ------
    MeshError
        Naming the first offending element.
    """
    intrinsic = lengths is not None
    V, T = _check_arrays(V, T, intrinsic)
    if intrinsic:
        L = np.asarray(lengths, dtype=np.float64)
        if L.shape != (len(T), 6):
            raise MeshError(f"lengths must have shape {(len(T), 6)}, got {L.shape}")
        if not np.isfinite(L).all() or (L <= 0).any():
            raise MeshError("edge lengths must be finite and positive")
    V, T = _drop_unused(V, T)
    if not intrinsic:
        signed = signed_volumes(V, T)
        left = signed < 0
        if left.any():
            log.info("reversing %d left-handed tetrahedra", int(left.sum()))
            T = T.copy()
            T[left] = T[left][:, [0, 1, 3, 2]]
        L = cell_edge_lengths(V, T)
        # the reversed cells' volumes are the same numbers negated, bit for bit
        volume = np.abs(signed)
    topo = tet_topology(T)
    ncomp, labels = cell_components(topo, len(T))
    if ncomp > 1:
        if not largest_component:
            raise MeshError(
                f"mesh has {ncomp} connected components; pass --largest-component "
                "(largest_component=True) to keep the largest one"
            )
        keep = labels == np.argmax(np.bincount(labels))
        log.info("keeping the largest of %d components (%d of %d tetrahedra)", ncomp,
                 int(keep.sum()), len(T))  # fmt: skip
        T, L = T[keep], L[keep]
        if not intrinsic:
            volume = volume[keep]
        V, T = _drop_unused(V, T)
        topo = tet_topology(T)
    if intrinsic:
        _check_agreement(L, topo)
        volume = volumes_from_lengths(L)
        scale = float(L.max()) ** 3
    else:
        scale = float(np.sum(np.ptp(V, axis=0) ** 2)) ** 1.5
    n = len(V)
    degenerate = np.flatnonzero(~(volume > DEGENERATE_VOLUME * scale))
    if degenerate.size:
        c = int(degenerate[0])
        raise MeshError(
            f"tetrahedron {c} {T[c].tolist()} has zero volume ({degenerate.size} degenerate "
            "tetrahedra)"
        )
    ranks = corner_ranks(T)
    _check_manifold(T, topo, ranks, n)
    flips = _orientation_flips(T, topo, cell_parity(T), ranks)
    if flips is None:
        raise MeshError("mesh is not orientable")
    if flips.any():
        if not intrinsic:
            # right-handed cells that disagree across a triangle lie on the same side of it
            bad = int(np.flatnonzero(flips)[0])
            raise MeshError(
                f"tetrahedron {bad} {T[bad].tolist()} overlaps a neighbour: the mesh folds over "
                f"itself ({int(flips.sum())} tetrahedra inverted against the others)"
            )
        log.info("reversing %d tetrahedra for one orientation throughout", int(flips.sum()))
        T = T.copy()
        T[flips] = T[flips][:, [0, 1, 3, 2]]
        L = L.copy()
        L[flips] = L[flips][:, _SWAP_EDGES]
        topo = tet_topology(T)
    return V, T, L, topo, volume


def solid_info(T: np.ndarray, L: np.ndarray, topo: TetTopology, volume: np.ndarray, beta: int):
    """Counts and invariants of a validated tetrahedral mesh, with ``beta`` from its generators.

    Returns
    -------
    SolidInfo
    """
    n = int(T.max()) + 1
    labels = boundary_components(topo, n)
    nb = int(labels.max()) + 1 if labels.size and labels.max() >= 0 else 0
    bt = np.flatnonzero(topo.boundary)
    genus = []
    if nb:
        tri_comp = labels[topo.triangles[bt, 0]]
        be = np.unique(topo.triangle_edges[bt].ravel())
        chi = (
            np.bincount(labels[labels >= 0], minlength=nb)
            - np.bincount(labels[topo.edges[be, 0]], minlength=nb)
            + np.bincount(tri_comp, minlength=nb)
        )
        genus = [int((2 - c) // 2) for c in chi]
    elen = np.zeros(len(topo.edges))
    elen[topo.cell_edges.ravel()] = L.ravel()
    te = topo.triangle_edges[bt]
    area = triangle_areas(elen[te[:, 0]], elen[te[:, 1]], elen[te[:, 2]]).sum()
    return SolidInfo(
        vertices=n,
        tetrahedra=len(T),
        boundary_triangles=len(bt),
        boundary_components=nb,
        boundary_genus=tuple(genus),
        euler_characteristic=int(n - len(topo.edges) + len(topo.triangles) - len(T)),
        beta=int(beta),
        volume=float(np.sum(volume)),
        boundary_area=float(area),
    )
