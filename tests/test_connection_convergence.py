"""Connection Laplacians under refinement: observed orders, a 1-D reference and geometry-central.

Orders are measured as ``log2(e_h / e_{h/2})`` of the largest relative error of the first
eigenvalues. On the icosphere the polyhedral geometry is itself an O(h²) approximation, so
every element order converges at O(h²) there; on the flat tori (exact geometry) P2 and P3 reach
O(h⁴) and O(h⁶). The torus of revolution is checked against separation of variables solved
here with a Fourier basis, and the icosphere against geometry-central's connection Laplacian
(potpourri3d), which converges to the same limit.
"""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.connection_spectrum import connection_spectrum
from descriptors.bundles.holonomy import problem_structure
from descriptors.bundles.problem import prepare
from descriptors.discretization.generator_phases import loop_exponents
from descriptors.surfaces.connection_references import revolution_connection_eigenvalues
from descriptors.surfaces.flat_orientable import flat_torus
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_loops, torus_of_revolution
from tests.connection_reference import (
    geometry_central_spectrum,
    landau_levels,
    rel_err,
    sphere_eigenvalues,
)

A_T, B_T = 1.0, 1.3


def orders(errors: list[float]) -> np.ndarray:
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


@pytest.mark.parametrize("N, D", [(1, 0), (0, 1)])
def test_sphere_p1_converges_at_second_order(N, D):
    errors = []
    for level in (2, 3, 4):
        V, F = sphere(level)
        s = connection_spectrum(prepare(V, F), N, D, k=16)
        errors.append(rel_err(s.eigenvalues, sphere_eigenvalues(2 * N + D, 16)))
    # measured: 0.126, 0.031, 0.0076 for TM (orders 2.04, 2.01)
    assert np.all((orders(errors) > 1.85) & (orders(errors) < 2.2)), errors


@pytest.mark.parametrize(
    "order, sizes, expected",
    [(1, (8, 16, 32), 2.0), (2, (6, 12, 24), 4.0), (3, (4, 8, 16), 6.0)],
)
def test_flat_torus_landau_orders(order, sizes, expected):
    errors = []
    for n in sizes:
        V, F, L = flat_torus(A_T, B_T, n, int(round(n * B_T)))
        p = prepare(V, F, order=order, lengths=L)
        s = connection_spectrum(p, 0, 2, "0.3,0.7", k=6)
        errors.append(rel_err(s.eigenvalues, landau_levels(2, A_T * B_T, 6)))
    obs = orders(errors)
    assert np.all(np.abs(obs - expected) < 0.1 * expected + 0.2), (errors, obs)


@pytest.mark.parametrize("N", [1, 2, 4])
def test_torus_of_revolution_against_separation_of_variables(N):
    R, r = 1.0, 0.4
    ref = revolution_connection_eigenvalues(R, r, N, 20)
    errors = []
    for nu in (40, 80):
        V, F = torus_of_revolution(R, r, nu, int(nu * r / R))
        s = connection_spectrum(prepare(V, F), N, 0, k=20)
        errors.append(rel_err(s.eigenvalues, ref))
    # measured at 80 × 32: 0.014 (N = 1), 0.018 (2), 0.025 (4); order 2.00 each
    assert errors[1] < 3e-2
    assert 1.85 < orders(errors)[0] < 2.2, errors


def test_tangent_bundle_with_flat_holonomy_on_the_torus_of_revolution():
    """TM ⊗ flat: antiperiodic along the parallel, holonomy e^{0.6πi} around the meridian.

    The profile is symmetric (s → −s with m → −m), so the sign convention of the meridian's
    holonomy does not matter, and ½ along the parallel has none.
    """
    R, r, h = 1.0, 0.4, np.array([0.5, 0.3])
    ref = revolution_connection_eigenvalues(R, r, 1, 16, h=(h[0], h[1]))
    errors = []
    for nu in (40, 80):
        nv = int(nu * r / R)
        p = prepare(*torus_of_revolution(R, r, nu, nv))
        st = problem_structure(p)
        topo = p.discretization.topo
        M = np.array([loop_exponents(st, p.F, topo, lp) for lp in torus_loops(nu, nv)])
        phases = np.mod(np.linalg.solve(M, h), 1.0)
        s = connection_spectrum(p, 1, 0, phases, k=16)
        errors.append(rel_err(s.eigenvalues, ref))
    assert errors[1] < 2e-2
    assert 1.85 < orders(errors)[0] < 2.2, errors


@pytest.mark.parametrize("N", [1, 2])
def test_agrees_with_geometry_central_under_refinement(N):
    diffs = []
    for level in (3, 4):
        V, F = sphere(level)
        ours = connection_spectrum(prepare(V, F), N, 0, k=16).eigenvalues
        theirs = geometry_central_spectrum(V, F, N, 16)
        assert rel_err(theirs, sphere_eigenvalues(2 * N, 16)) < 0.03
        diffs.append(rel_err(ours, theirs))
    # measured for N = 1: 0.055 and 0.014, both O(h²) approximations of one limit
    assert diffs[1] < 0.02 and diffs[0] / diffs[1] > 3.5, diffs


@pytest.mark.slow
def test_agrees_with_geometry_central_on_the_fine_icosphere():
    V, F = sphere(5)
    ours = connection_spectrum(prepare(V, F), 1, 0, k=16).eigenvalues
    theirs = geometry_central_spectrum(V, F, 1, 16)
    assert rel_err(ours, theirs) < 5e-3
