"""Zero sets of bundle eigenfunctions: homology classes, lengths, geometry-aware generators.

The central check (the paper §4.1.2): the union of the zero-set components of the
first eigenfunction of bundle χ has homology class χ. It is checked two independent ways:
through the pushed primal edge cycles and the tree–cotree dual loops (``homology_class``), and by
counting crossings of the zero set with closed edge loops, which must equal the holonomy of the
bundle along them. A negative control (the same coefficients read without the gauge) must fail.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_mesh

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.discretization.transition_signs import holonomy
from descriptors.signatures.geometry_aware import (
    geometry_aware_generators,
    independent_subset,
    nontrivial_chis,
)
from descriptors.signatures.zero_sets import bundle_zero_set, zero_set
from descriptors.surfaces.torus_of_revolution import torus_loops, torus_of_revolution
from descriptors.topology.classes import format_chi

R, r, NU, NV = 1.0, 0.4, 60, 24


@pytest.fixture(scope="module")
def torus():
    V, F = torus_of_revolution(R, r, NU, NV)
    problem = prepare(V, F, order=1)
    spectra = solve_bundles(problem, k=3, bundles="all")
    return problem, spectra


def _crossing_parity(z, topo, loop):
    """Mod-2 number of zero-set points on the edges of a closed vertex loop (P1 points)."""
    a, b = loop, np.roll(loop, -1)
    n = int(topo.edges.max()) + 1
    keys = np.minimum(a, b) * n + np.maximum(a, b)
    ekeys = topo.edges[:, 0] * n + topo.edges[:, 1]
    on_loop = np.isin(np.arange(len(ekeys)), np.searchsorted(ekeys, keys))
    return sum(int(on_loop[c.mesh_edges[c.mesh_edges >= 0]].sum()) for c in z.components) % 2


def _check_bundle(problem, b, z):
    assert z.class_chi == b.chi, f"zero set of {b.chi} has class {z.class_chi}"
    assert z.components, "a nontrivial bundle's eigenfunction must vanish somewhere"
    assert all(c.length > 0 for c in z.components)
    assert all(len(c.points) == len(c.edges) for c in z.components)
    # independent check: crossings with each closed generator loop = holonomy along it
    disc = problem.discretization
    sig = disc.node_signs(b.transition)[:, :3]
    for g in problem.generators.generators:
        if g.kind != "loop" or problem.order != 1:
            continue
        hol = holonomy(problem.F, disc.topo, sig, g.vertices)
        assert _crossing_parity(z, disc.topo, g.vertices) == (hol < 0)


def _check_mesh(problem, chis, k=1):
    spectra = solve_bundles(problem, k, chis, max_beta=problem.beta)
    for b in spectra.bundles:
        _check_bundle(problem, b, bundle_zero_set(problem, b))
    return spectra


def test_torus_all_bundles_have_their_class(torus):
    problem, spectra = torus
    for b in spectra.bundles[1:]:
        _check_bundle(problem, b, bundle_zero_set(problem, b))


def test_gauge_matters_negative_control(torus):
    """Reading the gauge coefficients as a plain function gives a boundary (class 0)."""
    problem, spectra = torus
    for b in spectra.bundles[1:]:
        z = zero_set(
            problem.V, problem.discretization, b.eigenvectors[:, 0], None, problem.generators
        )
        assert not z.cls.any()
        assert z.class_chi != b.chi


def _by_holonomy(problem, spectra, nu=NU, nv=NV):
    """The bundles that flip along the parallel only and along the meridian only."""
    par, mer = torus_loops(nu, nv)
    disc = problem.discretization
    out = {}
    for b in spectra.bundles[1:]:
        sig = disc.node_signs(b.transition)[:, :3]
        h = (holonomy(problem.F, disc.topo, sig, par), holonomy(problem.F, disc.topo, sig, mer))
        out[h] = b
    return out[(-1, 1)], out[(1, -1)], out[(-1, -1)]


def test_torus_lengths_match_circles(torus):
    """Flip around the axis: one meridian, 2πr. Flip around the tube: the inner parallel
    2π(R − r) (the 1-D antiperiodic problem's first mode vanishes where w = R + r cos v is
    smallest). Tolerance: the inscribed polygon of NV (resp. NU) sides is 0.3 % (0.05 %) short;
    allow 1 %."""
    problem, spectra = torus
    around_axis, around_tube, both = _by_holonomy(problem, spectra)
    z = bundle_zero_set(problem, around_axis)
    assert len(z.components) == 1 and z.components[0].closed
    assert z.length == pytest.approx(2 * np.pi * r, rel=0.01)
    pts = z.components[0].points  # a meridian: constant angle around the axis
    ang = np.unwrap(np.arctan2(pts[:, 1], pts[:, 0]))
    assert np.ptp(ang) < 2 * np.pi / NU + 1e-9
    z = bundle_zero_set(problem, around_tube)
    assert len(z.components) == 1
    assert z.length == pytest.approx(2 * np.pi * (R - r), rel=0.01)
    z = bundle_zero_set(problem, both)  # a (1, 1) curve: longer than both circles
    assert z.length > 2 * np.pi * (R - r)


def test_degenerate_eigenspace_any_vector(torus):
    """The first eigenvalue of the axis-flipping bundle is double (rotation symmetry); any
    vector of the eigenspace has its zero set in class χ."""
    problem, spectra = torus
    b = _by_holonomy(problem, spectra)[0]
    lam = b.eigenvalues
    assert lam[1] - lam[0] < 1e-6 * lam[0]
    rng = np.random.default_rng(1)
    for _ in range(5):
        x = b.eigenvectors[:, :2] @ rng.normal(size=2)
        z = zero_set(problem.V, problem.discretization, x, b.transition, problem.generators)
        assert z.class_chi == b.chi
        assert z.length == pytest.approx(2 * np.pi * r, rel=0.02)


def test_exact_zero_values_are_handled(torus):
    problem, spectra = torus
    b = spectra.bundles[1]
    x = b.eigenvectors[:, 0].copy()
    # force exact zeros at the vertices nearest the zero set, and at a ring of vertices
    x[np.argsort(np.abs(x))[:40]] = 0.0
    z = zero_set(problem.V, problem.discretization, x, b.transition, problem.generators)
    assert z.class_chi == b.chi
    assert all(c.length > 0 for c in z.components)


def test_points_lie_on_their_edges(torus):
    problem, spectra = torus
    V = problem.V
    for b in spectra.bundles[1:]:
        for c in bundle_zero_set(problem, b).components:
            a, e = V[c.edges[:, 0]], V[c.edges[:, 1]]
            t = np.einsum("ij,ij->i", c.points - a, e - a) / np.einsum("ij,ij->i", e - a, e - a)
            assert np.all((t >= 0) & (t <= 1))
            np.testing.assert_allclose(a + t[:, None] * (e - a), c.points, atol=1e-12)
            if c.closed:  # consecutive points share a face: their edges share a vertex
                nxt = np.roll(c.edges, -1, axis=0)
            else:
                nxt = c.edges[1:]
            ed = c.edges if c.closed else c.edges[:-1]
            share = (ed[:, :1] == nxt).any(axis=1) | (ed[:, 1:] == nxt).any(axis=1)
            assert share.all()


@pytest.mark.parametrize("order", [2, 3])
def test_higher_order_torus(order):
    V, F = torus_of_revolution(R, r, 40, 16)
    problem = prepare(V, F, order=order)
    spectra = solve_bundles(problem, 2, "all")
    lengths = {}
    for b in spectra.bundles[1:]:
        z = bundle_zero_set(problem, b)
        assert z.subdivisions == 2 * order
        _check_bundle(problem, b, z)
        for c in z.components:
            inside = c.mesh_edges < 0
            assert np.all(c.edges[inside] == -1) and np.all(c.edges[~inside] >= 0)
        lengths[b.chi] = z.length
    around_axis, around_tube, _ = _by_holonomy(problem, spectra, 40, 16)
    # curved P2/P3 zero sets on a 16-gon tube: polygonal error ~ 0.6 %
    assert bundle_zero_set(problem, around_axis).length == pytest.approx(2 * np.pi * r, rel=0.02)
    assert bundle_zero_set(problem, around_tube).length == pytest.approx(
        2 * np.pi * (R - r), rel=0.02
    )


@pytest.mark.parametrize(
    "name, beta, count",
    [
        ("kitten.off", None, None),
        ("eight.off", None, None),
        # the 21 bundles with one or two active generators, and all 63 (slow)
        pytest.param("genus3.off", 6, 21, id="genus3-low-weight"),
        pytest.param("genus3.off", 6, None, id="genus3-all", marks=pytest.mark.slow),
        # the 8 single-generator bundles (all 255 take ~50 s: the basis test below)
        pytest.param("fertility.obj", 8, 8, id="fertility-single-generator"),
    ],
)
def test_shared_mesh_bundles(name, beta, count):
    V, F = load_mesh(shared_mesh(name))
    problem = prepare(V, F)
    if beta is not None:
        assert problem.beta == beta
    _check_mesh(problem, nontrivial_chis(problem.beta, count))


@pytest.mark.slow
def test_fertility_all_bundles_and_basis():
    V, F = load_mesh(shared_mesh("fertility.obj"))
    problem = prepare(V, F)
    sel = geometry_aware_generators(problem)
    assert len(sel.zero_sets) == 255
    assert all(z.class_chi == z.chi for z in sel.zero_sets)
    assert sel.complete and len(sel.selected) == 8


def test_chipped_torus_relative_classes():
    """With boundary (Neumann) the zero set may contain open chains ending on the boundary;
    their pushed edge paths are relative cycles and the union still has class χ."""
    V, F = load_mesh(shared_mesh("chipped-torus.obj"))
    problem = prepare(V, F)
    assert problem.info.boundary_loops == 1
    spectra = solve_bundles(problem, 1, nontrivial_chis(problem.beta, None))
    topo = problem.discretization.topo
    bvert = np.zeros(len(V), bool)
    bvert[topo.edges[topo.boundary].ravel()] = True
    n_open = 0
    for b in spectra.bundles:
        z = bundle_zero_set(problem, b)
        assert z.class_chi == b.chi
        for c in z.components:
            if not c.closed:
                n_open += 1
                ends = c.mesh_edges[[0, -1]]
                assert topo.boundary[ends].all()
    assert n_open > 0  # the case with boundary is exercised


def test_geometry_aware_generators_kitten():
    V, F = load_mesh(shared_mesh("kitten.off"))
    sel = geometry_aware_generators(prepare(V, F))
    assert sel.complete and len(sel.selected) == 2
    lengths = [sel.zero_sets[i].length for i in sel.selected]
    assert lengths == sorted(lengths)
    # the shortest zero set overall is kept first
    assert lengths[0] == min(z.length for z in sel.zero_sets)


def test_independent_subset_and_cap():
    cls = [np.array(c) for c in ([1, 1, 0], [1, 1, 0], [0, 1, 1], [1, 0, 1], [0, 0, 1])]
    assert independent_subset(cls, range(5)) == [0, 2, 4]
    assert independent_subset(cls, [3, 0, 2, 1, 4]) == [3, 0, 4]
    chis = nontrivial_chis(8, 20)
    assert len(chis) == 20 and chis[:8] == [format_chi(np.eye(8)[i]) for i in range(8)]
    assert len(nontrivial_chis(3)) == 7 and "000" not in nontrivial_chis(3)
    with pytest.raises(ValueError):
        nontrivial_chis(3, 0)
