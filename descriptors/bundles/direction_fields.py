"""The globally smoothest N-direction field of a surface and its singularities.

An N-direction field (N = 1 vector field, 2 line field, 4 cross field) is a section of
``TM^{⊗N}`` of unit length: N directions at every point, turned by ``2π/N`` from each other,
one complex number ``u`` standing for the directions ``u^{1/N}``. The smoothest one is the
lowest eigenvector of the connection Laplacian of ``TM^{⊗N}`` (Knöppel, Crane, Pinkall,
Schröder, *Globally optimal direction fields*, 2013), normalized per vertex. Its singularities
are the faces around which it turns; their indices, in steps of ``1/N``, add up to χ on a
closed surface (Poincaré–Hopf).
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
from descriptors.discretization.connection import face_zero_counts
from descriptors.discretization.tangent_connection import tangent_frames, tangent_vectors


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
    """

    n: int
    eigenvalue: float
    section: np.ndarray
    vectors: np.ndarray
    singular_faces: np.ndarray
    indices: np.ndarray
    positions: np.ndarray

    @property
    def index_sum(self) -> float:
        """Sum of the indices (χ on a closed surface)."""
        return float(self.indices.sum())

    def as_dict(self) -> dict:
        """A JSON summary: the singularities with their indices and positions."""
        return {
            "n": self.n,
            "eigenvalue": self.eigenvalue,
            "index_sum": self.index_sum,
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
    faces = np.flatnonzero(zeros)
    positions = problem.V[problem.F[faces]].mean(axis=1)
    return DirectionField(
        n=int(n),
        eigenvalue=float(s.eigenvalues[0]),
        section=psi,
        vectors=vectors,
        singular_faces=faces,
        indices=zeros[faces] / n,
        positions=positions,
    )
