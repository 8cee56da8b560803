"""Flat U(1) bundles: analytic flat tori and cylinders, the 1-D reference, real phases, gauge.

Phases are given per generator; the tests translate them to holonomies along known reference
loops (seam loops, parallel and meridian) with :func:`loop_exponents`, so they do not depend
on which generators the tree–cotree picked.
"""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.holonomy import (
    holonomy_spectrum,
    parse_phases,
    problem_structure,
    real_chi,
)
from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundle
from descriptors.discretization.generator_phases import (
    HolonomyError,
    hermitian_matrices,
    loop_exponents,
    vertex_defects,
)
from descriptors.surfaces.flat_nonorientable import flat_klein_bottle
from descriptors.surfaces.flat_orientable import flat_cylinder, flat_torus
from descriptors.surfaces.seams import seam_loops
from descriptors.surfaces.sturm_liouville import torus_of_revolution_u1_eigenvalues
from descriptors.surfaces.torus_of_revolution import torus_loops, torus_of_revolution

A_T, B_T = 1.0, 1.3
PHASES = np.array([0.2, 0.35])


def flat_torus_u1_eigenvalues(a: float, b: float, h: np.ndarray, k: int) -> np.ndarray:
    """4π²((m₁ + h₁)²/a² + (m₂ + h₂)²/b²), m ∈ Z², the first k."""
    m = np.arange(-12, 13)
    lam = (2 * np.pi * (m[:, None] + h[0]) / a) ** 2 + (2 * np.pi * (m[None, :] + h[1]) / b) ** 2
    return np.sort(lam.ravel())[:k]


def reference_phases(problem, loops, phases) -> np.ndarray:
    """Holonomy phases along the reference loops of the bundle with generator phases."""
    st = problem_structure(problem)
    topo = problem.discretization.topo
    M = np.array([loop_exponents(st, problem.F, topo, lp) for lp in loops])
    return M @ np.asarray(phases), M


def rel_err(lam, ref):
    return float(np.max(np.abs(lam - ref) / np.maximum(np.abs(ref), 1.0)))


def flat_torus_problem(n, order, **kw):
    nx, ny = n, int(round(n * B_T))
    V, F, L = flat_torus(A_T, B_T, nx, ny)
    return prepare(V, F, order=order, lengths=L, **kw), seam_loops("torus", nx, ny)


def test_gauge_is_a_cocycle_and_loops_see_the_generators():
    p, loops = flat_torus_problem(8, 1)
    st = problem_structure(p)
    topo = p.discretization.topo
    assert not vertex_defects(st, p.F, topo).any()
    # across every interior edge, both endpoints' corner phases jump by the edge's crossing
    N = st.corner_exponents.astype(int)
    e = np.flatnonzero(topo.interior)
    f0, f1 = topo.edge_faces[e, 0], topo.edge_faces[e, 1]
    for end in (0, 1):
        v = topo.edges[e, end]
        c0 = np.argmax(p.F[f0] == v[:, None], axis=1)
        c1 = np.argmax(p.F[f1] == v[:, None], axis=1)
        assert np.array_equal(N[f1, c1] - N[f0, c0], st.crossings[e])
    # the seam loops form a basis: the exponent matrix is unimodular
    _, M = reference_phases(p, loops, PHASES)
    assert abs(round(np.linalg.det(M))) == 1
    # every generator crosses exactly the edges of its transition set
    S = np.asarray(p.generators.edge_sets.todense()).T.astype(bool)
    assert np.array_equal(st.crossings != 0, S & topo.interior[:, None])


def test_matrices_are_hermitian_and_positive_definite():
    p, _ = flat_torus_problem(6, 2)
    A, B = hermitian_matrices(problem_structure(p), p.discretization, PHASES)
    assert abs(A - A.conj().T).max() < 1e-14 and abs(B - B.conj().T).max() < 1e-14
    assert np.linalg.eigvalsh(A.toarray())[0] > 1e-3


@pytest.mark.parametrize(
    "order, levels, expected, final",
    [
        (1, (12, 24, 48), 2.0, 1.5e-2),
        (2, (6, 12, 24), 4.0, 3e-4),
        (3, (4, 8, 16), 6.0, 1e-5),
    ],
)
def test_flat_torus_converges_to_the_analytic_spectrum(order, levels, expected, final):
    k = 12
    errs, hs = [], []
    for n in levels:
        p, loops = flat_torus_problem(n, order)
        h, _ = reference_phases(p, loops, PHASES)
        s = holonomy_spectrum(p, PHASES, k)
        errs.append(rel_err(s.eigenvalues, flat_torus_u1_eigenvalues(A_T, B_T, h, k)))
        hs.append(1.0 / n)
    rate = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    # measured: P1 1.87, P2 3.78, P3 5.91 (pre-asymptotic at the coarsest level)
    assert abs(rate - expected) < 0.35, (errs, rate)
    assert errs[-1] < final, errs


@pytest.mark.parametrize("order", [1, 2, 3])
def test_real_phases_equal_the_real_bundles(order):
    p, _ = flat_torus_problem({1: 16, 2: 8, 3: 6}[order], order)
    k = 12
    for chi in ("00", "10", "01", "11"):
        real = solve_bundle(p, chi, k).eigenvalues
        a = [0.5 * int(c) for c in chi]
        c = holonomy_spectrum(p, a, k, force_complex=True, keep_eigenvectors=False)
        assert not c.real
        assert rel_err(c.eigenvalues, real) < 1e-10, chi
        # the default path takes the real solver for real phases
        assert holonomy_spectrum(p, a, k).chi == chi


def test_periodicity_and_symmetry():
    p, _ = flat_torus_problem(12, 1)
    k = 10
    ref = holonomy_spectrum(p, PHASES, k).eigenvalues
    for other in (PHASES + 1, PHASES - 3, -PHASES, 1 - PHASES):
        lam = holonomy_spectrum(p, other, k).eigenvalues
        assert rel_err(lam, ref) < 1e-9
    # a phase of one generator only: a -> -a (mod 1) as well
    lam1 = holonomy_spectrum(p, [0.3, 0.0], k).eigenvalues
    lam2 = holonomy_spectrum(p, [0.7, 0.0], k).eigenvalues
    assert rel_err(lam1, lam2) < 1e-9


@pytest.mark.parametrize("kw", [{"generators": "bfs"}, {"root": 37}])
def test_gauge_invariance_under_another_generator_basis(kw):
    k = 10
    p1, loops = flat_torus_problem(12, 2)
    p2, _ = flat_torus_problem(12, 2, **kw)
    h, _ = reference_phases(p1, loops, PHASES)
    _, M2 = reference_phases(p2, loops, PHASES)
    # the same holonomies along the seam loops, in the other basis
    a2 = np.linalg.solve(M2, h)
    lam1 = holonomy_spectrum(p1, PHASES, k).eigenvalues
    lam2 = holonomy_spectrum(p2, a2, k).eigenvalues
    assert rel_err(lam1, lam2) < 1e-9


def test_cylinder_with_dirichlet_ends():
    circ, height, k = 1.0, 0.6, 10
    V, F, L = flat_cylinder(circ, height, 36, 24)
    p = prepare(V, F, order=3, lengths=L, bc="dirichlet")
    assert p.beta == 1
    a = 0.3
    st = problem_structure(p)
    # the circle y = 0 shifted one row up is a closed vertex loop around the cylinder
    circle = np.arange(36) * 25 + 1
    (e,) = loop_exponents(st, p.F, p.discretization.topo, circle)
    assert abs(e) == 1
    s = holonomy_spectrum(p, [a], k)
    m = np.arange(-8, 9)[:, None] + a
    n = np.arange(1, 8)[None, :]
    ref = np.sort(((2 * np.pi * m / circ) ** 2 + (np.pi * n / height) ** 2).ravel())[:k]
    assert rel_err(s.eigenvalues, ref) < 1e-6
    # eigenvectors vanish on the Dirichlet nodes
    assert np.abs(s.eigenvectors[p.dirichlet_dofs]).max() == 0.0


def torus_u1_error(nu, nv, R=1.0, r=0.4, k=12, shift=0.0):
    V, F = torus_of_revolution(R, r, nu, nv)
    p = prepare(V, F, order=2)
    h, M = reference_phases(p, torus_loops(nu, nv), PHASES)
    assert abs(round(np.linalg.det(M))) == 1
    s = holonomy_spectrum(p, PHASES, k)
    ref = torus_of_revolution_u1_eigenvalues(R, r, (h[0] + shift, h[1]), k, n_elements=160)
    return rel_err(s.eigenvalues, ref)


def test_torus_of_revolution_against_the_1d_reference():
    coarse, fine = torus_u1_error(48, 20), torus_u1_error(96, 40)
    # the polyhedral torus differs from the smooth one at O(h²): halving h divides the error
    # by about 4
    assert fine < 4e-3 and coarse / fine > 3.0, (coarse, fine)
    # a wrong holonomy is far off at the same resolution
    assert torus_u1_error(48, 20, shift=0.05) > 3 * coarse


def test_eigenvectors_are_orthonormal_eigenpairs():
    p, _ = flat_torus_problem(16, 1)
    s = holonomy_spectrum(p, PHASES, 8)
    A, B = hermitian_matrices(problem_structure(p), p.discretization, s.phases)
    X = s.eigenvectors
    assert np.abs(X.conj().T @ (B @ X) - np.eye(8)).max() < 1e-9
    R = A @ X - (B @ X) * s.eigenvalues[None, :]
    assert np.abs(R).max() < 1e-7 * s.eigenvalues.max()
    assert s.residuals.max() < 1e-8


def test_non_orientable_accepts_real_phases_only():
    V, F, L = flat_klein_bottle(1.0, 1.2, 8, 10)
    p = prepare(V, F, lengths=L)
    a = [0.5] + [0.0] * (p.beta - 1)
    s = holonomy_spectrum(p, a, 6)
    assert s.real and np.allclose(s.eigenvalues, solve_bundle(p, s.chi, 6).eigenvalues)
    with pytest.raises(HolonomyError, match="orientable"):
        holonomy_spectrum(p, [0.25] + [0.0] * (p.beta - 1), 6)


@pytest.mark.parametrize(
    "phases, match",
    [
        ("0.1", "beta = 2"),
        ("0.1,0.2,0.3", "beta = 2"),
        ("0.1,nan", "finite"),
        ("0.1,abc", "not a number"),
        ([0.1, np.inf], "finite"),
        ("", "beta = 2"),
    ],
)
def test_bad_phases(phases, match):
    with pytest.raises(HolonomyError, match=match):
        parse_phases(phases, 2)


def test_phase_parsing_and_real_detection():
    assert np.allclose(parse_phases("1.25, -0.5", 2), [0.25, 0.5])
    assert real_chi(np.array([0.0, 0.5])) == "01"
    assert real_chi(np.array([1.0 - 1e-14, 0.5])) == "01"
    assert real_chi(np.array([0.25, 0.5])) is None
