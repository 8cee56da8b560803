"""Validating triangle meshes (files are read by :mod:`descriptors.mesh.readers`).

Everything downstream trusts the arrays :func:`validate_mesh` hands out: ``V`` is an ``(n, 3)``
float64 array of finite coordinates, ``F`` an ``(m, 3)`` int64 array of distinct in-range vertex
indices of faces with positive area, every vertex is referenced, and the surface is a connected
edge- and vertex-manifold. :func:`mesh_info` then gives the counts and invariants of such a
mesh; the measurements the checks use are in :mod:`descriptors.mesh.measure`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from descriptors.mesh.errors import MeshError
from descriptors.mesh.measure import face_areas_from_lengths, heron, smallest_angle, sorted_rows
from descriptors.mesh.weld import coincident_vertices
from descriptors.topology.edges import (
    EdgeTopology,
    boundary_loops,
    csr_from_sorted,
    edge_topology,
    orientation,
)

log = logging.getLogger(__name__)

# A face whose area is below this fraction of the squared bounding-box diagonal is degenerate
# for the FEM: its local stiffness blows up and the factorization loses all accuracy.
DEGENERATE_AREA = 1e-14

# Faces above the zero-area threshold are accepted however thin; below this smallest angle a
# warning names the worst one (P1 stiffness entries grow like cot θ, but the factorization of
# A − σB stays accurate: tests/robustness/test_meshes.py checks residuals on a 0.006° sliver).
SLIVER_ANGLE_DEGREES = 1.0


@dataclass(frozen=True)
class MeshInfo:
    """Counts and invariants of a validated mesh.

    ``genus`` is ``None`` for a non-orientable surface; ``beta`` is the rank of
    H^1(M; Z2), so the mesh carries ``2**beta`` real line bundles.
    """

    vertices: int
    faces: int
    components: int
    boundary_loops: int
    euler_characteristic: int
    orientable: bool
    genus: int | None
    beta: int
    area: float

    def as_dict(self) -> dict:
        """The JSON form: the ``mesh`` object of the command line's JSON output."""
        return {
            "vertices": self.vertices,
            "faces": self.faces,
            "components": self.components,
            "boundary_loops": self.boundary_loops,
            "euler_characteristic": self.euler_characteristic,
            "orientable": self.orientable,
            "genus": self.genus,
            "beta": self.beta,
            "area": self.area,
        }


def validate_mesh(
    V: np.ndarray,
    F: np.ndarray,
    lengths: np.ndarray | None = None,
    largest_component: bool = False,
    *,
    return_topology: bool = False,
) -> tuple:
    """Check a mesh and bring it into the form the rest of the package expects.

    Unreferenced vertices are dropped (with a log line); with ``largest_component`` all but the
    component with the most faces are dropped too. Anything else the FEM cannot take raises.

    Parameters
    ----------
    V : (n, 3) array
        Vertex positions.
    F : (m, 3) array
        Triangles as vertex indices.
    lengths : (m, 3) array, optional
        Intrinsic edge lengths, ``lengths[f, i]`` opposite corner ``i``; replaces the lengths
        from ``V`` (abstract periodic triangulations).
    largest_component : bool
        Keep only the largest connected component instead of refusing several.
    return_topology : bool
        Also return the edge topology built for the checks, and the edge lengths even when
        they come from ``V``, for callers that go on to use both.

    Returns
    -------
    V, F, lengths
        Cleaned arrays (``lengths`` stays ``None`` when not given).
    V, F, L, topo
        With ``return_topology``: ``L`` the edge lengths used, ``topo`` the
        :class:`~descriptors.topology.edges.EdgeTopology` of ``F``.

    Raises
    ------
    MeshError
        Naming the first offending element.
    """
    V, F, L, topo, _ = validate_and_measure(V, F, lengths, largest_component)
    if return_topology:
        return V, F, L, topo
    return V, F, (None if lengths is None else L)


def validate_and_measure(
    V: np.ndarray,
    F: np.ndarray,
    lengths: np.ndarray | None = None,
    largest_component: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, EdgeTopology, np.ndarray]:
    """:func:`validate_mesh`, also handing out what its checks measured on the way.

    Returns
    -------
    V, F : arrays
        Cleaned arrays.
    L : (m, 3) array
        Edge lengths used (from ``V`` unless ``lengths`` is given).
    topo : EdgeTopology
        Edges of ``F``.
    area : (m,) array
        Face areas, ``face_areas_from_lengths(L)``.

    Raises
    ------
    MeshError
        As :func:`validate_mesh`.
    """
    V = np.asarray(V)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"vertex array must have shape (n, 3), got {V.shape}")
    if F.size == 0:
        raise MeshError("mesh has no faces")
    if F.ndim != 2 or F.shape[1] != 3:
        raise MeshError(f"face array must have shape (m, 3), got {F.shape}")
    if not np.issubdtype(F.dtype, np.integer):
        if not np.all(np.isfinite(F)) or np.any(F != np.round(F)):
            raise MeshError("face indices must be integers")
    F = F.astype(np.int64)
    V = V.astype(np.float64)
    bad = np.zeros(0, dtype=np.int64)
    if F.min() < 0 or F.max() >= len(V):
        bad = np.flatnonzero((F < 0).any(axis=1) | (F >= len(V)).any(axis=1))
    if bad.size:
        f = int(bad[0])
        raise MeshError(
            f"face {f} indexes vertex {int(F[f][(F[f] < 0) | (F[f] >= len(V))][0])}, "
            f"out of range for {len(V)} vertices ({bad.size} such faces)"
        )
    if lengths is None:
        bad = np.flatnonzero(~np.isfinite(V).all(axis=1))
        if bad.size:
            raise MeshError(f"vertex {int(bad[0])} has a NaN or Inf coordinate ({bad.size} such)")
    rep = np.flatnonzero((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0]))
    if rep.size:
        raise MeshError(f"face {int(rep[0])} repeats a vertex {F[rep[0]].tolist()}")
    nv = len(V)
    if nv**3 < 2**62:
        # one integer per vertex triple: a plain sort finds repeats several times faster
        first, second, third = sorted_rows(F)
        key = np.sort((first * nv + second) * nv + third)
        repeated = bool((key[1:] == key[:-1]).any())
    else:
        repeated = True
    if repeated:
        srt = np.sort(F, axis=1)
        order = np.lexsort((srt[:, 2], srt[:, 1], srt[:, 0]))
        same = np.flatnonzero((srt[order[1:]] == srt[order[:-1]]).all(axis=1))
        if same.size:
            f = int(min(order[same[0]], order[same[0] + 1]))
            raise MeshError(f"face {f} {F[f].tolist()} appears more than once (duplicate faces)")

    used = np.zeros(len(V), dtype=bool)
    used[F.ravel()] = True
    if not used.all():
        log.info("dropping %d unreferenced vertices", int((~used).sum()))
        remap = np.cumsum(used) - 1
        V, F = V[used], remap[F]

    # the edges are needed below anyway, and their graph has the components of the faces
    # (all vertices are referenced now): the exact count only when there are several
    topo = edge_topology(F)
    edge_graph = csr_from_sorted(
        topo.edges[:, 0], topo.edges[:, 1], np.ones(len(topo.edges)), len(V)
    )
    if connected_components(edge_graph, directed=False, return_labels=False) > 1:
        ncomp, labels = face_components(F, len(V))
        if not largest_component:
            raise MeshError(f"mesh has {ncomp} connected components{_weld_hint(V, F, lengths)}")
        keep_label = np.argmax(np.bincount(labels))
        keep = labels == keep_label
        log.info(
            "keeping the largest of %d components (%d of %d faces)", ncomp, int(keep.sum()), len(F)
        )
        F = F[keep]
        if lengths is not None:
            lengths = np.asarray(lengths)[keep]
        used = np.zeros(len(V), dtype=bool)
        used[F.ravel()] = True
        remap = np.cumsum(used) - 1
        V, F = V[used], remap[F]
        topo = edge_topology(F)

    nonmanifold = np.flatnonzero(topo.edge_face_count > 2)
    if nonmanifold.size:
        a, b = topo.edges[nonmanifold[0]]
        raise MeshError(
            f"non-manifold edge ({int(a)}, {int(b)}) shared by "
            f"{int(topo.edge_face_count[nonmanifold[0]])} faces ({nonmanifold.size} such edges)"
        )
    bad_v = np.zeros(0, dtype=np.int64) if _one_fan_each(F, topo) else nonmanifold_vertices(F, topo)
    if bad_v.size:
        raise MeshError(
            f"non-manifold vertex {int(bad_v[0])}: its faces form more than one fan "
            f"({bad_v.size} such vertices)"
        )

    if lengths is None:
        # per edge, then per face: the same numbers as edge_lengths(V, F) (only the sign of
        # each difference changes, and the squares are summed in norm's order), at a
        # fraction of the work
        ev = V.take(topo.edges[:, 1], axis=0) - V.take(topo.edges[:, 0], axis=0)
        ev *= ev
        L = np.sqrt((ev[:, 0] + ev[:, 1]) + ev[:, 2])[topo.face_edges]
    else:
        L = np.asarray(lengths, dtype=np.float64)
        if L.shape != F.shape:
            raise MeshError(f"lengths must have shape {F.shape}, got {L.shape}")
        if not np.isfinite(L).all() or (L <= 0).any():
            raise MeshError("edge lengths must be finite and positive")
    small, mid, large = sorted_rows(L)
    area = heron(large, mid, small)
    if lengths is None:
        # np.ptp(V, axis=0) column by column: the same numbers, several times faster
        scale = (np.array([np.ptp(V[:, i]) for i in range(3)]) ** 2).sum()
    else:
        scale = L.max() ** 2
    degenerate = np.flatnonzero(~(area > DEGENERATE_AREA * scale))
    if degenerate.size:
        f = int(degenerate[0])
        raise MeshError(
            f"face {f} {F[f].tolist()} has zero area ({degenerate.size} degenerate faces)"
        )
    angle = np.degrees(smallest_angle(small, mid, large))
    thin = np.flatnonzero(angle < SLIVER_ANGLE_DEGREES)
    if thin.size:
        f = int(thin[np.argmin(angle[thin])])
        log.warning(
            "%d sliver faces with an angle below %g degrees; the smallest is %.3g degrees "
            "(face %d)",
            thin.size,
            SLIVER_ANGLE_DEGREES,
            angle[f],
            f,
        )
    return V, F, L, topo, area


def _weld_hint(V: np.ndarray, F: np.ndarray, lengths: np.ndarray | None) -> str:
    """The advice of the several-components error: weld when vertices coincide."""
    advice = "pass --largest-component (largest_component=True) to keep the largest one"
    # a soup or seam-split mesh falls apart only because its copies of a vertex are separate
    n = 0 if lengths is not None else coincident_vertices(V, F)
    if not n:
        return f"; {advice}"
    return (
        f", and {n} of its {len(V)} vertices coincide with another vertex (a triangle soup, or "
        f"vertices duplicated along seams): pass --weld (weld=True) to merge them, or {advice}"
    )


def face_components(F: np.ndarray, n_vertices: int) -> tuple[int, np.ndarray]:
    """Connected components of faces (sharing a vertex counts as connected).

    Components are numbered in the order of their first face; an unreferenced vertex counts
    as a component of its own.

    Returns
    -------
    n : int
    labels : (m,) int array
        Component label of each face.
    """
    # faces sharing a vertex are joined through their edges: components of the vertex graph
    G = sp.csr_matrix(
        (np.ones(F.size, dtype=bool), (F.ravel(), F[:, [1, 2, 0]].ravel())),
        shape=(n_vertices, n_vertices),
    )
    _, vlabels = connected_components(G, directed=False)
    labels = vlabels[F[:, 0]]
    found, first = np.unique(labels, return_index=True)
    rank = np.empty(int(vlabels.max()) + 1, dtype=np.int64)
    rank[found[np.argsort(first)]] = np.arange(len(found))
    used = np.zeros(n_vertices, dtype=bool)
    used[F.ravel()] = True
    return len(found) + int(n_vertices - used.sum()), rank[labels]


def nonmanifold_vertices(F: np.ndarray, topo: EdgeTopology) -> np.ndarray:
    """Vertices whose incident faces do not form a single fan (a disk or a half-disk).

    Corners at the same vertex are joined when their faces share an edge through that vertex;
    a manifold vertex has all its corners in one group.
    """
    m = len(F)
    interior = np.flatnonzero(topo.edge_face_count == 2)
    lo = topo.edges[interior, 0]
    ends = []
    for side in (0, 1):
        f = topo.edge_faces[interior, side]
        c = topo.edge_corners[interior, side]
        # the edge's ends are the two corners after the one opposite it
        a, b = (c + 1) % 3, (c + 2) % 3
        lo_at_a = F[f, a] == lo
        ends.append((3 * f + np.where(lo_at_a, a, b), 3 * f + np.where(lo_at_a, b, a)))
    rows = np.concatenate(ends[0])
    cols = np.concatenate(ends[1])
    G = sp.coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(3 * m, 3 * m))
    ncomp, labels = connected_components(G, directed=False)
    # corner groups never mix vertices: count the groups of each vertex
    group_vertex = np.empty(ncomp, dtype=np.int64)
    group_vertex[labels] = F.ravel()
    fans = np.bincount(group_vertex, minlength=F.max() + 1)
    return np.flatnonzero(fans > 1)


def _one_fan_each(F: np.ndarray, topo: EdgeTopology) -> bool:
    """Whether every vertex has a single fan, decided cheaply for consistently wound meshes.

    ``False`` means "not shown": :func:`nonmanifold_vertices` then decides and names the
    vertex. Expects an edge-manifold mesh whose vertices are all referenced.

    With a consistent winding, stepping from a corner across the outgoing edge of its face to
    the next face's corner at the same vertex walks each fan in order: an interior fan is a
    cycle of this step, a boundary fan a chain from the corner after a boundary edge to the
    corner before one. A vertex with at most one chain gets it closed into a cycle; then the
    fans are the cycles, and each vertex has one fan iff there are as many cycles as vertices.
    Cycles are counted by their smallest corner, found by pointer doubling in
    ``log2(largest valence)`` rounds, instead of connected components of the corner graph.
    """
    m = len(F)
    corners = F.ravel()
    interior = topo.edge_face_count == 2
    e = slice(None) if interior.all() else np.flatnonzero(interior)
    s0 = 3 * topo.edge_faces[e, 0] + topo.edge_corners[e, 0]
    s1 = 3 * topo.edge_faces[e, 1] + topo.edge_corners[e, 1]
    # slot 3f + k is the edge opposite corner k, directed from corner k + 1 to corner k + 2;
    # by the same offsets, corner i leaves along slot i + 2 and is entered along slot i + 1
    to_start = np.array([1, 1, -2])
    to_end = np.array([2, -1, -1])
    lo = topo.edges[e, 0]
    d0 = corners[s0 + to_start[topo.edge_corners[e, 0]]] == lo
    if (d0 == (corners[s1 + to_start[topo.edge_corners[e, 1]]] == lo)).any():
        return False  # an edge runs the same way in both its faces
    twin = np.full(3 * m, -1, dtype=np.int64)
    twin[s0], twin[s1] = s1, s0
    x = np.arange(3 * m)
    end_of = (x.reshape(m, 3) + to_end).ravel()  # also the slot that leaves a corner
    out_twin = twin[end_of]
    tail = out_twin < 0
    head = twin[(x.reshape(m, 3) + to_start).ravel()] < 0
    valence = np.bincount(corners)
    nv = len(valence)
    if np.bincount(corners[tail], minlength=nv).max(initial=0) > 1:
        return False  # a vertex with two boundary fans
    # the neighbour's slot across ends at the same vertex: that end is the next corner
    step = end_of[out_twin]
    head_of = np.zeros(nv, dtype=np.int64)
    head_of[corners[head]] = x[head]
    step[tail] = head_of[corners[tail]]
    valence = int(valence.max())
    label = x
    while valence > 1:
        label = np.minimum(label, label[step])
        step = step[step]
        valence = (valence + 1) // 2
    return int(np.count_nonzero(label == x)) == nv


def mesh_info(
    F: np.ndarray,
    L: np.ndarray,
    topo: EdgeTopology | None = None,
    components: int | None = None,
    *,
    area: np.ndarray | None = None,
) -> MeshInfo:
    """Counts and topological invariants of a validated mesh.

    Parameters
    ----------
    F : (m, 3) int array
        Faces of a validated mesh.
    L : (m, 3) array
        Edge lengths (from :func:`~descriptors.mesh.measure.edge_lengths` or intrinsic).
    topo : EdgeTopology, optional
        Edges of ``F``, when already computed.
    components : int, optional
        Number of connected components, when already known (1 after :func:`validate_mesh`).
    area : (m,) array, optional
        Face areas from ``L`` (:func:`~descriptors.mesh.measure.face_areas_from_lengths`), when
        already computed.
    """
    if topo is None:
        topo = edge_topology(F)
    nv = int(F.max()) + 1
    ncomp = face_components(F, nv)[0] if components is None else components
    loops = boundary_loops(topo, nv)
    n_loops = int(loops.max()) + 1 if loops.size and loops.max() >= 0 else 0
    chi = nv - len(topo.edges) + len(F)
    orientable, _ = orientation(F, topo)
    # rank of H^1(M; Z2) of a connected surface: 2 - chi closed, 1 - chi with boundary
    beta = 2 - chi if n_loops == 0 else 1 - chi
    genus = (2 - chi - n_loops) // 2 if orientable and ncomp == 1 else None
    return MeshInfo(
        vertices=nv,
        faces=len(F),
        components=ncomp,
        boundary_loops=n_loops,
        euler_characteristic=int(chi),
        orientable=bool(orientable),
        genus=genus,
        beta=int(beta),
        area=float((face_areas_from_lengths(L) if area is None else area).sum()),
    )
