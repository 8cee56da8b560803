"""The globally smoothest N-direction field of a surface and its singularities.

An N-direction field (N = 1 vector field, 2 line field, 4 cross field) is a section of
``TM^{⊗N}`` of unit length: N directions at every point, turned by ``2π/N`` from each other,
one complex number ``u`` standing for the directions ``u^{1/N}``. The smoothest one is the
lowest eigenvector of the connection Laplacian of ``TM^{⊗N}`` (Knöppel, Crane, Pinkall,
Schröder, *Globally optimal direction fields*, 2013), normalized per vertex. Its singularities
are the faces around which it turns; their indices, in steps of ``1/N``, add up to χ on a
closed surface (Poincaré–Hopf). With a boundary the field is free there (Neumann), and the
indices add up to χ minus the turns of the boundary's tangent relative to the field along every
boundary loop (:func:`boundary_turns`): an exact identity of the discrete field, since the
turns along the boundary edges are those the faces' counts leave over.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from descriptors.bundles.connection_spectrum import (
    BundleDegreeError,
    check_orientable,
    connection_spectrum,
    problem_connection,
)
from descriptors.bundles.problem import BundleProblem
from descriptors.discretization.connection import Connection, face_transports, face_zero_counts
from descriptors.discretization.tangent_connection import (
    TangentFrames,
    tangent_frames,
    tangent_vectors,
)
from descriptors.topology.edges import EdgeTopology, boundary_loops

# Relative to its largest value, a field this small at a vertex vanishes there (a Dirichlet
# condition sets it to zero exactly; rounding leaves it far above this elsewhere)
VANISHING = 1e-9


@dataclass(frozen=True)
class DirectionField:
    """The smoothest N-direction field of a mesh.

    Attributes
    ----------
    n : int
        Symmetry N.
    eigenvalue : float
        Its connection Laplacian eigenvalue (the field's smoothness energy per unit L² norm).
    section : (n_vertices,) complex array
        The eigenvector in the Levi-Civita vertex frames.
    vectors : (n_vertices, N, 3) array
        The N unit tangent directions at every vertex.
    singular_faces : (s,) int array
        Faces around which the field turns.
    indices : (s,) float array
        Their indices, multiples of ``1/N``.
    positions : (s, 3) array
        The singular faces' centroids.
    boundary : (b,) float array
        Per boundary loop, the turns of its tangent relative to the field
        (:func:`boundary_turns`), multiples of ``1/N``; empty on a closed surface.
    """

    n: int
    eigenvalue: float
    section: np.ndarray
    vectors: np.ndarray
    singular_faces: np.ndarray
    indices: np.ndarray
    positions: np.ndarray
    boundary: np.ndarray

    @property
    def index_sum(self) -> float:
        """Sum of the indices: χ on a closed surface, χ − Σ :attr:`boundary` with a boundary."""
        return float(self.indices.sum())

    def as_dict(self) -> dict:
        """A JSON summary: the singularities with their indices and positions."""
        return {
            "n": self.n,
            "eigenvalue": self.eigenvalue,
            "index_sum": self.index_sum,
            "boundary_turns": [None if np.isnan(b) else float(b) for b in self.boundary],
            "singularities": [
                {"face": int(f), "index": float(i), "position": p.tolist()}
                for f, i, p in zip(self.singular_faces, self.indices, self.positions, strict=True)
            ],
        }


def smoothest_field(problem: BundleProblem, n: int, **eigen_options) -> DirectionField:
    """The globally smoothest ``n``-direction field of a prepared P1 mesh.

    Parameters
    ----------
    problem : BundleProblem
        P1 (the field is taken at the vertices); the boundary condition applies to the field.
    n : int
        Symmetry (at least 1).
    **eigen_options
        Passed to :func:`descriptors.linalg.eigen.eigensolve`.

    Returns
    -------
    DirectionField

    Raises
    ------
    BundleDegreeError
        ``n < 1``, an element order other than 1, or a non-orientable surface.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise BundleDegreeError(f"the symmetry N must be a positive integer, got {n!r}")
    if problem.order != 1:
        raise BundleDegreeError("direction fields are computed with P1 elements (order 1)")
    check_orientable(problem, n, 0)
    s = connection_spectrum(problem, tangent=n, k=1, **eigen_options)
    psi = s.eigenvectors[:, 0]
    topo = problem.discretization.topo
    frames = tangent_frames(problem.F, problem.L, topo)
    turns = np.angle(psi)[:, None] / n + 2 * np.pi * np.arange(n)[None, :] / n
    vectors = tangent_vectors(problem.V, problem.F, frames, turns)
    conn = problem_connection(problem, n, 0)
    zeros = face_zero_counts(problem.F, topo, conn, psi)
    zeros = np.where(frames.flip, -zeros, zeros)
    # a face with a boundary corner where the field vanishes (a Dirichlet condition) encloses
    # no zero of its own: the zero sits on the boundary. (An interior zero that falls on a
    # vertex, as symmetry can make it, is counted in one of the vertex's faces.)
    on_boundary = np.zeros(len(psi), dtype=bool)
    on_boundary[topo.edges[topo.boundary].ravel()] = True
    vanishing = on_boundary & (np.abs(psi) <= VANISHING * np.abs(psi).max())
    zeros[vanishing[problem.F].any(axis=1)] = 0
    faces = np.flatnonzero(zeros)
    positions = problem.V[problem.F[faces]].mean(axis=1)
    turns_b = boundary_turns(problem.F, topo, frames, conn, psi, n, len(problem.V))
    return DirectionField(
        n=int(n),
        eigenvalue=float(s.eigenvalues[0]),
        section=psi,
        vectors=vectors,
        singular_faces=faces,
        indices=zeros[faces] / n,
        positions=positions,
        boundary=turns_b,
    )


def boundary_turns(
    F: np.ndarray,
    topo: EdgeTopology,
    frames: TangentFrames,
    connection: Connection,
    section: np.ndarray,
    n: int,
    n_vertices: int,
) -> np.ndarray:
    """Turns of each boundary loop's tangent relative to an ``n``-direction field along it.

    Walked with the surface on the left, the field turns along a boundary edge by its angle to
    the transport, as :func:`~descriptors.discretization.connection.face_zero_counts` reads it
    in the edge's face, and the tangent turns at a boundary vertex by ``π − Θ_v`` (``Θ_v`` the
    sum of its corner angles) and not along the straight edges. Gauss–Bonnet, with the faces'
    curvature summing to ``N (2πχ − Σ_v (π − Θ_v))``, makes the index sum equal ``χ`` minus
    the sum of these turns, for every field that vanishes at no boundary vertex.

    Returns
    -------
    (b,) float array
        One value per boundary loop, in the order of
        :func:`~descriptors.topology.edges.boundary_loops`' labels, a multiple of ``1/n``; NaN
        on a loop where the field vanishes (Dirichlet).
    """
    loops = boundary_loops(topo, n_vertices)
    nb = int(loops.max()) + 1 if loops.size else 0
    if nb == 0:
        return np.zeros(0)
    e = np.flatnonzero(topo.edge_face_count == 1)
    f, opposite = topo.edge_faces[e, 0], topo.edge_corners[e, 0]
    side = (opposite + 1) % 3  # the side from corner p to p + 1 is opposite corner p + 2
    rho = face_transports(F, topo, connection)[f, side]
    psi = np.asarray(section)
    p, q = F[f, side], F[f, (side + 1) % 3]
    turn = np.angle(psi[q] * np.conj(rho * psi[p]))
    # a clockwise row walks its boundary side against the loop
    turn = np.where(frames.flip[f], -turn, turn)
    field = np.bincount(loops[p], weights=turn, minlength=nb)
    theta = np.bincount(np.asarray(F).ravel(), weights=frames.angles.ravel(), minlength=n_vertices)
    on = np.flatnonzero(loops >= 0)
    tangent = np.bincount(loops[on], weights=np.pi - theta[on], minlength=nb)
    out = np.rint((n * tangent - field) / (2 * np.pi)) / n
    # a loop where the field vanishes (a Dirichlet condition) has no turns to count
    small = np.abs(psi[on]) <= VANISHING * np.abs(psi).max()
    out[np.bincount(loops[on], weights=small, minlength=nb) > 0] = np.nan
    return out
