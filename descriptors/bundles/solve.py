"""The spectra of a prepared mesh's real line bundles.

:func:`solve_bundle` computes the eigenpairs of one bundle of a
:class:`~descriptors.bundles.problem.BundleProblem`; :func:`solve_bundles` those of a selection
of bundles, in worker processes when there are several; :func:`bundle_spectra` prepares a mesh
and solves its bundles in one call.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from descriptors.bundles.memory import check_memory
from descriptors.bundles.problem import BundleProblem, prepare
from descriptors.bundles.selection import MAX_ALL_BETA, select_bundles
from descriptors.bundles.workers import check_workers, run_bundles
from descriptors.linalg.eigen import DENSE_LIMIT, eigensolve
from descriptors.linalg.factorization import Analyses
from descriptors.linalg.result import EigenResult
from descriptors.topology.classes import parse_chi, transition_set


@dataclass(frozen=True)
class BundleSpectrum:
    """Eigenpairs of one bundle.

    Attributes
    ----------
    chi : str
        Active generators ('0'/'1' per generator).
    trivial : bool
    eigenvalues : (k,) array
        Raw (not normalized), ascending.
    eigenvectors : (n_dofs, k) array
        B-orthonormal, in the gauge of ``transition``; zero at Dirichlet nodes.
    residuals : (k,) array
    transition : (ne,) bool array
        Transition set used.
    solver : EigenResult
        Provenance (factorization, shift, solves); its arrays are those of the reduced
        problem when Dirichlet nodes were removed.
    """

    chi: str
    trivial: bool
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    residuals: np.ndarray
    transition: np.ndarray
    solver: EigenResult


@dataclass(frozen=True)
class Spectra:
    """Spectra of a selection of bundles of one mesh."""

    problem: BundleProblem
    k: int
    bundles: tuple[BundleSpectrum, ...]

    def bundle(self, chi: str) -> BundleSpectrum:
        for b in self.bundles:
            if b.chi == chi:
                return b
        raise KeyError(chi)

    def as_dict(self, path: str | None = None) -> dict:
        """The JSON document of ``bundledna spectrum``."""
        p = self.problem
        return {
            "mesh": {"path": path, **p.info.as_dict()},
            "order": p.order,
            "k": self.k,
            "boundary_condition": p.boundary_condition_label,
            "generators": [g.as_dict() for g in p.generators.generators],
            "bundles": [
                {
                    "chi": b.chi,
                    "trivial": b.trivial,
                    "eigenvalues": b.eigenvalues.tolist(),
                    "residuals": b.residuals.tolist(),
                    "factorization": b.solver.factorization,
                    "shift": b.solver.shift,
                }
                for b in self.bundles
            ],
        }


def default_shift(problem: BundleProblem) -> float:
    """A small negative shift on the scale of the first eigenvalues (Weyl: 4π/area)."""
    return -1e-2 * 4 * np.pi / problem.info.area


def generator_signs(problem: BundleProblem) -> list[np.ndarray]:
    """Gauge signs of every local node for each generator alone (one array per generator).

    The gauge of :func:`descriptors.discretization.transition_signs.vertex_signs` gives the
    corner of smallest index of every vertex the sign +1, so the gauge of a sum of transition
    sets is the product of their gauges, bit for bit: a bundle's signs are a product of these
    instead of a new connected-components pass over the corners (0.1 s per bundle at 89k
    vertices).
    """
    beta = problem.beta
    return [
        problem.discretization.node_signs(
            transition_set(problem.generators, "0" * i + "1" + "0" * (beta - i - 1))
        )
        for i in range(beta)
    ]


def _bundle_signs(basis: list[np.ndarray], chi: str) -> np.ndarray | None:
    active = [basis[i] for i, c in enumerate(chi) if c == "1"]
    if not active:
        return None
    out = active[0].copy()
    for s in active[1:]:
        out *= s
    return out


def solve_bundle(
    problem: BundleProblem,
    chi: str,
    k: int,
    shift: float | None = None,
    factorization: str = "auto",
    signs: list[np.ndarray] | None = None,
    **eigen_options,
) -> BundleSpectrum:
    """Eigenpairs of one bundle of a prepared mesh.

    ``signs`` are the generators' gauge signs (:func:`generator_signs`), worth computing
    once when several bundles are solved. ``eigen_options`` go to
    :func:`descriptors.linalg.eigen.eigensolve` (``method``, ``block``, ``ncv``, ``tol``,
    ``maxiter``, ``X0`` warm start in the bundle's gauge, ...).
    """
    if parse_chi(chi, problem.beta).any():
        S = transition_set(problem.generators, chi)
    else:  # no sign changes: the generators are not needed
        S = np.zeros(len(problem.discretization.topo.edges), dtype=bool)
    node = None if signs is None else _bundle_signs(signs, chi)
    A, B = problem.discretization.matrices(S, gauge=node)
    n = problem.discretization.n_dofs
    A, B, keep = problem.restrict(A, B)
    sigma = default_shift(problem) if shift is None else shift
    X0 = eigen_options.pop("X0", None)
    if X0 is not None and keep is not None:
        X0 = np.asarray(X0)[keep]
    if A.shape[0] > DENSE_LIMIT:  # the dense path is small by construction
        check_memory(A, k=k, what=f"A - sigma B of bundle {chi or '(trivial)'}")
    if "1" not in chi and keep is None:
        # the trivial bundle with Neumann conditions: the constants are an exact eigenspace
        # (λ = 0; the basis is a partition of unity, one component after validation)
        eigen_options.setdefault("exact", np.ones(n))
    res = eigensolve(A, B, k, sigma, factorization=factorization, X0=X0, **eigen_options)
    X = res.eigenvectors
    if keep is not None:
        full = np.zeros((n, X.shape[1]))
        full[keep] = X
        X = full
    return BundleSpectrum(
        chi=chi,
        trivial="1" not in chi,
        eigenvalues=res.eigenvalues,
        eigenvectors=X,
        residuals=res.residuals,
        transition=S,
        solver=res,
    )


def _solve_one(state: dict, chi: str) -> BundleSpectrum:
    """One bundle, with its warm start, and without eigenvectors unless they are kept.

    ``state`` holds the arguments of :func:`solve_bundles` shared by all bundles: ``problem``,
    ``k``, ``shift``, ``factorization``, ``warm_start``, ``keep_eigenvectors``,
    ``eigen_options`` and ``analyses`` (the CHOLMOD analyses of the process).
    """
    opts = dict(state["eigen_options"])
    if state.get("analyses") is not None:
        opts.setdefault("analyses", state["analyses"])
    warm = state["warm_start"]
    if warm is not None:
        try:
            opts["X0"] = warm.bundle(chi).eigenvectors
        except KeyError:
            pass
    b = solve_bundle(
        state["problem"],
        chi,
        state["k"],
        state["shift"],
        state["factorization"],
        signs=state.get("signs"),
        **opts,
    )
    if not state["keep_eigenvectors"]:
        b = replace(b, eigenvectors=None, solver=replace(b.solver, eigenvectors=None))
    return b


def solve_bundles(
    problem: BundleProblem,
    k: int = 50,
    bundles: str | Sequence[str] = "all",
    shift: float | None = None,
    factorization: str = "auto",
    max_beta: int = MAX_ALL_BETA,
    progress=None,
    workers: int | None = None,
    warm_start: Spectra | None = None,
    keep_eigenvectors: bool = True,
    **eigen_options,
) -> Spectra:
    """Spectra of the selected bundles of a prepared mesh.

    Parameters
    ----------
    problem : BundleProblem
    k : int
        Eigenpairs per bundle.
    bundles : "all", "trivial", comma-separated string or list of χ strings
    shift : float, optional
        Shift σ of shift-invert (default :func:`default_shift`).
    factorization : {"auto", "cholmod", "superlu", "dense"}
    max_beta : int
        Largest beta for which ``"all"`` is accepted.
    progress : callable, optional
        Called in the calling process as ``progress(i, n, chi)``: before bundle ``i`` when
        solving serially; when bundle ``chi`` finishes, ``i`` bundles having finished before
        it, when solving in several processes. Once per bundle either way.
    workers : int, optional
        Processes solving bundles at the same time; default (``None``): all cores of the CPU
        affinity when more than one bundle is solved, 1 otherwise; at most one per bundle.
        With more than one, bundles are solved in processes forked from this one, which
        share the prepared problem copy-on-write (the mesh and matrices are not copied per
        bundle) and run one BLAS thread each; each bundle's results come back through the
        pool. Where fork is unavailable (or in a daemonic process) bundles are solved
        serially, with a log message. 1 solves in this process.
    warm_start : Spectra, optional
        Spectra of a nearby problem with the same connectivity and generators (e.g. the
        previous frame of a deformation): its eigenvectors of bundle χ start the solve of χ.
    keep_eigenvectors : bool
        ``False``: drop each bundle's eigenvectors once it is solved (``eigenvectors`` is then
        ``None``), so peak memory is that of one bundle instead of growing by n·k·8 bytes
        per bundle (at 200k vertices, k = 50: 80 MB per bundle, 1.3 GB for 16 bundles); in
        worker processes they are then not sent back either.
    **eigen_options
        Passed to :func:`descriptors.linalg.eigen.eigensolve` (``method``, ``block``, ``ncv``, ...).

    Returns
    -------
    Spectra
        Bundles in the order of the selection.

    Raises
    ------
    ValueError
        If ``workers`` is not a positive integer or None (and for a bad selection).
    BundleWorkerError
        If a worker process died (killed, e.g. out of memory, or crashed). An exception
        raised while solving a bundle in a worker is raised again here, with its message.
    """
    chis = select_bundles(bundles, problem.beta, max_beta)
    n_workers = check_workers(workers, len(chis))
    state = {
        "problem": problem,
        "k": k,
        "shift": shift,
        "factorization": factorization,
        "warm_start": warm_start,
        "keep_eigenvectors": keep_eigenvectors,
        "eigen_options": eigen_options,
        # computed before the workers fork, so they share them
        "signs": generator_signs(problem) if sum("1" in c for c in chis) > 1 else None,
        # one symbolic factorization for all bundles (they share the sparsity pattern); each
        # worker process makes its own on its first bundle. Its order is chosen for all the
        # bundles asked for, however they are shared out: the same numbers for any workers
        "analyses": Analyses(factorizations=len(chis)),
        "parent": os.getpid(),
        "solve_one": _solve_one,
    }
    out = run_bundles(chis, n_workers, workers, state, progress)
    return Spectra(problem, k, tuple(out))


def bundle_spectra(
    V: np.ndarray,
    F: np.ndarray,
    k: int = 50,
    order: int = 1,
    bundles: str | Sequence[str] = "all",
    bc: str | Sequence[str] = "neumann",
    generators: str = "shortest",
    lengths: np.ndarray | None = None,
    root: int | None = None,
    largest_component: bool = False,
    **solver_options,
) -> Spectra:
    """First ``k`` eigenpairs of the Laplacian on each selected real line bundle of a mesh.

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
    k : int
    order : {1, 2, 3}
    bundles : "all", "trivial", comma-separated string or list of χ strings
        χ has one '0'/'1' per generator (character i: generator i active).
    bc : "neumann", "dirichlet" or one per boundary loop
    generators : {"shortest", "bfs"}
    lengths : (m, 3) array, optional
        Intrinsic edge lengths.
    root : int, optional
    largest_component : bool
    **solver_options
        ``shift``, ``factorization``, ``max_beta`` of :func:`solve_bundles`.

    Returns
    -------
    Spectra

    Examples
    --------
    >>> from descriptors.surfaces.torus_of_revolution import torus_of_revolution  # doctest: +SKIP
    >>> V, F = torus_of_revolution(1.0, 0.4, 60, 24)  # doctest: +SKIP
    >>> s = bundle_spectra(V, F, k=10)  # doctest: +SKIP
    >>> [b.chi for b in s.bundles]  # doctest: +SKIP
    ['00', '10', '01', '11']
    """
    problem = prepare(V, F, order, lengths, generators, root, bc, largest_component)
    return solve_bundles(problem, k, bundles, **solver_options)
