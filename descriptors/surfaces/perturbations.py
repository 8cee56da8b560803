"""Perturbations of a mesh for retrieval and robustness test sets.

Near-isometric bending, normal noise, independent remeshing, rigid motions and scaling; each is
deterministic given its ``seed`` (randomness only through ``numpy.random.Generator``). The
connectivity perturbations exporters make, a triangle soup and vertices duplicated along a
seam, keep the surface and every position: welding must undo them.
"""

from __future__ import annotations

from collections.abc import Callable

import igl
import numpy as np

__all__ = [
    "bend",
    "add_noise",
    "remesh",
    "rigid_motion",
    "scale",
    "random_rotation",
    "axis_rotation",
    "soup",
    "seam_split",
]


def bend(V: np.ndarray, amount: float, axis: int = 0, normal: int = 2) -> np.ndarray:
    """Near-isometric bending: wrap coordinate ``axis`` around a circle of curvature ``amount``.

    Each point is rotated, in the plane of ``axis`` and ``normal``, about a line parallel to
    the third coordinate axis at distance ``1/amount`` from the centroid, by the angle
    ``amount · (x_axis − centroid_axis)``. The middle layer (``x_normal`` = centroid) keeps its
    length; a layer at height ``s`` is stretched by ``1 − amount·s``, so thin shapes bend almost
    isometrically.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    amount : float
        Curvature of the bend (1/length); 0 leaves the shape unchanged.
    axis, normal : int, optional
        Coordinate along which to bend and the direction towards the bending centre.

    Returns
    -------
    numpy.ndarray
        (n, 3) bent positions.
    """
    if axis == normal:
        raise ValueError("axis and normal must differ")
    V = np.array(V, dtype=float)
    if amount == 0:
        return V
    c = V.mean(axis=0)
    rho = 1.0 / amount
    theta = amount * (V[:, axis] - c[axis])
    dist = rho - (V[:, normal] - c[normal])
    out = V.copy()
    out[:, axis] = c[axis] + dist * np.sin(theta)
    out[:, normal] = c[normal] + rho - dist * np.cos(theta)
    return out


def add_noise(V: np.ndarray, F: np.ndarray, sigma: float, seed: int | None = None) -> np.ndarray:
    """Displace vertices along their normals by Gaussian noise.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    F : numpy.ndarray
        (m, 3) faces.
    sigma : float
        Standard deviation relative to the mean edge length.
    seed : int, optional
        Seed of the ``numpy.random.Generator``.

    Returns
    -------
    numpy.ndarray
        (n, 3) noisy positions.
    """
    V = np.asarray(V, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    rng = np.random.default_rng(seed)
    N = igl.per_vertex_normals(V, F)
    h = igl.edge_lengths(V, F).mean()
    return V + (sigma * h * rng.standard_normal(len(V)))[:, None] * N


def remesh(
    V: np.ndarray,
    F: np.ndarray,
    seed: int | None = None,
    jitter: float = 0.25,
    target_faces: int | None = None,
    project: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Independent remeshing: midpoint upsample, tangential jitter, edge-collapse decimation.

    The upsampled mesh lies on the input surface; a random tangential jitter (so the shortest
    edge order, and with it the collapse sequence, depends on ``seed``) is followed by libigl's
    shortest-edge collapse with link-condition checks, which keeps the mesh manifold and the
    topology unchanged. The result has different connectivity and roughly the input face count.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    F : numpy.ndarray
        (m, 3) faces of a manifold mesh.
    seed : int, optional
        Seed of the ``numpy.random.Generator``.
    jitter : float, optional
        Tangential jitter relative to the mean edge length of the upsampled mesh.
    target_faces : int, optional
        Face count after decimation (default: the input face count).
    project : callable, optional
        Maps (k, 3) points onto the exact surface (e.g. normalization for the unit sphere);
        applied to the output vertices.

    Returns
    -------
    V2 : numpy.ndarray
        (n2, 3) positions.
    F2 : numpy.ndarray
        (m2, 3) int64 faces, same Euler characteristic and boundary count as the input.
    """
    V = np.asarray(V, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    rng = np.random.default_rng(seed)
    U, G = igl.upsample(V, F)
    N = igl.per_vertex_normals(U, G)
    d = rng.standard_normal(U.shape)
    d -= np.einsum("ij,ij->i", d, N)[:, None] * N
    U = U + jitter * igl.edge_lengths(U, G).mean() * d
    target = len(F) if target_faces is None else int(target_faces)
    U2, G2, _, _ = igl.decimate(np.asfortranarray(U), np.asfortranarray(G, dtype=np.int32), target)
    U2, G2, _, _ = igl.remove_unreferenced(
        np.asarray(U2, dtype=float), np.asarray(G2, dtype=np.int64)
    )
    if project is not None:
        U2 = project(U2)
    G2 = np.ascontiguousarray(G2, dtype=np.int64)
    if igl.euler_characteristic(G2) != igl.euler_characteristic(F):
        raise ValueError("remeshing changed the topology")
    return np.ascontiguousarray(U2, dtype=float), G2


def rigid_motion(V: np.ndarray, seed: int | None = None) -> np.ndarray:
    """Apply a random rotation (uniform on SO(3)) and a random translation.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    seed : int, optional
        Seed of the ``numpy.random.Generator``.

    Returns
    -------
    numpy.ndarray
        (n, 3) moved positions; the translation is of the order of the bounding-box diagonal.
    """
    V = np.asarray(V, dtype=float)
    rng = np.random.default_rng(seed)
    Q = random_rotation(rng)
    diag = np.linalg.norm(V.max(axis=0) - V.min(axis=0))
    return V @ Q.T + diag * rng.standard_normal(3)


def scale(V: np.ndarray, s: float) -> np.ndarray:
    """Scale about the origin (eigenvalues scale by ``1/s²``).

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    s : float
        Scale factor (> 0).

    Returns
    -------
    numpy.ndarray
        (n, 3) scaled positions.
    """
    if s <= 0:
        raise ValueError("scale factor must be positive")
    return np.asarray(V, dtype=float) * s


def random_rotation(rng: np.random.Generator, max_angle: float | None = None) -> np.ndarray:
    """Uniform rotation, or a rotation by at most ``max_angle`` about a random axis.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of randomness.
    max_angle : float, optional
        Bound on the rotation angle (radians); ``None``: uniform on SO(3).

    Returns
    -------
    numpy.ndarray
        (3, 3) rotation matrix.
    """
    if max_angle is None:
        Q, Rm = np.linalg.qr(rng.standard_normal((3, 3)))
        Q = Q * np.sign(np.diag(Rm))
        if np.linalg.det(Q) < 0:
            Q[:, 0] = -Q[:, 0]
        return Q
    axis = rng.standard_normal(3)
    return axis_rotation(axis, rng.uniform(-max_angle, max_angle))


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` (radians) about ``axis`` (Rodrigues' formula).

    Parameters
    ----------
    axis : numpy.ndarray
        (3,) direction, any non-zero length.
    angle : float
        Counter-clockwise seen from the tip of ``axis``.

    Returns
    -------
    numpy.ndarray
        (3, 3) rotation matrix.
    """
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def soup(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh written as a triangle soup: three fresh vertices per face.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    F : numpy.ndarray
        (m, 3) faces.

    Returns
    -------
    S : numpy.ndarray
        (3m, 3) positions, ``S[3f + i] = V[F[f, i]]``.
    G : numpy.ndarray
        (m, 3) int64 faces ``[3f, 3f + 1, 3f + 2]``: no two faces share a vertex.
    """
    return V[F].reshape(-1, 3), np.arange(3 * len(F), dtype=np.int64).reshape(-1, 3)


def seam_split(V: np.ndarray, F: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Duplicate the vertices along the plane through the median coordinate ``axis``.

    Faces whose centroid lies beyond the plane use appended copies of the vertices they share
    with faces on the other side (as exporters do along UV seams); the original vertices keep
    their numbers.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    F : numpy.ndarray
        (m, 3) faces.
    axis : int, optional
        Coordinate whose median plane is the seam.

    Returns
    -------
    S : numpy.ndarray
        (n + c, 3) positions: ``V``, then copies of the ``c`` vertices on the seam.
    G : numpy.ndarray
        (m, 3) faces; those beyond the plane refer to the copies.
    """
    side = V[F, axis].mean(axis=1) > np.median(V[:, axis])
    plus = np.zeros(len(V), bool)
    plus[F[side].ravel()] = True
    minus = np.zeros(len(V), bool)
    minus[F[~side].ravel()] = True
    cut = np.flatnonzero(plus & minus)
    copy = np.arange(len(V))
    copy[cut] = len(V) + np.arange(len(cut))
    G = F.copy()
    G[side] = copy[F[side]]
    return np.vstack([V, V[cut]]), G
