"""Flat U(1) bundles: Laplacian spectra for a continuous holonomy phase per generator.

Crossing generator ``i``'s transition set from the right of the (oriented) generator to its left
multiplies a section's local representative by ``e^{2πi a_i}``; ``a_i = ½`` is the real sign
flip, so the real bundles are the points of the torus of phases with every ``a_i`` in {0, ½},
and they are solved as real bundles (:mod:`descriptors.bundles.solve`). Other phases need an
orientation of the surface: on a non-orientable surface only the real phases are accepted. The
gauge and the Hermitian matrices are built in
:mod:`descriptors.discretization.generator_phases`.

Eigenproblem. ``H = A_r + i A_i`` (``A_r`` symmetric, ``A_i`` antisymmetric) and ``B``
likewise. :func:`descriptors.linalg.eigen.eigensolve` takes the complex Hermitian pair as it
is: the block Krylov method works on the n complex unknowns (each eigenvalue found once per
complex multiplicity), and the shift-invert solves go through CHOLMOD's factorization of the
complex Hermitian ``A − σB`` (a backend without complex support factorizes the real symmetric
embedding ``[[A_r, −A_i], [A_i, A_r]]`` instead). The factorization costs about a real
bundle's; the solves and the dense work are complex arithmetic, and a U(1) spectrum costs
about 2.2 real ones (docs/benchmarks.md, the 20k torus, U(1) against real).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from descriptors.bundles.memory import check_memory
from descriptors.bundles.problem import BundleProblem
from descriptors.bundles.solve import default_shift, solve_bundle
from descriptors.discretization.generator_phases import (
    HolonomyError,
    HolonomyStructure,
    hermitian_matrices,
    holonomy_structure,
)
from descriptors.linalg.eigen import DENSE_LIMIT, eigensolve
from descriptors.linalg.result import EigenResult, EigenSolverError

# Phases closer than this to 0 or ½ (mod 1) count as real.
REAL_PHASE_TOL = 1e-12


def parse_phases(phases: str | Sequence[float] | np.ndarray, beta: int) -> np.ndarray:
    """Phases (fractions of a turn, one per generator) reduced to [0, 1).

    Parameters
    ----------
    phases : comma-separated string or sequence of numbers
    beta : int
        Number of generators.

    Raises
    ------
    HolonomyError
        Wrong count, or a value that is not a finite real number.
    """
    if isinstance(phases, str):
        items = [s.strip() for s in phases.split(",")] if phases.strip() else []
        out = []
        for s in items:
            try:
                out.append(float(s))
            except ValueError:
                raise HolonomyError(
                    f"holonomy phase {s!r} is not a number (give fractions of a turn, e.g. 0.25,0)"
                ) from None
        values = np.array(out, dtype=np.float64)
    else:
        try:
            values = np.asarray(phases, dtype=np.float64).ravel()
        except (TypeError, ValueError):
            raise HolonomyError(f"holonomy phases must be real numbers, got {phases!r}") from None
    if values.size != beta:
        raise HolonomyError(
            f"{values.size} holonomy phase(s) given but this mesh has beta = {beta} generators "
            "(one phase per generator, in the order of the spectrum JSON's 'generators')"
        )
    if not np.all(np.isfinite(values)):
        raise HolonomyError(f"holonomy phases must be finite, got {values.tolist()}")
    return np.mod(values, 1.0)


def real_chi(phases: np.ndarray) -> str | None:
    """The χ string when every phase is 0 or ½ (mod 1), else ``None``."""
    a = np.mod(np.asarray(phases, dtype=np.float64), 1.0)
    zero = np.minimum(a, 1.0 - a) <= REAL_PHASE_TOL
    half = np.abs(a - 0.5) <= REAL_PHASE_TOL
    if not np.all(zero | half):
        return None
    return "".join("1" if h else "0" for h in half)


@dataclass(frozen=True)
class HolonomySpectrum:
    """Eigenpairs of one flat U(1) bundle.

    Attributes
    ----------
    phases : (beta,) array
        Holonomy phases in [0, 1), fractions of a turn, one per generator.
    eigenvalues : (k,) array
        Ascending, each once per complex multiplicity.
    eigenvectors : (n_dofs, k) complex array or None
        B-orthonormal (Hermitian inner product) in the gauge of
        :func:`~descriptors.discretization.generator_phases.node_phases`; zero at
        Dirichlet nodes. For real phases these are the real bundle's (real) eigenvectors.
    residuals : (k,) array
    real : bool
        True when every phase is 0 or ½ and the real bundle's solver was used.
    chi : str or None
        The real bundle's χ when ``real``.
    solver : EigenResult
        Provenance; for the complex problem ``solves`` counts complex columns.
    """

    phases: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray | None
    residuals: np.ndarray
    real: bool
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
            "trivial": bool(self.real and self.chi is not None and "1" not in self.chi),
            "holonomy": self.phases.tolist(),
            "eigenvalues": self.eigenvalues.tolist(),
            "residuals": self.residuals.tolist(),
            "factorization": self.solver.factorization,
            "shift": self.solver.shift,
        }


def problem_structure(problem: BundleProblem) -> HolonomyStructure:
    """The :class:`~descriptors.discretization.generator_phases.HolonomyStructure` of a
    prepared :class:`~descriptors.bundles.problem.BundleProblem`.

    Cached on the problem object (which is frozen, so the cache goes around ``__setattr__``).
    """
    cached = problem.__dict__.get("_holonomy_structure")
    if cached is None:
        d = problem.discretization
        cached = holonomy_structure(problem.F, d.topo, problem.generators)
        object.__setattr__(problem, "_holonomy_structure", cached)
    return cached


def check_phases(problem: BundleProblem, phases: str | Sequence[float] | np.ndarray) -> np.ndarray:
    """Parsed phases, refusing non-real ones on a non-orientable surface."""
    a = parse_phases(phases, problem.beta)
    if real_chi(a) is None and not problem.info.orientable:
        raise HolonomyError(
            "holonomy phases other than 0 and 1/2 need an orientable surface: on a "
            "non-orientable one the crossing direction of a generator is not defined "
            f"(got {a.tolist()})"
        )
    return a


def holonomy_spectrum(
    problem: BundleProblem,
    phases: str | Sequence[float] | np.ndarray,
    k: int,
    shift: float | None = None,
    factorization: str = "auto",
    force_complex: bool = False,
    keep_eigenvectors: bool = True,
    **eigen_options,
) -> HolonomySpectrum:
    """First ``k`` eigenpairs of the Laplacian on the flat U(1) bundle with these phases.

    Parameters
    ----------
    problem : descriptors.bundles.problem.BundleProblem
        From :func:`descriptors.bundles.problem.prepare` (element order, boundary conditions and
        generators are taken from it).
    phases : comma-separated string or sequence of float
        One holonomy phase per generator, as a fraction of a turn (taken modulo 1): crossing
        generator ``i`` from its right to its left multiplies a section's representative by
        ``e^{2πi a_i}``.
    k : int
        Eigenvalues wanted (complex multiplicity).
    shift : float, optional
        Shift of shift-invert (default :func:`descriptors.bundles.solve.default_shift`).
    factorization : {"auto", "cholmod", "superlu", "dense"}
    force_complex : bool
        Solve the complex problem even when every phase is 0 or ½ (the real bundle's solver
        is used otherwise; the spectra agree).
    keep_eigenvectors : bool
        ``False`` drops the eigenvectors (``eigenvectors`` is ``None``).
    **eigen_options
        Passed to :func:`descriptors.linalg.eigen.eigensolve` (``method``, ``block``, ``tol``,
        ...).

    Returns
    -------
    HolonomySpectrum

    Raises
    ------
    HolonomyError
        Wrong number of phases, non-finite phases, or non-real phases on a non-orientable
        surface.
    """
    a = check_phases(problem, phases)
    chi = real_chi(a)
    if chi is not None and not force_complex:
        b = solve_bundle(problem, chi, k, shift, factorization, **eigen_options)
        X = b.eigenvectors if keep_eigenvectors else None
        return HolonomySpectrum(a, b.eigenvalues, X, b.residuals, True, chi, b.solver)
    if not problem.info.orientable:  # force_complex on real phases
        raise HolonomyError("the complex problem needs an orientable surface")
    structure = problem_structure(problem)
    d = problem.discretization
    A, B = hermitian_matrices(structure, d, a)
    n = d.n_dofs
    A, B, keep = problem.restrict(A, B)
    nr = A.shape[0]
    if k > nr:
        raise EigenSolverError(
            f"k = {k} eigenpairs requested but the problem has only {nr} degrees of freedom"
        )
    sigma = default_shift(problem) if shift is None else shift
    if A.shape[0] > DENSE_LIMIT:
        check_memory(A, k=k, what="the U(1) bundle's A - sigma B")
    res = eigensolve(A, B, k, sigma, factorization=factorization, **eigen_options)
    lam, X = res.eigenvalues, None
    if keep_eigenvectors:
        X = res.eigenvectors
        if keep is not None:
            X = np.zeros((n, k), dtype=np.complex128)
            X[keep] = res.eigenvectors
    return HolonomySpectrum(a, lam, X, res.residuals, False, None, res)
