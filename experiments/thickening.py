"""The deformation cases: a shape, a bump that thickens one of its handles, the handle's loops.

A sequence of frames thickens one handle of a shape by a normal offset weighted by a smooth bump
around a point of the handle's tube. Only vertex positions change, so every frame has the same
connectivity.

Which loop is the "tunnel loop"
-------------------------------
On a handle, the *tube loop* (meridian) goes around the tube and links its core; the *along loop*
(longitude, the tunnel loop of Dey et al.) goes along the handle, around the tunnel. The paper's
"sign flips across the tunnel loop" (the paper §4.1.3) means the cut along the longitude is
active, i.e. a section changes sign once around the tube: holonomy −1 along the tube loop. Such
sections must oscillate around the tube, with energy ~ 1/(4 r²) for tube radius r, so their
eigenvalues should respond to thickening. Every :class:`Case` carries both loops of its
thickened handle, found by geometry (waypoint loops on the synthetic shapes; on the kitten the
shortest generator loop wraps the tail and the other runs along it).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import igl
import numpy as np
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.mesh.measure import edge_graph
from descriptors.surfaces.genus_surface import genus_surface
from experiments.data import MESHES

KITTEN = MESHES / "kitten.off"


def bump_weights(V: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    """Smooth compactly supported bump ``(1 − (d/radius)²)³`` (C², zero for d ≥ radius).

    Parameters
    ----------
    V : (n, 3) array
    center : (3,) array
    radius : float

    Returns
    -------
    (n,) array in [0, 1]
    """
    d2 = np.sum((np.asarray(V) - np.asarray(center)) ** 2, axis=1) / radius**2
    return np.clip(1.0 - d2, 0.0, None) ** 3


def thickening_frames(
    V: np.ndarray, F: np.ndarray, center: np.ndarray, radius: float, amount: float, n_frames: int
) -> list[np.ndarray]:
    """Vertex positions of a thickening sequence (frame 1 = ``V``).

    Frame t (1-based) moves every vertex along the frame-1 vertex normal by
    ``amount · (t − 1)/(n_frames − 1) · bump(x)``.

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
    center : (3,) array
        Centre of the bump.
    radius : float
        Support radius of the bump.
    amount : float
        Largest normal offset (reached at the last frame, at the bump's centre).
    n_frames : int

    Returns
    -------
    list of (n, 3) arrays
    """
    if n_frames < 2:
        raise ValueError(f"need at least 2 frames, got {n_frames}")
    N = igl.per_vertex_normals(V, F)
    w = bump_weights(V, center, radius)
    return [V + (amount * t / (n_frames - 1)) * w[:, None] * N for t in range(n_frames)]


def waypoint_loop(V: np.ndarray, F: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Closed vertex loop through the vertices nearest to ``points``, joined by shortest paths.

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
    points : (p, 3) array
        Waypoints in loop order (the last is joined back to the first).

    Returns
    -------
    (q,) int array
        Closed vertex walk (consecutive vertices share an edge; first vertex not repeated).
    """
    _, idx = cKDTree(V).query(np.asarray(points, dtype=float))
    idx = np.asarray(idx, dtype=np.int64)
    keep = np.r_[True, idx[1:] != idx[:-1]]
    idx = idx[keep]
    if len(idx) > 1 and idx[0] == idx[-1]:
        idx = idx[:-1]
    if len(idx) < 3:
        raise ValueError("a waypoint loop needs at least 3 distinct nearest vertices")
    G = edge_graph(V, F)
    _, pred = dijkstra(G, directed=False, indices=idx, return_predecessors=True)
    walk: list[int] = []
    for a in range(len(idx)):
        src, dst = a, idx[(a + 1) % len(idx)]
        path = [int(dst)]
        while path[-1] != idx[src]:
            p = pred[src, path[-1]]
            if p < 0:
                raise ValueError("waypoints lie on different components")
            path.append(int(p))
        walk.extend(path[::-1][:-1])  # from idx[src] up to, not including, dst
    return np.asarray(walk, dtype=np.int64)


def transfer_loop(
    V0: np.ndarray, loop: np.ndarray, V1: np.ndarray, F1: np.ndarray, stride: int = 3
) -> np.ndarray:
    """Transfer a vertex loop of one mesh to another mesh of the same surface.

    Every ``stride``-th vertex of ``loop`` is mapped to the nearest vertex of ``V1``; consecutive
    images are joined by shortest paths on ``(V1, F1)``.
    """
    loop = np.asarray(loop)
    pts = V0[loop[:: max(1, stride)]]
    return waypoint_loop(V1, F1, pts)


def circle_points(center, u, v, radius: float, n: int = 24) -> np.ndarray:
    """``n`` points of the circle ``center + radius (cos φ u + sin φ v)``."""
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.asarray(center, float)[None] + radius * (
        np.cos(phi)[:, None] * np.asarray(u, float) + np.sin(phi)[:, None] * np.asarray(v, float)
    )


@dataclass(frozen=True)
class Case:
    """A shape, the bump that thickens one handle, and the handle's reference loops."""

    name: str
    V: np.ndarray = field(repr=False)
    F: np.ndarray = field(repr=False)
    center: np.ndarray
    radius: float
    amount: float
    tube_loop: np.ndarray = field(repr=False)
    along_loop: np.ndarray = field(repr=False)
    description: str = ""
    up: str = "z"  # display only: the up axis of the renderings


def genus_case(genus: int, resolution: int) -> Case:
    """Thicken the last handle of :func:`descriptors.surfaces.genus_surface.genus_surface` at its
    outer side.

    The handle is the torus of core radius 1 and tube radius 0.35 centred at
    ``x = (genus − 1)·0.9``; the bump (radius 0.8, amplitude 0.15) is centred on the core circle
    at its outermost point ``(c + 1, 0, 0)``, inside the tube, so on the surface (0.35 away) the
    largest offset is 0.15·(1 − (0.35/0.8)²)³ ≈ 0.08, about 23 % of the tube radius.
    """
    V, F = genus_surface(genus, resolution)
    c = (genus - 1) * 0.9
    R, r = 1.0, 0.35
    center = np.array([c + R, 0.0, 0.0])
    tube = waypoint_loop(V, F, circle_points(center, [1, 0, 0], [0, 0, 1], r, 24))
    along = waypoint_loop(V, F, circle_points([c, 0, r], [1, 0, 0], [0, 1, 0], R, 32))
    reach = 0.15 * bump_weights(V, center, 0.8).max()
    return Case(
        f"genus{genus}",
        V,
        F,
        center,
        0.8,
        0.15,
        tube,
        along,
        f"genus_surface({genus}, {resolution}): bump of radius 0.8 centred at "
        f"({c + R:.2f}, 0, 0) on the core circle of the last handle (tube radius 0.35); "
        f"largest normal offset on the surface {reach:.3f} at the last frame",
    )


def kitten_case(path: str | os.PathLike = KITTEN) -> Case:
    """Thicken the kitten's tail.

    The kitten is genus 1; its tail joins the body at both ends and forms the handle. The region
    is chosen by geometry: the shortest tree–cotree generator loop wraps around the tail (0.6
    long vs 1.8 for the other, which runs along the tail through the body); the bump is centred
    at that loop's centroid with radius 2.5 times its mean radius, and the largest normal offset
    is half its mean radius (less on the surface, which lies about one mean radius from the
    centre).
    """
    V, F = load_mesh(path)
    problem = prepare(V, F)
    loops = [g.vertices for g in problem.generators.generators if g.kind == "loop"]
    lengths = [float(np.linalg.norm(V[lp] - V[np.roll(lp, -1)], axis=1).sum()) for lp in loops]
    order = np.argsort(lengths)
    tube, along = loops[order[0]], loops[order[1]]
    center = V[tube].mean(axis=0)
    rho = float(np.linalg.norm(V[tube] - center, axis=1).mean())
    reach = 0.5 * rho * bump_weights(problem.V, center, 2.5 * rho).max()
    return Case(
        "kitten",
        problem.V,
        problem.F,
        center,
        2.5 * rho,
        0.5 * rho,
        np.asarray(tube),
        np.asarray(along),
        f"kitten.off: bump of radius {2.5 * rho:.3f} centred at the centroid "
        f"({center[0]:.3f}, {center[1]:.3f}, {center[2]:.3f}) of the shortest generator "
        f"loop (length {lengths[order[0]]:.3f}, around the tail, mean radius {rho:.3f}); "
        f"largest normal offset on the surface {reach:.3f} at the last frame",
        up="y",
    )
