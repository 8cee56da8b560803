"""Topology changes of the robustness benchmark: closing a handle and opening a tunnel.

:func:`close_handle` cuts a band around a short non-separating loop and caps both holes
(genus − 1, β − 2); :func:`open_tunnel` removes two disks and joins them with a tube arching
over the surface (genus + 1, β + 2). :func:`experiments.transforms.topology` picks one by the
genus; the helpers they share with the other transformations live in
:mod:`experiments.mesh_edits`.
"""

from __future__ import annotations

import igl
import numpy as np
from scipy.sparse.csgraph import dijkstra

from descriptors.mesh.measure import edge_graph
from experiments.mesh_edits import (
    ATTEMPTS,
    TransformError,
    boundary_edges,
    boundary_loops,
    check_strength,
    compact,
    disk_faces,
    hole_radius,
    hop_graph,
    mean_edge_length,
    mesh_arrays,
    oriented,
    valid_problem,
    vertex_normals,
)


def _near(G, centers, border, limit) -> bool:
    """Whether a boundary vertex is within graph distance ``limit`` of a centre."""
    d = dijkstra(G, indices=centers, limit=limit)
    return bool(np.isfinite(d[:, border]).any())


def _simple_cycle(vertices: np.ndarray) -> np.ndarray | None:
    """The simple cycle of a closed vertex walk with back-and-forth tails, or None."""
    seq = list(map(int, vertices))
    changed = True
    while changed and len(seq) > 2:
        changed = False
        n = len(seq)
        for i in range(n):
            if seq[(i - 1) % n] == seq[(i + 1) % n]:
                # a spike x, y, x: drop y and the repeated x
                drop = {i, (i + 1) % n}
                seq = [v for j, v in enumerate(seq) if j not in drop]
                changed = True
                break
    if len(seq) < 3 or len(set(seq)) != len(seq):
        return None
    return np.asarray(seq, dtype=np.int64)


def _cap(V: np.ndarray, F: np.ndarray, loop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Close one boundary loop by a ring of new vertices halfway to its centroid and a fan."""
    n = len(V)
    c = V[loop].mean(axis=0)
    ring = 0.5 * (V[loop] + c)
    m = len(loop)
    a, b = np.asarray(loop, dtype=np.int64), np.roll(loop, -1).astype(np.int64)
    ra = n + np.arange(m)
    rb = np.roll(ra, -1)
    c_idx = np.full(m, n + m)
    # the loop runs along its faces' half-edges (a, b): the cap uses (b, a); per loop edge
    # three triangles, in this order
    faces = np.stack([np.column_stack(t) for t in ((b, a, ra), (b, ra, rb), (rb, ra, c_idx))], 1)
    return np.vstack([V, ring, c]), np.vstack([F, faces.reshape(-1, 3)])


def close_handle(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Cut a handle along a short non-separating loop and cap both holes (genus − 1).

    The candidate loops are the tree–cotree generator loops of
    :func:`descriptors.topology.generators.tree_cotree` (shortest-path variant) with their tails
    removed,
    shortest first (on a surface with boundary: the loops of the surface with its boundary
    capped that stay off the caps). The faces touching the vertices within ``strength`` rings
    of the loop (ring 1: the loop itself) are removed and the two new boundary loops are
    capped (:func:`_cap`). The first loop whose result is a valid mesh of genus one less, with
    the old boundary loops untouched, is used; where no loop works at that width (a thin
    handle: the band would swallow it), the band is narrowed one ring at a time.

    ``F``: Orientable, genus ≥ 1. ``strength``: Width of the removed band in vertex rings (at most).
    ``rng``: Unused (the shortest working loop is deterministic). Raises
    :class:`~experiments.mesh_edits.TransformError` genus 0, or no loop gives a valid result.
    """
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    F = oriented(F)
    problem = valid_problem(V, F)
    info = problem.info
    if not info.genus:
        raise TransformError("close_handle needs an orientable surface of genus >= 1")
    if info.boundary_loops:
        # generators of a surface with boundary are boundary-to-boundary paths: take the loops
        # of the surface with its boundary capped, those that stay off the caps
        Vc, Fc = V, F
        for lp in boundary_loops(F):
            Vc, Fc = _cap(Vc, Fc, lp)
        problem = valid_problem(Vc, Fc)
    cycles = []
    for g in problem.generators.generators:
        if g.kind != "loop":
            continue
        cyc = _simple_cycle(g.vertices)
        if cyc is not None and cyc.max() < len(V):
            length = np.linalg.norm(V[cyc] - V[np.roll(cyc, -1)], axis=1).sum()
            cycles.append((length, cyc))
    cycles.sort(key=lambda x: x[0])
    H = hop_graph(F, len(V))
    tries = [(width, cyc) for width in range(s, 0, -1) for _, cyc in cycles]
    for width, cyc in tries:
        hops = dijkstra(H, indices=cyc, limit=width - 0.5, min_only=True, unweighted=True)
        band = np.isfinite(hops)
        keep = ~band[F].any(axis=1)
        W, G = compact(V, F[keep])
        loops = _new_loops(F, keep, boundary_loops(G))
        if len(loops) != 2:
            continue
        for lp in loops:
            W, G = _cap(W, G, lp)
        try:
            out = valid_problem(W, G).info
        except TransformError:
            continue
        if out.genus == info.genus - 1 and out.boundary_loops == info.boundary_loops:
            return W, G
    raise TransformError("no generator loop could be cut and capped into a valid mesh")


def _new_loops(F, keep, loops) -> list[np.ndarray]:
    """The loops of the compacted mesh that did not exist before the faces were removed."""
    used = np.unique(F[keep])
    old_border = set(np.unique(boundary_edges(F)).tolist())
    return [lp for lp in loops if not set(used[lp].tolist()) <= old_border]


def _arc_params(P: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / seg.sum()


def _sample_loop(P: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Points at arc-length fractions ``theta`` along the closed polygon ``P``."""
    tp = np.append(_arc_params(P), 1.0)
    Q = np.vstack([P, P[:1]])
    return np.column_stack([np.interp(theta, tp, Q[:, j]) for j in range(3)])


def _zipper(lower: np.ndarray, tl: np.ndarray, upper: np.ndarray, tu: np.ndarray) -> list:
    """Triangles between two rings of the same direction, lower ring's edges forward."""
    faces, i, j = [], 0, 0
    nl, nu = len(lower), len(upper)
    tl = np.append(tl, 1.0)
    tu = np.append(tu, 1.0)
    while i < nl or j < nu:
        if j >= nu or (i < nl and tl[i + 1] <= tu[j + 1]):
            faces.append((lower[i % nl], lower[(i + 1) % nl], upper[j % nu]))
            i += 1
        else:
            faces.append((lower[i % nl], upper[(j + 1) % nu], upper[j % nu]))
            j += 1
    return faces


def open_tunnel(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Remove two small disks and join their boundaries by a tube (genus + 1).

    The disks (radius as in :func:`holes`) are centred at a random vertex ``p`` and at the
    vertex ``q`` whose graph distance from it is closest to ``(0.15 + 0.05 × strength) √area``
    (at least ``3 r + strength × h``, ``r`` the disk radius, ``h`` the mean edge length).
    The tube is a half-circle arch from ``p`` to ``q`` over the surface (its height the half
    distance plus two disk radii), with rings about one mean edge length apart; the rings
    interpolate the two boundary loops' shapes, matched with the least twist.

    ``F``: Orientable. ``rng``: Chooses ``p`` (re-drawn until the result is valid). Raises
    :class:`~experiments.mesh_edits.TransformError` no valid tunnel in :data:`ATTEMPTS` draws.
    """
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    F = oriented(F)
    info = valid_problem(V, F).info
    if info.genus is None:
        raise TransformError("open_tunnel needs an orientable surface")
    G = edge_graph(V, F)
    r = hole_radius(V, F)
    h = mean_edge_length(V, F)
    area = float(igl.doublearea(V, F).sum() / 2)
    # the disks at least a radius apart on small meshes, where the radius is 1.5 h
    target = max((0.15 + 0.05 * s) * np.sqrt(area), 3 * r + s * h)
    N = vertex_normals(V, F)
    border = np.unique(boundary_edges(F))
    for _ in range(ATTEMPTS):
        p = int(rng.integers(len(V)))
        dp = dijkstra(G, indices=p)
        q = int(np.argmin(np.abs(np.where(np.isfinite(dp), dp, np.inf) - target)))
        if dp[q] < 3 * r:
            continue
        if len(border) and _near(G, np.array([p, q]), border, 2 * r):
            continue
        fa, _ = disk_faces(V, F, G, p, r)
        fb, _ = disk_faces(V, F, G, q, r)
        if np.intersect1d(fa, fb).size:
            continue
        keep = np.setdiff1d(np.arange(len(F)), np.concatenate([fa, fb]))
        W, H = compact(V, F[keep])
        new = _new_loops(F, keep, boundary_loops(H))
        if len(new) != 2:
            continue
        # which loop surrounds p
        da = [np.linalg.norm(W[lp].mean(axis=0) - V[p]) for lp in new]
        A_loop, B_loop = (new[0], new[1]) if da[0] <= da[1] else (new[1], new[0])
        try:
            W2, H2 = _tube(W, H, A_loop, B_loop, V[p], V[q], N[p] + N[q], r, h)
            out = valid_problem(W2, H2).info
        except (TransformError, np.linalg.LinAlgError):
            continue
        if out.genus == info.genus + 1 and out.boundary_loops == info.boundary_loops:
            return W2, H2
    raise TransformError(f"no valid tunnel in {ATTEMPTS} draws")


def _tube(W, H, A_loop, B_loop, p, q, n, r, h) -> tuple[np.ndarray, np.ndarray]:
    """Faces and vertices of the arch joining boundary loops ``A_loop`` (at p) and ``B_loop``."""
    chord = q - p
    L = float(np.linalg.norm(chord))
    d = chord / L
    z = n - (n @ d) * d
    if np.linalg.norm(z) < 1e-9:
        z = np.cross(d, [1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.cross(d, [0.0, 1.0, 0.0])
    z /= np.linalg.norm(z)
    e = np.cross(z, d)
    # A runs forward against its boundary half-edges, B along them (see the module's notes)
    A = A_loop[::-1]
    B0 = B_loop
    PA = W[A]
    tA = _arc_params(PA)
    nring = max(len(A_loop), len(B_loop))
    theta = np.arange(nring) / nring
    offA = _sample_loop(PA, theta) - p
    xa = np.column_stack([offA @ d, offA @ e])
    # B's start: the cyclic shift with the least twist (d-component mirrored across the arch)
    best = None
    for shift in range(len(B0)):
        Bs = np.roll(B0, -shift)
        offB = _sample_loop(W[Bs], theta) - q
        xb = np.column_stack([-(offB @ d), offB @ e])
        cost = float(((xa - xb) ** 2).sum())
        if best is None or cost < best[0]:
            best = (cost, Bs, xb)
    _, B, xb = best
    tB = _arc_params(W[B])
    height = L / 2 + 2 * r
    length = np.pi * (L / 2 + height) / 2
    rings = int(np.clip(round(length / h), 3, 80))
    verts, faces = [W], []
    nV = len(W)
    prev, tprev = A, tA
    for j in range(1, rings + 1):
        t = j / (rings + 1)
        C = p + chord / 2 - (L / 2) * d * np.cos(np.pi * t) + height * z * np.sin(np.pi * t)
        Nt = d * np.cos(np.pi * t) - z * np.sin(np.pi * t)
        x = (1 - t) * xa + t * xb
        P = C + x[:, :1] * Nt + x[:, 1:] * e
        idx = nV + np.arange(nring)
        nV += nring
        verts.append(P)
        faces += _zipper(prev, tprev, idx, theta)
        prev, tprev = idx, theta
    faces += _zipper(prev, tprev, B, tB)
    return np.vstack(verts), np.vstack([H, np.asarray(faces, dtype=np.int64)])
