"""The spectra of a prepared solid's real line bundles.

The counterpart of :mod:`descriptors.bundles.solve` for a
:class:`~descriptors.bundles.solid_problem.SolidProblem`: :func:`solve_solid_bundle` computes the
eigenpairs of one bundle, :func:`solve_solid_bundles` those of a selection, in worker processes
when there are several, and :func:`solid_bundle_spectra` prepares a solid and solves its bundles
in one call. The results are the surfaces' :class:`~descriptors.bundles.solve.Spectra`, so
their JSON form is the same document.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from descriptors.bundles.memory import check_memory
from descriptors.bundles.selection import MAX_ALL_BETA, select_bundles
from descriptors.bundles.solid_problem import SolidProblem, prepare_solid
from descriptors.bundles.solve import BundleSpectrum, Spectra
from descriptors.bundles.workers import check_workers, run_bundles
from descriptors.linalg.eigen import DENSE_LIMIT, eigensolve
from descriptors.linalg.factorization import Analyses


def solid_default_shift(problem: SolidProblem) -> float:
    """A small negative shift on the scale of the first eigenvalues (Weyl: (6π² / V)^(2/3))."""
    return -1e-2 * (6 * np.pi**2 / problem.info.volume) ** (2 / 3)


def solid_generator_signs(problem: SolidProblem) -> list[np.ndarray]:
    """Gauge signs of every local node for each generator alone (one array per generator).

    Each gives the lowest corner of every vertex the sign +1, so the gauge of a sum of
    transition sets is the product of their gauges: a bundle's signs are a product of these.
    """
    beta = problem.beta
    return [
        problem.discretization.node_signs(
            problem.transition_set("0" * i + "1" + "0" * (beta - i - 1))
        )
        for i in range(beta)
    ]


def solve_solid_bundle(
    problem: SolidProblem,
    chi: str,
    k: int,
    shift: float | None = None,
    factorization: str = "auto",
    signs: list[np.ndarray] | None = None,
    **eigen_options,
) -> BundleSpectrum:
    """Eigenpairs of one bundle of a prepared solid.

    ``signs`` are the generators' gauge signs (:func:`solid_generator_signs`), worth computing
    once when several bundles are solved. ``eigen_options`` go to
    :func:`descriptors.linalg.eigen.eigensolve`. The spectrum's ``transition`` is a set of
    triangles.
    """
    S = problem.transition_set(chi)
    node = None
    if signs is not None and "1" in chi:
        node = np.prod([signs[i] for i, c in enumerate(chi) if c == "1"], axis=0)
    A, B = problem.discretization.matrices(S, gauge=node)
    n = problem.discretization.n_dofs
    A, B, keep = problem.restrict(A, B)
    sigma = solid_default_shift(problem) if shift is None else shift
    X0 = eigen_options.pop("X0", None)
    if X0 is not None and keep is not None:
        X0 = np.asarray(X0)[keep]
    if A.shape[0] > DENSE_LIMIT:
        check_memory(A, k=k, what=f"A - sigma B of bundle {chi or '(trivial)'}")
    if "1" not in chi and keep is None:
        # the trivial bundle with Neumann conditions: the constants are an exact eigenspace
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
    """One bundle, without its eigenvectors unless they are kept (the workers' entry)."""
    opts = dict(state["eigen_options"])
    opts.setdefault("analyses", state["analyses"])
    b = solve_solid_bundle(
        state["problem"], chi, state["k"], state["shift"], state["factorization"],
        signs=state["signs"], **opts,
    )  # fmt: skip
    if not state["keep_eigenvectors"]:
        b = replace(b, eigenvectors=None, solver=replace(b.solver, eigenvectors=None))
    return b


def solve_solid_bundles(
    problem: SolidProblem,
    k: int = 50,
    bundles: str | Sequence[str] = "all",
    shift: float | None = None,
    factorization: str = "auto",
    max_beta: int = MAX_ALL_BETA,
    progress=None,
    workers: int | None = None,
    keep_eigenvectors: bool = True,
    **eigen_options,
) -> Spectra:
    """Spectra of the selected bundles of a prepared solid.

    Parameters are those of :func:`descriptors.bundles.solve.solve_bundles` (without
    ``warm_start``): ``k`` eigenpairs per bundle, the selection ``bundles``, the ``shift``
    (default :func:`solid_default_shift`), the ``factorization``, ``max_beta`` for ``"all"``, a
    ``progress(i, n, chi)`` callback, the number of ``workers`` (forked processes sharing the
    prepared solid; default all cores when more than one bundle is solved) and
    ``keep_eigenvectors``.

    Returns
    -------
    Spectra
        Bundles in the order of the selection.
    """
    chis = select_bundles(bundles, problem.beta, max_beta)
    n_workers = check_workers(workers, len(chis))
    state = {
        "problem": problem,
        "k": k,
        "shift": shift,
        "factorization": factorization,
        "keep_eigenvectors": keep_eigenvectors,
        "eigen_options": eigen_options,
        # before the workers fork, so they share them
        "signs": solid_generator_signs(problem) if sum("1" in c for c in chis) > 1 else None,
        "analyses": Analyses(factorizations=len(chis)),
        "parent": os.getpid(),
        "solve_one": _solve_one,
    }
    out = run_bundles(chis, n_workers, workers, state, progress)
    return Spectra(problem, k, tuple(out))


def solid_bundle_spectra(
    V: np.ndarray,
    T: np.ndarray,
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
    """First ``k`` eigenpairs of the Laplacian on each selected real line bundle of a solid.

    Parameters are those of :func:`descriptors.bundles.solid_problem.prepare_solid` and, in
    ``solver_options``, of :func:`solve_solid_bundles`.

    Returns
    -------
    Spectra
    """
    problem = prepare_solid(V, T, order, lengths, generators, root, bc, largest_component)
    return solve_solid_bundles(problem, k, bundles, **solver_options)
