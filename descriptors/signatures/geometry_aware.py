"""Geometry-aware homology generators: the shortest independent zero sets of first eigenfunctions.

The zero set of the first eigenfunction of a nontrivial bundle χ is a short cycle in the
homology class χ (see :mod:`descriptors.signatures.zero_sets`). Solving several nontrivial
bundles and keeping, shortest first, the zero sets whose classes are independent mod 2 gives a
basis of H_1 made of curves that follow the geometry (the paper's Fig. 5).
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from descriptors.bundles.problem import BundleProblem
from descriptors.bundles.solve import solve_bundles
from descriptors.bundles.workers import check_workers
from descriptors.signatures.zero_sets import ZeroSet, bundle_zero_set
from descriptors.topology.classes import format_chi, parse_chi

log = logging.getLogger(__name__)

#: Default cap on the number of nontrivial bundles of :func:`geometry_aware_generators`.
MAX_BUNDLES = 255


@dataclass(frozen=True)
class GeneratorSelection:
    """Geometry-aware homology generators (the paper's Fig. 5).

    Attributes
    ----------
    zero_sets : tuple of ZeroSet
        Zero sets of the first eigenfunction of each examined nontrivial bundle, in the order
        the bundles were given.
    selected : tuple of int
        Indices into ``zero_sets`` of the kept basis, shortest first.
    complete : bool
        Whether the kept classes span H_1 (``len(selected) == beta``).
    """

    zero_sets: tuple[ZeroSet, ...]
    selected: tuple[int, ...]
    complete: bool


def nontrivial_chis(beta: int, max_bundles: int | None = MAX_BUNDLES) -> list[str]:
    """The nontrivial χ strings, fewest active generators first, at most ``max_bundles``.

    With ``max_bundles`` smaller than ``2**beta - 1`` the bundles of lowest Hamming weight are
    kept (ties in lexicographic order of the active generators); the ``beta`` single-generator
    bundles come first, so a basis can always be formed when ``max_bundles >= beta``.
    """
    if max_bundles is not None and max_bundles < 1:
        raise ValueError(f"max_bundles must be positive, got {max_bundles}")
    out: list[str] = []
    cap = (2**beta - 1) if max_bundles is None else min(max_bundles, 2**beta - 1)
    for w in range(1, beta + 1):
        for active in itertools.combinations(range(beta), w):
            bits = np.zeros(beta, np.int8)
            bits[list(active)] = 1
            out.append(format_chi(bits))
            if len(out) >= cap:
                return out
    return out


def independent_subset(classes: Sequence[np.ndarray], order: Sequence[int]) -> list[int]:
    """Greedy Z2-independent subset: walk ``order`` and keep a class if it is independent.

    Gaussian elimination mod 2 against the kept classes (reduced by their pivots).

    Parameters
    ----------
    classes : sequence of (beta,) 0/1 arrays
    order : sequence of int
        Indices into ``classes`` in the order of preference.

    Returns
    -------
    list of int
        Kept indices, in ``order``.
    """
    pivots: list[tuple[int, np.ndarray]] = []
    kept = []
    for i in order:
        v = np.asarray(classes[i], np.int8) % 2
        for p, row in pivots:
            if v[p]:
                v = v ^ row
        nz = np.flatnonzero(v)
        if nz.size:
            pivots.append((int(nz[0]), v.copy()))
            kept.append(int(i))
    return kept


def geometry_aware_generators(
    problem: BundleProblem,
    bundles: str | Sequence[str] = "all",
    *,
    k: int = 1,
    max_bundles: int | None = MAX_BUNDLES,
    subdivisions: int | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    workers: int | None = None,
    **solver_options,
) -> GeneratorSelection:
    """Shortest independent zero-set cycles of first eigenfunctions (the paper's Fig. 5).

    Parameters
    ----------
    problem : BundleProblem
    bundles : "all" or list / comma-separated string of nontrivial χ
        ``"all"``: the nontrivial bundles from :func:`nontrivial_chis` (capped).
    k : int
        Eigenpairs solved per bundle (the first is used; more can help ARPACK).
    max_bundles : int or None
        Cap on the number of bundles for ``"all"`` (default 255 = all of genus 4; ``None``:
        no cap). Lowest Hamming weight first, see :func:`nontrivial_chis`.
    subdivisions : int, optional
        See :func:`descriptors.signatures.zero_sets.zero_set`.
    progress : callable, optional
        ``progress(i, n, chi)`` once per bundle (see
        :func:`descriptors.bundles.solve.solve_bundles`).
    workers : int, optional
        Processes solving bundles at the same time (default: all cores for more than one
        bundle); see :func:`descriptors.bundles.solve.solve_bundles`.
    **solver_options
        Passed to :func:`descriptors.bundles.solve.solve_bundles` (``shift``, ``factorization``).

    Returns
    -------
    GeneratorSelection
    """
    beta = problem.beta
    if beta == 0:
        raise ValueError("the surface has beta = 0: it has no nontrivial bundle")
    if isinstance(bundles, str) and bundles == "all":
        chis = nontrivial_chis(beta, max_bundles)
    else:
        items = bundles.split(",") if isinstance(bundles, str) else list(bundles)
        chis = []
        for c in items:
            c = c.strip()
            if not parse_chi(c, beta).any():
                raise ValueError(f"bundle {c!r} is trivial: its first eigenfunction has no zeros")
            if c not in chis:
                chis.append(c)
    n_workers = check_workers(workers, len(chis))
    # batches of a few bundles per worker: only one batch's eigenvectors are held at a time,
    # and a worker idles at most once per batch
    size = 8 * n_workers if n_workers > 1 else 1
    zsets = []
    for start in range(0, len(chis), size):
        batch = chis[start : start + size]

        def batch_progress(i, n, chi, start=start):
            if progress is not None:
                progress(start + i, len(chis), chi)

        spec = solve_bundles(
            problem,
            k,
            batch,
            max_beta=beta,
            progress=batch_progress,
            workers=n_workers,
            **solver_options,
        )
        zsets += [bundle_zero_set(problem, b, 0, subdivisions) for b in spec.bundles]
    by_length = sorted(range(len(zsets)), key=lambda i: zsets[i].length)
    kept = independent_subset([z.cls for z in zsets], by_length)
    if len(kept) < beta:
        log.warning(
            "only %d of beta = %d independent classes among the examined bundles", len(kept), beta
        )
    return GeneratorSelection(tuple(zsets), tuple(kept), len(kept) == beta)
