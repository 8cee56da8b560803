"""Connection Laplacians: the representation, and spectra against closed forms.

References not computed with the code under test: the unit sphere's tangent powers and
monopole harmonics (``l(l+1) − (d/2)²``, ``l = |d|/2, |d|/2 + 1, …``, multiplicity ``2l + 1``
for total degree ``d``), the Landau levels of a flat torus (``(2j + 1) 2π|D| / area``, each
``|D|`` times, whatever the flat holonomy), the flat U(1) bundles of
:mod:`descriptors.bundles.holonomy` (their own assembly) and interior angle defects from
libigl's angles.
"""

from __future__ import annotations

import igl
import numpy as np
import pytest

from descriptors.bundles.connection_spectrum import (
    BundleDegreeError,
    connection_spectrum,
    parse_integer,
    problem_connection,
)
from descriptors.bundles.holonomy import holonomy_spectrum, problem_structure
from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundle
from descriptors.discretization.connection import face_holonomy_defect, gauge_connection
from descriptors.discretization.connection_assembly import connection_matrices
from descriptors.discretization.connection_element import connection_local_matrices
from descriptors.discretization.lagrange_triangle import lagrange_basis, node_barycentrics
from descriptors.discretization.transport import phase_gauge
from descriptors.linalg.eigen import eigensolve
from descriptors.surfaces.flat_nonorientable import flat_moebius_strip
from descriptors.surfaces.flat_orientable import flat_cylinder, flat_torus
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from tests.connection_reference import landau_levels, rel_err, sphere_eigenvalues

A_T, B_T = 1.0, 1.3


@pytest.fixture(scope="module")
def sphere3():
    V, F = sphere(3)
    return prepare(V, F)


@pytest.fixture(scope="module")
def torus():
    V, F = torus_of_revolution(1.0, 0.4, 24, 12)
    return prepare(V, F)


def flat_torus_problem(n: int, order: int):
    V, F, L = flat_torus(A_T, B_T, n, int(round(n * B_T)))
    return prepare(V, F, order=order, lengths=L)


# --- the representation ----------------------------------------------------------------------


@pytest.mark.parametrize("N, D", [(1, 0), (2, 0), (4, 0), (0, 3), (1, -2)])
def test_connections_close_up_with_the_degree(sphere3, torus, N, D):
    for p in (sphere3, torus):
        conn = problem_connection(p, N, D)
        assert np.abs(face_holonomy_defect(p.F, p.discretization.topo, conn)).max() < 1e-9
        chi = p.info.euler_characteristic
        assert conn.curvature.sum() / (2 * np.pi) == pytest.approx(N * chi + D, abs=1e-9)


def test_levi_civita_curvature_is_the_interior_angle_defect():
    # a spherical cap: the boundary vertices carry no curvature
    V, F = sphere(3)
    F = F[V[F].mean(axis=1)[:, 2] < 0.5]
    used = np.unique(F)
    remap = np.full(len(V), -1)
    remap[used] = np.arange(len(used))
    V, F = V[used], remap[F]
    p = prepare(V, F)
    conn = problem_connection(p, 1, 0)
    angles = igl.internal_angles(V, F)
    theta = np.bincount(F.ravel(), weights=angles.ravel(), minlength=len(V))
    boundary = np.zeros(len(V), dtype=bool)
    boundary[np.unique(igl.boundary_facets(F)[0])] = True
    defect = (2 * np.pi - theta)[~boundary].sum()
    assert conn.curvature.sum() == pytest.approx(defect, rel=1e-12)
    assert np.abs(face_holonomy_defect(p.F, p.discretization.topo, conn)).max() < 1e-12


def test_flat_connection_matrices_equal_the_gauge_assembly(torus):
    d = torus.discretization
    st = problem_structure(torus)
    g = phase_gauge(st.corner_exponents, st.crossings, d.topo, 1, np.array([0.2, 0.35]))
    A, B = connection_matrices(d, gauge_connection(torus.F, d.topo, g))
    A0, B0 = d.matrices(gauge=g)
    assert abs(A - A0).max() < 1e-13 * abs(A0).max()
    assert abs(B - B0).max() < 1e-13 * abs(B0).max()


@pytest.mark.parametrize("order", [1, 2, 3])
def test_local_matrices_series_against_direct_quadrature(order):
    """The power series in Ω against a direct 30 × 30-point integration of its definition."""
    rng = np.random.default_rng(order)
    P = rng.normal(size=(3, 2))
    if _cross2(P[1] - P[0], P[2] - P[0]) < 0:  # counterclockwise rows
        P = P[[0, 2, 1]]
    L = np.linalg.norm(P[[1, 2, 0]] - P[[2, 0, 1]], axis=1)[None]
    area = np.array([0.5 * abs(_cross2(P[1] - P[0], P[2] - P[0]))])
    for omega in (0.05, 0.8, 3.0):
        K, M = connection_local_matrices(L, np.array([omega]), order, area)
        Kd, Md = _direct_local_matrices(P, omega, order)
        assert np.abs(K[0] - Kd).max() < 1e-11 * np.abs(Kd).max()
        assert np.abs(M[0] - Md).max() < 1e-11 * np.abs(Md).max()
        assert np.abs(K[0] - K[0].conj().T).max() < 1e-13 * np.abs(Kd).max()


def _cross2(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _direct_local_matrices(P: np.ndarray, omega: float, order: int):
    """∫⟨(d + iA) b_p, (d + iA) b_q⟩ and ∫ conj(b_p) b_q in Cartesian coordinates."""
    t, wt = np.polynomial.legendre.leggauss(30)
    x, wx = (t + 1) / 2, wt / 2
    X, Y = np.meshgrid(x, x, indexing="ij")
    l1, l2 = X.ravel(), ((1 - X) * Y).ravel()
    lam = np.column_stack([1 - l1 - l2, l1, l2])
    area = 0.5 * abs(_cross2(P[1] - P[0], P[2] - P[0]))
    w = (np.outer(wx, wx) * (1 - X)).ravel() * 2 * area
    pts = lam @ P
    c = P.mean(axis=0)
    B = omega / area  # constant field; radial gauge A = −(B/2) (x − c) × dx
    Ax = np.column_stack([(B / 2) * (pts[:, 1] - c[1]), -(B / 2) * (pts[:, 0] - c[0])])
    J = np.column_stack([P[1] - P[0], P[2] - P[0]])  # d x / d(λ1, λ2)
    Jinv = np.linalg.inv(J)
    nodes = node_barycentrics(order) @ P
    vals, grads = [], []
    for k, poly in enumerate(lagrange_basis(order)):
        phi = sum(cf * np.prod(lam ** np.array(e), axis=1) for e, cf in poly.items())
        dphi = np.zeros((len(lam), 3))
        for e, cf in poly.items():
            for a in range(3):
                if e[a]:
                    d = np.array(e)
                    d[a] -= 1
                    dphi[:, a] += cf * e[a] * np.prod(lam**d, axis=1)
        # d/dλ1, d/dλ2 with λ0 = 1 − λ1 − λ2, then Cartesian
        g = np.column_stack([dphi[:, 1] - dphi[:, 0], dphi[:, 2] - dphi[:, 0]]) @ Jinv
        r0 = nodes[k] - c
        r = pts - c
        theta = (B / 2) * (r0[0] * r[:, 1] - r0[1] * r[:, 0])  # transport from the node
        dtheta = (B / 2) * np.array([-r0[1], r0[0]])
        e = np.exp(1j * theta)
        vals.append(e * phi)
        grads.append(e[:, None] * (g + 1j * phi[:, None] * (dtheta[None] + Ax)))
    vals, grads = np.array(vals), np.array(grads)
    K = np.einsum("x,pxa,qxa->pq", w, grads.conj(), grads)
    M = np.einsum("x,px,qx->pq", w, vals.conj(), vals)
    return K, M


def test_parse_integer():
    assert parse_integer("2", "N") == 2 and parse_integer(-3.0, "D") == -3
    for bad in ("1.5", "nan", "inf", "two", "", True, 0.5, float("nan")):
        with pytest.raises(BundleDegreeError):
            parse_integer(bad, "N")


def test_non_orientable_surface_is_refused():
    V, F, L = flat_moebius_strip(1.0, 0.5, 12, 4)
    p = prepare(V, F, lengths=L)
    for N, D in ((1, 0), (0, 1)):
        with pytest.raises(BundleDegreeError, match="orientable"):
            connection_spectrum(p, N, D, k=4)
    # no curvature: the real bundles
    s = connection_spectrum(p, 0, 0, "0.5", k=4)
    ref = solve_bundle(p, "1", 4)
    assert np.abs(s.eigenvalues - ref.eigenvalues).max() < 1e-10
    assert s.chi == "1"


# --- against the flat bundles ----------------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2, 3])
def test_no_curvature_gives_the_flat_bundles(torus, order):
    V, F = torus_of_revolution(1.0, 0.4, 24, 12)
    p = torus if order == 1 else prepare(V, F, order=order)
    for phases in ([0.2, 0.35], [0.5, 0.0], [0.0, 0.0]):
        s = connection_spectrum(p, 0, 0, phases, k=12)
        h = holonomy_spectrum(p, phases, 12, force_complex=True)
        assert np.abs(s.eigenvalues - h.eigenvalues).max() < 1e-10 * h.eigenvalues.max()


def test_tangent_bundle_of_flat_surfaces_is_trivial():
    p = flat_torus_problem(10, 1)
    s = connection_spectrum(p, 1, 0, k=10)
    h = solve_bundle(p, "00", 10)
    assert np.abs(s.eigenvalues - h.eigenvalues).max() < 1e-10 * h.eigenvalues.max()
    V, F, L = flat_cylinder(1.0, 0.7, 10, 7)
    for bc in ("neumann", "dirichlet"):
        p = prepare(V, F, lengths=L, bc=bc)
        s = connection_spectrum(p, 4, 0, k=10)
        h = solve_bundle(p, "0", 10)
        assert np.abs(s.eigenvalues - h.eigenvalues).max() < 1e-10 * h.eigenvalues.max()


@pytest.mark.parametrize("order", [1, 2])
def test_gauge_invariance(torus, order):
    V, F = torus_of_revolution(1.0, 0.4, 24, 12)
    p = torus if order == 1 else prepare(V, F, order=order)
    conn = problem_connection(p, 1, 3, np.array([0.2, 0.35]))
    rng = np.random.default_rng(7)
    turned = conn.gauge_transform(p.discretization.topo.edges, rng.uniform(0, 2 * np.pi, len(V)))
    lam = [
        eigensolve(*connection_matrices(p.discretization, c), 12, -0.1).eigenvalues
        for c in (conn, turned)
    ]
    assert np.abs(lam[0] - lam[1]).max() < 1e-10 * lam[0].max()


# --- analytic spectra ------------------------------------------------------------------------


@pytest.mark.parametrize("N, D", [(1, 0), (2, 0), (0, 1), (0, -1), (0, 3), (1, -2), (1, 1)])
def test_unit_sphere_spectra(N, D):
    V, F = sphere(4)
    s = connection_spectrum(prepare(V, F), N, D, k=16)
    ref = sphere_eigenvalues(2 * N + D, 16)
    # P1 on the 2562-vertex icosphere: about 0.8 % (second order, see the convergence tests)
    assert rel_err(s.eigenvalues, ref) < 1.2e-2
    # multiplicities: each cluster of the reference is a cluster of the spectrum
    for value in np.unique(ref):
        group = s.eigenvalues[ref == value]
        assert group.max() - group.min() < 1e-2 * max(value, 1.0)


@pytest.mark.parametrize("D", [1, 2, -3])
@pytest.mark.parametrize("phases", [None, "0.3,0.7"])
def test_flat_torus_landau_levels(D, phases):
    p = flat_torus_problem(12, 2)
    k = 3 * abs(D)
    s = connection_spectrum(p, 0, D, phases, k=k)
    ref = landau_levels(D, A_T * B_T, k)
    assert rel_err(s.eigenvalues, ref) < 2e-3
    # exact degeneracy of each level: |D| eigenvalues within the discretization error
    for j in range(3):
        level = s.eigenvalues[j * abs(D) : (j + 1) * abs(D)]
        assert level.max() - level.min() < 1e-3 * level.mean()


def test_unresolved_flux_is_refused():
    V, F = sphere(1)
    p = prepare(V, F)
    with pytest.raises(ValueError, match="refine the mesh"):
        connection_spectrum(p, 0, 2000, k=3)
