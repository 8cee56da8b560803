"""Holonomy phases of a flat U(1) bundle mapped onto the generators of each mesh.

:func:`descriptors.bundles.holonomy.holonomy_spectrum` takes one phase per generator of *its*
problem,
and every frame, noise draw and remeshing has its own tree–cotree generators. The bundle is
therefore fixed by its holonomies along a basis of reference loops (frame 1's generator loops,
as in the deformation experiment; on a remeshing, those loops transferred with
:func:`experiments.thickening.transfer_loop`). On each mesh, E (row j: the
:func:`~descriptors.discretization.generator_phases.loop_exponents` of reference loop j) is an
integer matrix with
``E a = h`` (mod 1) for the generator phases ``a`` and the reference holonomies ``h``; it must be
unimodular (the loops a basis of H_1 over the integers), and then ``a = E⁻¹ h`` is an integer
transform, well defined mod 1.

The wanted ``h`` is not "t on the tube loop's reference loop, 0 on the others": the tube loop
need not be one of the reference loops (on the synthetic genus-1 surface it is a waypoint
circle, and tree–cotree picks other loops). On frame 1, the rows of the tube loop and the along
loop (completed by reference loops when β > 2, which get phase 0) form an integer matrix M; the
bundle's generator phases there are ``M⁻¹ (t, 0, …)`` and its reference holonomies
``h = t · w`` with the integer vector ``w = E₁ M⁻¹ e₀``. Every mesh then checks that its phases
give t around the tube loop and 0 along the along loop, and the real ends are cross-checked
against the real bundles that :func:`experiments.labelled_spectra.holonomies` (sign gauges, not
``loop_exponents``) labels by their ±1 holonomies ``(−1)^{w_j}`` along the reference loops.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from descriptors.bundles.holonomy import problem_structure
from descriptors.bundles.problem import BundleProblem
from descriptors.discretization.generator_phases import loop_exponents
from descriptors.topology.classes import all_chis, transition_set
from experiments.labelled_spectra import holonomies

# Tolerance on a loop's holonomy phase (mod 1): the phases are integer combinations of t.
PHASE_TOL = 1e-9


class PhaseMappingError(RuntimeError):
    """The reference loops of a mesh do not give a unimodular exponent matrix, or a mapped
    bundle does not have the wanted holonomy."""


# ---------------------------------------------------------------------------------------------
# Phase mapping
# ---------------------------------------------------------------------------------------------


def reference_loops(problem: BundleProblem) -> list[np.ndarray]:
    """Generator loops of a problem, as vertex loops (the basis the deformation experiment uses)."""
    return [np.asarray(g.vertices, dtype=np.int64) for g in problem.generators.generators]


def exponent_matrix(problem: BundleProblem, loops: Sequence[np.ndarray]) -> np.ndarray:
    """Integer holonomy exponents of closed vertex loops with respect to a problem's generators.

    Parameters
    ----------
    problem : BundleProblem
    loops : sequence of (p,) int arrays
        Closed vertex loops of ``problem``'s mesh.

    Returns
    -------
    (len(loops), beta) int64 array
        Row j: the holonomy phase of loop j for generator phases ``a`` is ``row_j · a`` (mod 1).
    """
    S = problem_structure(problem)
    topo = problem.discretization.topo
    rows = [loop_exponents(S, problem.F, topo, lp) for lp in loops]
    return np.asarray(rows, dtype=np.int64).reshape(len(loops), problem.beta)


def integer_inverse(E: np.ndarray, what: str = "exponent matrix") -> np.ndarray:
    """Inverse of a unimodular integer matrix (itself an integer matrix).

    Raises
    ------
    PhaseMappingError
        If ``E`` is not square or its determinant is not ±1.
    """
    E = np.asarray(E, dtype=np.int64)
    if E.ndim != 2 or E.shape[0] != E.shape[1] or E.shape[0] == 0:
        raise PhaseMappingError(f"{what} must be square and non-empty, got shape {E.shape}")
    det = int(round(float(np.linalg.det(E))))
    if abs(det) != 1:
        raise PhaseMappingError(
            f"{what} {E.tolist()} has determinant {det}: the loops are not a basis of H_1 "
            "over the integers, so their holonomies do not determine a flat U(1) bundle"
        )
    inv = np.rint(np.linalg.inv(E)).astype(np.int64)
    if not np.array_equal(E @ inv, np.eye(len(E), dtype=np.int64)):
        raise PhaseMappingError(f"{what} {E.tolist()}: integer inverse failed")
    return inv


def tube_weights(
    problem: BundleProblem,
    ref_loops: Sequence[np.ndarray],
    tube_loop: np.ndarray,
    along_loop: np.ndarray,
) -> np.ndarray:
    """Integer ``w``: the bundle with phase t around the tube has phase ``t·w_j`` on ref loop j.

    The bundle is fixed by phase t around ``tube_loop``, 0 along ``along_loop`` and (β > 2) 0
    along the first reference loops that complete the two to an integer basis of H_1.

    Parameters
    ----------
    problem : BundleProblem
        Frame 1 (the mesh of all three kinds of loops).
    ref_loops : sequence of (p,) int arrays
        A basis of H_1 (usually :func:`reference_loops` of ``problem``).
    tube_loop, along_loop : (p,) int arrays

    Returns
    -------
    (len(ref_loops),) int64 array

    Raises
    ------
    PhaseMappingError
        If the reference loops are not an integer basis, or the tube and along loops cannot be
        completed to one.
    """
    beta = problem.beta
    if beta < 2:
        raise PhaseMappingError(f"need beta >= 2 for a tube and an along loop, got {beta}")
    E1 = exponent_matrix(problem, ref_loops)
    integer_inverse(E1, "frame-1 reference exponent matrix")
    handle = exponent_matrix(problem, [tube_loop, along_loop])
    for extra in itertools.combinations(range(len(ref_loops)), beta - 2):
        M = np.vstack([handle, E1[list(extra)]]) if extra else handle
        if abs(round(float(np.linalg.det(M)))) == 1:
            break
    else:
        raise PhaseMappingError(
            f"tube and along loops (exponents {handle.tolist()}) cannot be completed to an "
            "integer basis of H_1 by reference loops"
        )
    a_unit = integer_inverse(M, "tube/along exponent matrix")[:, 0]  # phases for t = 1
    w = E1 @ a_unit
    if np.all(w % 2 == 0):
        raise PhaseMappingError("the tube loop is null in Z_2 homology: no real bundle flips on it")
    return w


def generator_phases(E_inv: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Generator phases ``a`` in [0, 1) with ``E a = h`` (mod 1), from ``E``'s integer inverse."""
    return np.mod(np.asarray(E_inv, dtype=np.float64) @ np.asarray(h, dtype=np.float64), 1.0)


def loop_phase(problem: BundleProblem, loop: np.ndarray, a: np.ndarray) -> float:
    """Holonomy phase in [0, 1) along a closed vertex loop of the bundle with phases ``a``."""
    return float(np.mod(exponent_matrix(problem, [loop])[0] @ np.asarray(a, float), 1.0))


def circular_gap(x: float, y: float) -> float:
    d = abs(x - y) % 1.0
    return min(d, 1.0 - d)


def real_end_chis(
    problem: BundleProblem, loops: Sequence[np.ndarray], w: np.ndarray
) -> tuple[str, str]:
    """The problem's χ of the real bundles at t = 0 and t = ½.

    Found by the ±1 holonomies along ``loops`` (sign gauges, as the deformation experiment
    labels bundles): all +1 at t = 0, ``(−1)^{w_j}`` at t = ½.
    """
    want = (tuple(1 for _ in w), tuple(int((-1) ** (int(x) % 2)) for x in w))
    found: dict[tuple, str] = {}
    for chi in all_chis(problem.beta):
        sig = holonomies(problem, transition_set(problem.generators, chi), loops)
        if sig in want:
            if sig in found:
                raise PhaseMappingError(f"two real bundles ({found[sig]}, {chi}) share {sig}")
            found[sig] = chi
    missing = [s for s in want if s not in found]
    if missing:
        raise PhaseMappingError(f"no real bundle has the holonomies {missing[0]}")
    return found[want[0]], found[want[1]]
