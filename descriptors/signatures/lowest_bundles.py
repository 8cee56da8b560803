"""The m nontrivial line bundles of lowest first eigenvalue, found with polynomially many solves.

For a surface of large β the 2^β bundles cannot all be solved, but the set of values
{λ₀(χ) : χ ∈ Z₂^β} is a property of the surface: a change of generator basis is a linear
bijection of Z₂^β that permutes the bundles without changing their spectra. "The m nontrivial
bundles of lowest λ₀" is therefore a basis-independent selection, and their spectra give a
multi-bundle descriptor for any β.

:func:`lowest_bundles` looks for them in three steps, solving λ₀ of one bundle at a time (one
factorization and one eigenpair each; every χ is solved at most once):

1. *Basis reduction.* Low bundles come in subspaces (sums of the classes of a few short
   curves), which a tree–cotree basis need not be aligned with: in the generators' own
   coordinates a low bundle can be several flips away from every other low one. Starting from
   the generators, a basis vector is replaced by its sum with another one whenever that sum has
   a lower λ₀ (the Z₂ analogue of Lagrange–Gauss lattice reduction), for up to
   ``reduce_sweeps`` sweeps over the pairs and at most 4β replacements.
2. *Best-first search.* Among the bundles solved so far, the lowest not yet expanded of the
   current ``width`` best is expanded: its sums with every generator, every reduced basis
   vector and every one of the ``width`` best are solved. A round stops when the ``width`` best
   are all expanded, or after ``max_expansions`` expansions.
3. *Re-basing.* The lowest linearly independent bundles solved so far (greedy, as for a
   matroid) become the basis of the next round, up to ``rounds`` rounds or until the basis
   no longer changes.

Solves are bounded by β(β+1)/2 + 4β(β−1) for the reduction and ``rounds`` ·
``max_expansions`` · (2β + ``width``) for the search: O(β² + m β + m²) with the defaults
``width = 2m``, ``max_expansions = 2 width``, ``rounds = 3`` (:func:`evaluation_bound`).

The search is a heuristic (exactness would need the whole of Z₂^β in the worst case). Against
enumeration of all 2^β bundles (β ≤ 10, docs/retrieval.md) it finds the true m lowest in most
cases; where it does not, it misses bundles inside a cluster of close λ₀ (the i-th λ₀ returned
is never below the true i-th), and only then can the result depend on the generators.

:func:`lowest_descriptor` turns their spectra into the analogue of the ``pooled`` Shape-DNA
form (:mod:`descriptors.signatures.shape_dna`): the trivial block, then the first k eigenvalues of
each
of the m bundles merged and sorted. Like ``pooled`` it does not depend on which bundle is which,
so it needs no labels (none would be basis-independent) and is continuous under deformation
except where the m-th and (m+1)-th bundles swap.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from descriptors.bundles.problem import BundleProblem
from descriptors.bundles.solve import Spectra, generator_signs, solve_bundle
from descriptors.signatures.geometry_aware import independent_subset
from descriptors.signatures.shape_dna import DescriptorParams, ShapeDNA, shape_dna
from descriptors.topology.classes import parse_chi


@dataclass(frozen=True)
class LowestBundles:
    """Result of :func:`lowest_bundles`.

    Attributes
    ----------
    chis : tuple of str
        The m bundles found, by ascending λ₀ (ties by χ string).
    lambda0 : (m,) array
        Their first eigenvalues (raw, not normalized).
    evaluations : int
        Bundles whose λ₀ was solved.
    expansions : int
        Candidates whose neighbours were solved (summed over the rounds).
    converged : bool
        The last round ended with its ``width`` best all expanded (it did not stop on
        ``max_expansions``).
    seconds : float
        Wall time of the search.
    """

    chis: tuple[str, ...]
    lambda0: np.ndarray
    evaluations: int
    expansions: int
    converged: bool
    seconds: float


# caps the basis reduction at O(β) replacements, hence O(β²) solves; 2 was worse and 8 no
# better than 4 in the measured cases
MAX_REPLACEMENTS_PER_GENERATOR = 4


def _xor(a: str, b: str) -> str:
    return "".join("1" if x != y else "0" for x, y in zip(a, b, strict=True))


def evaluation_bound(
    beta: int,
    m: int,
    width: int | None = None,
    max_expansions: int | None = None,
    rounds: int = 3,
) -> int:
    """Upper bound of the λ₀ solves of :func:`lowest_bundles` with these parameters.

    β(β+1)/2 for the generators and their pairs, (β − 1) per basis replacement (at most
    :data:`MAX_REPLACEMENTS_PER_GENERATOR` · β), and 2β + ``width`` per expansion (at most
    ``max_expansions`` per round): O(β² + m β + m²) with the defaults.
    """
    m = min(m, 2**beta - 1)
    width = min(2 * m if width is None else max(width, m), 2**beta - 1)
    expansions = 2 * width if max_expansions is None else max_expansions
    reduction = beta * (beta + 1) // 2 + MAX_REPLACEMENTS_PER_GENERATOR * beta * (beta - 1)
    return min(2**beta - 1, reduction + rounds * expansions * (2 * beta + width))


def _greedy_basis(chis: list[str], beta: int) -> list[str]:
    """The first ``beta`` linearly independent χ of ``chis`` (Gaussian elimination over Z₂)."""
    kept = independent_subset([parse_chi(c, beta) for c in chis], range(len(chis)))
    return [chis[i] for i in kept[:beta]]


def search_lowest(
    beta: int,
    m: int,
    evaluate,
    width: int | None = None,
    max_expansions: int | None = None,
    reduce_sweeps: int = 3,
    rounds: int = 3,
) -> tuple[dict[str, float], list[str], int, bool]:
    """The search of :func:`lowest_bundles` on any function ``evaluate(chi) -> float``.

    Returns the λ₀ of every χ evaluated, the m best χ, the number of expansions (all rounds),
    and whether the search converged (see :class:`LowestBundles`). Separate from the
    eigensolves so that it can be checked against tabulated λ₀.
    """
    m = min(m, 2**beta - 1)
    width = min(2 * m if width is None else max(width, m), 2**beta - 1)
    max_expansions = 2 * width if max_expansions is None else max_expansions
    lam: dict[str, float] = {}

    def value(chi: str) -> float:
        if "1" not in chi:
            return np.inf  # the trivial bundle is not a candidate
        if chi not in lam:
            lam[chi] = float(evaluate(chi))
        return lam[chi]

    def best(n: int) -> list[str]:
        # ties broken by the χ string only so that the output is deterministic
        return sorted(lam, key=lambda c: (lam[c], c))[:n]

    generators = ["0" * i + "1" + "0" * (beta - i - 1) for i in range(beta)]
    basis = list(generators)
    for b in basis:
        value(b)
    replacements = 0
    max_replacements = MAX_REPLACEMENTS_PER_GENERATOR * beta
    for _ in range(reduce_sweeps):
        changed = False
        for i in range(beta):
            for j in range(beta):
                if i == j or replacements >= max_replacements:
                    continue
                s = _xor(basis[i], basis[j])
                # replacing the larger of the two keeps the basis a basis and lowers its sum
                if lam[basis[i]] >= lam[basis[j]] and value(s) < lam[basis[i]]:
                    basis[i] = s
                    replacements += 1
                    changed = True
        if not changed:
            break
    expanded: set[str] = set()
    converged = False
    total = 0
    for round_ in range(rounds):
        while True:
            front = best(width)
            todo = [c for c in front if c not in expanded]
            if not todo:
                converged = True
                break
            if len(expanded) >= max_expansions:
                converged = False
                break
            chi = todo[0]
            expanded.add(chi)
            total += 1
            # the reduced basis finds sums of low bundles; the generators keep the single
            # flips that the reduction replaced
            for other in (*generators, *basis, *front):
                value(_xor(chi, other))
        if not converged or round_ == rounds - 1:
            break
        # the lowest independent bundles found so far (greedy, as for a matroid) are the
        # best-aligned basis known: search again in it, with every candidate unexpanded
        new_basis = _greedy_basis(best(len(lam)), beta)
        if new_basis == basis:
            break
        basis = new_basis
        expanded.clear()
        converged = False
    return lam, best(m), total, converged


def lowest_bundles(
    problem: BundleProblem,
    m: int = 8,
    width: int | None = None,
    max_expansions: int | None = None,
    reduce_sweeps: int = 3,
    rounds: int = 3,
    signs: list[np.ndarray] | None = None,
    **eigen_options,
) -> LowestBundles:
    """The ``m`` nontrivial bundles of lowest λ₀, by basis reduction and best-first search.

    Parameters
    ----------
    problem : BundleProblem
        A prepared mesh (:func:`descriptors.bundles.problem.prepare`) with β ≥ 1.
    m : int
        Bundles wanted; at most 2^β − 1 (all nontrivial bundles) are returned.
    width : int, optional
        Candidates kept in the search front (default ``2 m``, at least ``m``).
    max_expansions : int, optional
        Stop after this many expansions in one round (default ``2 width``).
    reduce_sweeps : int
        Sweeps of the basis reduction (0: search in the generators' own basis).
    rounds : int
        Searches, each in the greedy basis of the bundles found by the previous one.
    signs : list of arrays, optional
        Gauge signs of the generators (:func:`descriptors.bundles.solve.generator_signs`); computed
        here when not given.
    **eigen_options
        Passed to :func:`descriptors.bundles.solve.solve_bundle` (``method``, ``tol``, ...).

    Returns
    -------
    LowestBundles

    Raises
    ------
    ValueError
        If β = 0 or ``m`` < 1.
    """
    beta = problem.beta
    if beta < 1:
        raise ValueError("a surface with beta = 0 has no nontrivial bundle")
    if m < 1:
        raise ValueError(f"m must be positive, got {m}")
    t0 = time.perf_counter()
    if signs is None:
        signs = generator_signs(problem)

    def evaluate(chi: str) -> float:
        # k = 1 is the cheapest solve (measured: 0.12 s vs 0.33 s for k = 51 on 14k vertices)
        return solve_bundle(problem, chi, 1, signs=signs, **eigen_options).eigenvalues[0]

    lam, chosen, expansions, converged = search_lowest(
        beta, m, evaluate, width, max_expansions, reduce_sweeps, rounds
    )
    return LowestBundles(
        chis=tuple(chosen),
        lambda0=np.array([lam[c] for c in chosen]),
        evaluations=len(lam),
        expansions=expansions,
        converged=converged,
        seconds=time.perf_counter() - t0,
    )


def lowest_descriptor(
    spectra: Spectra,
    chis: tuple[str, ...] | list[str],
    k: int,
    normalization: str = "area",
    reweight: bool = False,
) -> ShapeDNA:
    """Pooled Shape-DNA of the trivial bundle and the bundles ``chis``, form ``lowest-M``.

    Parameters
    ----------
    spectra : Spectra
        Must contain the trivial bundle and every χ of ``chis`` with enough eigenvalues (as
        for :func:`descriptors.signatures.shape_dna.shape_dna`).
    chis : sequence of str
        The nontrivial bundles to pool, normally :attr:`LowestBundles.chis`.
    k : int
        Values per bundle.
    normalization : {"area", "weyl", "none"}
    reweight : bool
        Divide value i of each block by i (the pooled block counts as one block, as in the
        ``pooled`` form).

    Returns
    -------
    ShapeDNA
        ``k · (1 + len(chis))`` values; ``params.form`` is ``"lowest-M"``, M = ``len(chis)``.
    """
    d = shape_dna(spectra, k, "pooled", normalization, reweight, bundles=list(chis))
    params = DescriptorParams(**{**d.params.as_dict(), "form": f"lowest-{len(chis)}"})
    return ShapeDNA(params, d.values)
