"""The Levi-Civita connection of the tangent bundle and of its powers, from the edge lengths.

Vertex frames. Around each vertex the corners are walked counterclockwise (in the orientation of
:func:`descriptors.topology.edges.orientation`), and each edge leaving the vertex gets the
angle from a reference edge (:class:`TangentFrames`). At an interior vertex the angles are
rescaled by ``2π / Θ_v`` (``Θ_v`` the sum of its corner angles), so that they go once around
the circle: a tangent vector at the vertex is a complex number in that frame. At a boundary
vertex they are not rescaled (its directions fill a wedge, not a circle), so the connection is
that of the polyhedral surface, whose curvature lies at the interior vertices only.

Transport. Along an edge a vector keeps its angle to the edge, so the edge from ``u`` to ``w``
(angle ``φ_u`` at ``u``, and ``φ_w`` of the edge back to ``u`` at ``w``) transports by
``e^{i(φ_w + π − φ_u)}``; on ``TM^{⊗N}`` (``N`` = 2 line fields, 4 cross fields) by its
``N``-th power. Around a face the transports close up to the shares of the faces' corners in
the angle defects, ``Ω_f = N Σ_c α_c (2π/Θ_v − 1)`` (interior vertices ``v``), whose sum over
a closed surface is ``2πNχ`` (Gauss–Bonnet). This is the connection Laplacian of Knöppel,
Crane, Pinkall, Schröder, *Globally optimal direction fields*, 2013, and of Sharp, Soliman,
Crane, *The vector heat method*, 2019 (the same vertex frames).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from descriptors.discretization.connection import Connection, OrientationError
from descriptors.mesh.measure import face_areas_from_lengths
from descriptors.topology.edges import EdgeTopology, orientation


@dataclass(frozen=True)
class TangentFrames:
    """Intrinsic tangent frames at the vertices of an oriented mesh.

    Attributes
    ----------
    flip : (m,) bool array
        Faces whose row runs clockwise in the orientation (their curvature changes sign).
    angles : (m, 3) array
        Corner angles, ``angles[f, c]`` at corner ``c`` of the row of ``F``.
    start : (m, 3) array
        Angle, in the vertex frame (rescaled), of the edge at which the corner begins when the
        vertex is walked counterclockwise: the edge to the next vertex of the row, or the
        previous one when the face is flipped.
    scale : (n,) array
        ``2π / Θ_v`` at interior vertices, 1 at boundary vertices.
    root : (n,) int64 array
        The corner (``3 f + c``) whose starting edge is the reference direction (angle 0).
    """

    flip: np.ndarray
    angles: np.ndarray
    start: np.ndarray
    scale: np.ndarray
    root: np.ndarray


def corner_angles(L: np.ndarray, area: np.ndarray | None = None) -> np.ndarray:
    """Interior angle at every corner from the edge lengths (``L[f, i]`` opposite corner i)."""
    if area is None:
        area = face_areas_from_lengths(L)
    l2 = L**2
    return np.arctan2(4 * area[:, None], l2[:, [1, 2, 0]] + l2[:, [2, 0, 1]] - l2)


def tangent_frames(
    F: np.ndarray, L: np.ndarray, topo: EdgeTopology, area: np.ndarray | None = None
) -> TangentFrames:
    """Walk every vertex's corners counterclockwise and measure its edges' angles.

    Parameters
    ----------
    F : (m, 3) int array
        A validated mesh (one fan of faces per vertex).
    L : (m, 3) array
    topo : EdgeTopology
    area : (m,) array, optional

    Returns
    -------
    TangentFrames

    Raises
    ------
    OrientationError
        If the surface is not orientable.
    """
    ok, flip = orientation(F, topo)
    if not ok:
        raise OrientationError(
            "the tangent bundle is a complex line bundle only on an orientable surface"
        )
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    n = int(F.max()) + 1
    alpha = corner_angles(L, area)
    corner = np.arange(3 * m)
    f, c = np.divmod(corner, 3)
    v = F.ravel()
    # counterclockwise a corner runs from the edge to `ahead` to the edge to the third vertex,
    # which is opposite `ahead`; the next corner lies in that edge's other face
    ahead = np.where(flip[f], (c + 2) % 3, (c + 1) % 3)
    e_end = topo.face_edges[f, ahead]
    ef = topo.edge_faces[e_end]
    other = np.where(ef[:, 0] == f, ef[:, 1], ef[:, 0])
    has_next = other >= 0
    nxt = np.full(3 * m, -1, dtype=np.int64)
    of = other[has_next]
    nxt[has_next] = 3 * of + np.argmax(F[of] == v[has_next, None], axis=1)
    pred = np.full(3 * m, -1, dtype=np.int64)
    pred[nxt[has_next]] = corner[has_next]

    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[topo.edges[topo.boundary].ravel()] = True
    # the walk starts at the corner after the boundary edge, or (a cycle) the lowest corner
    root = np.full(n, 3 * m, dtype=np.int64)
    first = (pred < 0) | ~on_boundary[v]
    np.minimum.at(root, v[first], corner[first])
    pred[root[~on_boundary]] = -1
    # list ranking by pointer jumping: start[x] = sum of the angles of the corners before x
    flat_alpha = alpha.ravel()
    start = np.where(pred >= 0, flat_alpha[np.maximum(pred, 0)], 0.0)
    p = pred.copy()
    while np.any(p >= 0):
        live = p >= 0
        start[live] += start[p[live]]
        p[live] = p[p[live]]
    theta = np.bincount(v, weights=flat_alpha, minlength=n)
    scale = np.where(on_boundary, 1.0, 2 * np.pi / theta)
    return TangentFrames(
        flip=flip,
        angles=alpha,
        start=(scale[v] * start).reshape(m, 3),
        scale=scale,
        root=root,
    )


def levi_civita(
    F: np.ndarray,
    L: np.ndarray,
    topo: EdgeTopology,
    power: int = 1,
    frames: TangentFrames | None = None,
) -> Connection:
    """The Levi-Civita connection of ``TM^{⊗power}`` in the vertex frames of ``frames``.

    Parameters
    ----------
    F : (m, 3) int array
    L : (m, 3) array
        Edge lengths (intrinsic: flat tori given by their lengths work).
    topo : EdgeTopology
    power : int
        ``N``: 1 vector fields, 2 line fields, 4 cross fields, 0 the trivial bundle, −1 the
        cotangent bundle.
    frames : TangentFrames, optional
        From :func:`tangent_frames`, when already computed.

    Returns
    -------
    Connection

    Raises
    ------
    OrientationError
        If the surface is not orientable.
    """
    if frames is None:
        frames = tangent_frames(F, L, topo)
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    f = np.repeat(np.arange(m), 3)
    c = np.tile(np.arange(3), m)
    flip = frames.flip[f]
    ahead = np.where(flip, (c + 2) % 3, (c + 1) % 3)
    behind = 3 - c - ahead
    v = F.ravel()
    start = frames.start.ravel()
    end = start + frames.scale[v] * frames.angles.ravel()
    ne = len(topo.edges)
    phi = np.zeros((ne, 2))
    # the edge opposite `ahead` (to `behind`) ends the corner, the one opposite `behind`
    # starts it; an interior edge does both at a vertex (the same angle modulo 2π)
    for opposite, angle in ((ahead, end), (behind, start)):
        e = topo.face_edges[f, opposite]
        phi[e, (topo.edges[e, 0] != v).astype(np.int64)] = angle
    rho = np.exp(1j * power * (phi[:, 1] + np.pi - phi[:, 0]))
    share = frames.angles * (frames.scale[F] - 1.0)
    omega = power * share.sum(axis=1)
    return Connection(rho, np.where(frames.flip, -omega, omega))


def tangent_vectors(
    V: np.ndarray, F: np.ndarray, frames: TangentFrames, angles: np.ndarray
) -> np.ndarray:
    """Unit tangent vectors in space at the vertices, from angles in the vertex frames.

    An angle ``φ`` of a vertex frame (rescaled, :class:`TangentFrames`) falls in the corner
    whose edges it lies between; within that face it is the direction at the true angle
    ``(φ − start) / scale`` from the corner's first edge. At a boundary vertex an angle beyond
    the last edge is taken in the last corner.

    Parameters
    ----------
    V : (n, 3) array
        Vertex positions.
    F : (m, 3) int array
    frames : TangentFrames
    angles : (n, j) array
        ``j`` angles per vertex.

    Returns
    -------
    (n, j, 3) array of unit vectors
    """
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    v = F.ravel()
    n, j = angles.shape
    span = 4 * np.pi  # above every start angle, so that vertices sort apart
    key = v * span + frames.start.ravel()
    order = np.argsort(key, kind="stable")
    phi = np.mod(angles, 2 * np.pi)
    query = np.arange(n)[:, None] * span + phi
    at = np.searchsorted(key[order], query.ravel(), side="right") - 1
    corner = order[np.clip(at, 0, 3 * m - 1)]
    # an angle before the first start of its vertex (rounding at 0) stays with that vertex
    own = v[corner] == np.repeat(np.arange(n), j)
    corner = np.where(own, corner, frames.root[np.repeat(np.arange(n), j)])
    f, c = np.divmod(corner, 3)
    flip = frames.flip[f]
    ahead = np.where(flip, (c + 2) % 3, (c + 1) % 3)
    third = 3 - c - ahead
    origin = V[F[f, c]]
    e1 = V[F[f, ahead]] - origin
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = V[F[f, third]] - origin
    e2 -= np.einsum("ij,ij->i", e2, e1)[:, None] * e1
    e2 /= np.linalg.norm(e2, axis=1, keepdims=True)
    t = (phi.ravel() - frames.start.ravel()[corner]) / frames.scale[v[corner]]
    out = np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2
    return out.reshape(n, j, 3)
