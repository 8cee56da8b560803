"""Shape transformations of the robustness benchmark (SHREC 2010 robust-retrieval protocol).

Every transformation is a function ``f(V, F, strength, rng) -> (V, F)``: plain arrays in and
out, ``strength`` an integer in ``1..5`` (larger is stronger), ``rng`` a
``numpy.random.Generator`` that makes the result reproducible. The output is a valid manifold
mesh (one component, no unreferenced vertices) that :func:`descriptors.bundles.problem.prepare`
accepts; a transformation that cannot produce one raises :class:`TransformError`.

Transformations (:data:`TRANSFORMS`)
------------------------------------
``isometry``
    Near-isometric bending: libigl ARAP with two handle regions (the 4 % of vertices at each
    end of the principal axis); one is held, the other is rotated rigidly about the held
    one's centroid by ``12° × strength``, and ARAP moves the rest.
``remesh``
    Midpoint subdivision, a tangential jitter and edge-collapse decimation
    (:func:`descriptors.surfaces.perturbations.remesh`) to ``REMESH_FRACTIONS[strength - 1]`` of
    the face count: strength 1 keeps the count with new connectivity, 5 keeps 30 % of the faces.
``noise``
    Gaussian displacement along the vertex normals, σ = ``0.1 × strength`` mean edge lengths
    (:func:`descriptors.surfaces.perturbations.add_noise`).
``shot_noise``
    ``0.4 % × strength`` of the vertices (at least one) pushed out along their normal by
    ``SHOT_AMPLITUDE`` = 4 mean edge lengths.
``scale``
    Scaling about the origin by ``SCALE_FACTORS[strength - 1]`` (from 1/4 to 5.7); the
    descriptors are area-normalized, so this one measures how invariant they are in practice.
``local_scale``
    Scaling of a geodesic neighbourhood (radius 0.25 × the bounding-box diagonal, graph
    distance) about a random vertex by ``1 + 0.15 × strength``, with a smooth (C¹) fall-off.
``holes``
    ``strength`` small holes: the faces touching the vertices within a geodesic radius
    ``max(0.05 √area, 1.5 h)`` of a random centre are removed (``h`` the mean edge length),
    the holes at least 3 radii from each other and from an existing boundary. The new
    boundary loops change β (β = 2g + b − 1 for b ≥ 1 loops): ``strength − 1`` more on a
    closed surface, ``strength`` more on one with boundary. The index solves Neumann problems
    on every boundary.
``topology``
    On a surface of genus ≥ 1 a handle is closed (genus − 1, β − 2): the faces touching a band
    of ``strength`` vertex rings (fewer on a handle too thin for it) around the shortest
    tree–cotree generator loop that works are removed, and both holes are capped. On a genus-0
    surface a tunnel is opened (genus + 1, β + 2): two disks are removed and joined by a tube
    arching over the surface; the disks' geodesic distance grows with the strength.
"""

from __future__ import annotations

from collections.abc import Callable

import igl
import numpy as np
from scipy.sparse.csgraph import dijkstra

from descriptors.mesh.measure import edge_graph
from descriptors.surfaces.perturbations import add_noise, axis_rotation
from descriptors.surfaces.perturbations import remesh as subdivide_and_decimate
from experiments.mesh_edits import (
    ATTEMPTS,
    STRENGTHS,
    TransformError,
    boundary_edges,
    check_strength,
    compact,
    disk_faces,
    hole_radius,
    mean_edge_length,
    mesh_arrays,
    oriented,
    valid_problem,
    vertex_normals,
)
from experiments.surgery import close_handle, open_tunnel

TRANSFORMS = (
    "isometry",
    "remesh",
    "noise",
    "shot_noise",
    "scale",
    "local_scale",
    "holes",
    "topology",
)

BEND_DEGREES = 12.0
HANDLE_FRACTION = 0.04
REMESH_FRACTIONS = (1.0, 0.8, 0.6, 0.45, 0.3)
NOISE_SIGMA = 0.1
SHOT_FRACTION = 0.004
SHOT_AMPLITUDE = 4.0
SCALE_FACTORS = tuple(2.0 ** (s / 2 if s % 2 else -s / 2) for s in STRENGTHS)
LOCAL_RADIUS = 0.25
LOCAL_GAIN = 0.15


# ---------------------------------------------------------------------------------------------
# Geometry-only transformations
# ---------------------------------------------------------------------------------------------


def isometry(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Near-isometric bending by libigl ARAP with two handle regions.

    ``strength``: 1..5: the far handle turns by ``BEND_DEGREES × strength`` about the held handle's
    centroid. ``rng``: Chooses the end of the principal axis that moves and the sense of the bend.
    Returns: Bent positions, the same faces.
    """
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    c = V.mean(axis=0)
    _, _, vt = np.linalg.svd(V - c, full_matrices=False)
    a, bend_axis = vt[0], vt[1] if rng.random() < 0.5 else -vt[1]
    t = (V - c) @ a
    if rng.random() < 0.5:
        t = -t
    lo, hi = np.quantile(t, [HANDLE_FRACTION, 1 - HANDLE_FRACTION])
    fixed, moved = np.flatnonzero(t <= lo), np.flatnonzero(t >= hi)
    angle = np.deg2rad(BEND_DEGREES * s)
    pivot = V[fixed].mean(axis=0)
    # initial guess: each vertex turned by a share of the angle growing along the axis
    w = np.clip((t - lo) / (hi - lo), 0.0, 1.0)
    U0 = np.empty_like(V)
    for i in range(len(V)):
        R = axis_rotation(bend_axis, angle * w[i])
        U0[i] = pivot + R @ (V[i] - pivot)
    R = axis_rotation(bend_axis, angle)
    b = np.concatenate([fixed, moved]).astype(np.int64)
    bc = np.vstack([V[fixed], pivot + (V[moved] - pivot) @ R.T])
    data = igl.ARAPData()
    data.max_iter = 20
    igl.arap_precomputation(V, F, 3, b.astype(np.int32), data)
    U = np.asarray(igl.arap_solve(bc, data, U0), dtype=np.float64)
    if not np.all(np.isfinite(U)):
        raise TransformError("ARAP returned non-finite positions")
    return np.ascontiguousarray(U), F.copy()


def remesh(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Subdivide, jitter and decimate to ``REMESH_FRACTIONS[strength - 1]`` of the faces.

    Returns: A new triangulation of the same surface (same Euler characteristic).
    """
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    target = max(int(round(REMESH_FRACTIONS[s - 1] * len(F))), 20)
    try:
        return subdivide_and_decimate(V, F, seed=int(rng.integers(2**31)), target_faces=target)
    except ValueError as exc:
        raise TransformError(str(exc)) from exc


def noise(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian noise along the normals, σ = ``NOISE_SIGMA × strength`` mean edge lengths."""
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    return add_noise(V, F, NOISE_SIGMA * s, seed=int(rng.integers(2**31))), F.copy()


def shot_noise(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Spikes: ``SHOT_FRACTION × strength`` of the vertices pushed out along their normals.

    Returns: Each chosen vertex moved by ``SHOT_AMPLITUDE`` mean edge lengths.
    """
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    count = max(1, int(round(SHOT_FRACTION * s * len(V))))
    idx = rng.choice(len(V), size=count, replace=False)
    out = V.copy()
    out[idx] += SHOT_AMPLITUDE * mean_edge_length(V, F) * vertex_normals(V, F)[idx]
    return out, F.copy()


def scale(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Scaling about the origin by ``SCALE_FACTORS[strength - 1]``.

    ``rng``: Unused (the factor is fixed by the strength).
    """
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    return V * SCALE_FACTORS[s - 1], F.copy()


def local_scale(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Scale a geodesic neighbourhood of a random vertex by ``1 + LOCAL_GAIN × strength``.

    The factor falls off smoothly with the graph distance ``d`` from the centre:
    ``x ↦ c + (x − c)(1 + (σ − 1) w)``, ``w = (1 − (d/r)²)²`` inside radius ``r``.

    ``rng``: Chooses the centre.
    """
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    r = LOCAL_RADIUS * float(np.linalg.norm(np.ptp(V, axis=0)))
    center = int(rng.integers(len(V)))
    d = dijkstra(edge_graph(V, F), indices=center, limit=r)
    u = np.where(np.isfinite(d), d / r, 1.0)
    w = np.clip(1 - u**2, 0, None) ** 2
    sigma = 1.0 + LOCAL_GAIN * s
    c = V[center]
    return c + (V - c) * (1 + (sigma - 1) * w)[:, None], F.copy()


# ---------------------------------------------------------------------------------------------
# Holes (the topology changes are in experiments.surgery)
# ---------------------------------------------------------------------------------------------


def holes(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Cut ``strength`` small disks out of the surface.

    ``strength``: Number of holes. ``rng``: Chooses the centres (re-drawn until the holes are apart
    and the mesh stays manifold). Returns: ``strength`` more boundary loops than the input. Raises
    :class:`~experiments.mesh_edits.TransformError` no valid set of centres in :data:`ATTEMPTS`
    draws.
    """
    s = check_strength(strength)
    V, F = mesh_arrays(V, F)
    F = oriented(F)
    before = valid_problem(V, F).info
    G = edge_graph(V, F)
    r = hole_radius(V, F)
    border = np.unique(boundary_edges(F))
    for _ in range(ATTEMPTS):
        centers = rng.choice(len(V), size=s, replace=False)
        # apart from each other and from the boundary: 3 radii from every other disk centre
        dc = dijkstra(G, indices=centers, limit=3 * r)
        if np.isfinite(dc[:, centers]).sum() > s:
            continue
        if len(border) and np.isfinite(dc[:, border]).any():
            continue
        remove = np.concatenate([disk_faces(V, F, G, int(c), r)[0] for c in centers])
        keep = np.setdiff1d(np.arange(len(F)), remove)
        W, H = compact(V, F[keep])
        try:
            info = valid_problem(W, H).info
        except TransformError:
            continue
        if info.boundary_loops == before.boundary_loops + s and info.genus == before.genus:
            return W, H
    raise TransformError(f"no valid placement of {s} holes in {ATTEMPTS} draws")


def topology(
    V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Change the genus: close a handle (genus ≥ 1) or open a tunnel (genus 0).

    Returns: β changed by ∓2.
    """
    info = valid_problem(*mesh_arrays(V, F)).info
    if info.genus:
        return close_handle(V, F, strength, rng)
    return open_tunnel(V, F, strength, rng)


TRANSFORM_FUNCTIONS: dict[str, Callable] = {
    "isometry": isometry,
    "remesh": remesh,
    "noise": noise,
    "shot_noise": shot_noise,
    "scale": scale,
    "local_scale": local_scale,
    "holes": holes,
    "topology": topology,
}


def apply(
    name: str, V: np.ndarray, F: np.ndarray, strength: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Apply the transformation ``name`` (one of :data:`TRANSFORMS`)."""
    if name not in TRANSFORM_FUNCTIONS:
        raise ValueError(f"unknown transformation {name!r}; choose from {', '.join(TRANSFORMS)}")
    return TRANSFORM_FUNCTIONS[name](V, F, strength, rng)
