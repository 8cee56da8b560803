"""Spectra of complex line bundles with curvature: ``TM^{⊗N} ⊗ L_D ⊗`` a flat bundle.

Complex line bundles on a closed orientable surface are classified by their degree, one for
every integer (the tangent bundle TM has degree χ); the real bundles and the flat U(1) bundles
of :mod:`descriptors.bundles.holonomy` all have degree 0. The bundle solved here is the tensor
product of

- ``TM^{⊗N}`` with its Levi-Civita connection (:mod:`descriptors.discretization.tangent_connection`:
  N = 1 vector fields, 2 line fields, 4 cross fields), degree ``Nχ``;
- ``L_D``, the U(1) bundle of degree ``D`` with constant curvature ``2πD / area``
  (:mod:`descriptors.discretization.magnetic`, the magnetic Laplacian of a uniform field);
- the flat bundle of one holonomy phase per generator (as ``--holonomy``), which on a
  surface of genus ≥ 1 moves among the connections of the same curvature.

Its total degree is ``Nχ + D``. The matrices are assembled face by face
(:mod:`descriptors.discretization.connection_assembly`) and the complex Hermitian problem is
solved as the flat U(1) bundles' (each eigenvalue once per complex multiplicity).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from descriptors.bundles.holonomy import check_phases, problem_structure, real_chi
from descriptors.bundles.memory import check_memory
from descriptors.bundles.problem import BundleProblem
from descriptors.bundles.solve import default_shift
from descriptors.discretization.connection import (
    Connection,
    OrientationError,
    gauge_connection,
    trivial_connection,
)
from descriptors.discretization.connection_assembly import connection_matrices
from descriptors.discretization.magnetic import magnetic_connection
from descriptors.discretization.tangent_connection import levi_civita
from descriptors.discretization.transport import phase_gauge, transition_gauge
from descriptors.linalg.eigen import DENSE_LIMIT, eigensolve
from descriptors.linalg.result import EigenResult, EigenSolverError
from descriptors.topology.classes import transition_set


class BundleDegreeError(ValueError):
    """A tangent power or degree that is not an integer, or curvature asked of a
    non-orientable surface."""


def parse_integer(value: int | float | str, name: str) -> int:
    """An integer option (``N`` or ``D``) from an int, an integral float or a string.

    Raises
    ------
    BundleDegreeError
        Text, NaN, infinity, booleans or a non-integral number.
    """
    if isinstance(value, bool):
        raise BundleDegreeError(f"{name} must be an integer, got {value!r}")
    if isinstance(value, (int, np.integer)):
        return int(value)
    x = value
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            try:
                x = float(value)
            except ValueError:
                raise BundleDegreeError(f"{name} must be an integer, got {value!r}") from None
    try:
        x = float(x)
    except (TypeError, ValueError):
        raise BundleDegreeError(f"{name} must be an integer, got {value!r}") from None
    if not math.isfinite(x) or x != int(x):
        raise BundleDegreeError(f"{name} must be an integer, got {value!r}")
    return int(x)


@dataclass(frozen=True)
class ConnectionSpectrum:
    """Eigenpairs of ``TM^{⊗N} ⊗ L_D ⊗`` (flat bundle of the given phases).

    Attributes
    ----------
    tangent_power, degree : int
        ``N`` and ``D``.
    total_degree : int
        ``Nχ + D``.
    phases : (beta,) array
        Holonomy phases of the flat part, in [0, 1).
    eigenvalues : (k,) array
        Ascending, each once per complex multiplicity.
    eigenvectors : (n_dofs, k) array or None
        B-orthonormal, in the vertex frames of the connection (the Levi-Civita frames of
        :func:`~descriptors.discretization.tangent_connection.tangent_frames` for ``N ≠ 0``);
        zero at Dirichlet nodes.
    residuals : (k,) array
    chi : str or None
        The real bundle's χ when ``N = D = 0`` and every phase is 0 or ½.
    solver : EigenResult
    """

    tangent_power: int
    degree: int
    total_degree: int
    phases: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray | None
    residuals: np.ndarray
    chi: str | None
    solver: EigenResult

    def vertex_density(self, n_vertices: int) -> np.ndarray:
        """``|f_k(x)|²`` at the vertex nodes, (n_vertices, k): gauge independent, for HKS."""
        X = self.eigenvectors[:n_vertices]
        return (X.real**2 + X.imag**2) if np.iscomplexobj(X) else X * X

    def as_dict(self) -> dict:
        """The bundle entry of the ``spectrum`` JSON."""
        return {
            "chi": self.chi,
            "trivial": bool(self.chi is not None and "1" not in self.chi),
            "tangent_power": self.tangent_power,
            "degree": self.degree,
            "total_degree": self.total_degree,
            "holonomy": self.phases.tolist(),
            "eigenvalues": self.eigenvalues.tolist(),
            "residuals": self.residuals.tolist(),
            "factorization": self.solver.factorization,
            "shift": self.solver.shift,
        }


def flat_connection(problem: BundleProblem, phases: np.ndarray) -> Connection:
    """The flat bundle of these (checked) phases as a connection.

    Real phases give the real bundle's ±1 transports (on any surface); others the U(1)
    phases of :mod:`descriptors.discretization.generator_phases`.
    """
    d = problem.discretization
    chi = real_chi(phases)
    if chi is not None:
        if "1" not in chi:
            return trivial_connection(d.topo, len(problem.F))
        corner = transition_gauge(problem.F, d.topo, 1, transition_set(problem.generators, chi))
    else:
        st = problem_structure(problem)
        corner = phase_gauge(st.corner_exponents, st.crossings, d.topo, 1, phases)
    return gauge_connection(problem.F, d.topo, corner)


def check_orientable(problem: BundleProblem, tangent: int, degree: int) -> None:
    """Refuse a tangent factor or a nonzero degree on a non-orientable surface.

    Raises
    ------
    BundleDegreeError
    """
    if (tangent or degree) and not problem.info.orientable:
        raise BundleDegreeError(
            "the tangent bundle and bundles of nonzero degree need an orientable surface "
            "(a non-orientable one has no complex structure on its tangent planes and no sign "
            "of a flux)"
        )


def problem_connection(
    problem: BundleProblem,
    tangent: int = 0,
    degree: int = 0,
    phases: np.ndarray | None = None,
) -> Connection:
    """The connection of ``TM^{⊗tangent} ⊗ L_degree ⊗ flat(phases)`` on a prepared mesh.

    Raises
    ------
    BundleDegreeError
        ``tangent`` or ``degree`` nonzero on a non-orientable surface.
    """
    d = problem.discretization
    check_orientable(problem, tangent, degree)
    conn = flat_connection(problem, np.zeros(problem.beta) if phases is None else phases)
    try:
        if tangent:
            conn = conn.tensor(levi_civita(problem.F, problem.L, d.topo, tangent))
        if degree:
            conn = conn.tensor(magnetic_connection(problem.F, problem.L, d.topo, degree))
    except OrientationError as exc:
        raise BundleDegreeError(str(exc)) from None
    return conn


def connection_spectrum(
    problem: BundleProblem,
    tangent: int | str = 0,
    degree: int | str = 0,
    phases: str | Sequence[float] | np.ndarray | None = None,
    k: int = 50,
    shift: float | None = None,
    factorization: str = "auto",
    keep_eigenvectors: bool = True,
    **eigen_options,
) -> ConnectionSpectrum:
    """First ``k`` eigenpairs of the connection Laplacian of ``TM^{⊗N} ⊗ L_D ⊗ flat``.

    Parameters
    ----------
    problem : descriptors.bundles.problem.BundleProblem
        Element order, boundary conditions (Neumann: the covariant normal derivative
        vanishes; Dirichlet: the section does) and generators are taken from it.
    tangent : int
        ``N``, the power of the tangent bundle (0: none).
    degree : int
        ``D``, the degree of the constant-curvature U(1) factor (0: none).
    phases : comma-separated string or sequence of float, optional
        One holonomy phase per generator of the flat factor (default all 0).
    k : int
        Eigenvalues wanted (complex multiplicity).
    shift : float, optional
        Shift of shift-invert (default :func:`descriptors.bundles.solve.default_shift`).
    factorization : {"auto", "cholmod", "superlu", "dense"}
    keep_eigenvectors : bool
    **eigen_options
        Passed to :func:`descriptors.linalg.eigen.eigensolve`.

    Returns
    -------
    ConnectionSpectrum

    Raises
    ------
    BundleDegreeError
        A non-integer ``N`` or ``D``, or a nonzero one on a non-orientable surface.
    descriptors.discretization.generator_phases.HolonomyError
        Bad phases.
    """
    N = parse_integer(tangent, "the tangent power N")
    D = parse_integer(degree, "the degree D")
    a = np.zeros(problem.beta) if phases is None else check_phases(problem, phases)
    conn = problem_connection(problem, N, D, a)
    disc = problem.discretization
    A, B = connection_matrices(disc, conn)
    A, B, keep = problem.restrict(A, B)
    nr = A.shape[0]
    if k > nr:
        raise EigenSolverError(
            f"k = {k} eigenpairs requested but the problem has only {nr} degrees of freedom"
        )
    sigma = default_shift(problem) if shift is None else shift
    if nr > DENSE_LIMIT:
        check_memory(A, k=k, what="the connection Laplacian")
    res = eigensolve(A, B, k, sigma, factorization=factorization, **eigen_options)
    X = None
    if keep_eigenvectors:
        X = res.eigenvectors
        if keep is not None:
            X = np.zeros((disc.n_dofs, k), dtype=res.eigenvectors.dtype)
            X[keep] = res.eigenvectors
    chi = real_chi(a) if N == 0 and D == 0 else None
    total = N * problem.info.euler_characteristic + D
    return ConnectionSpectrum(N, D, total, a, res.eigenvalues, X, res.residuals, chi, res)
