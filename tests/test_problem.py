"""The prepared problem builds its generators on first use, and only then."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundle, solve_bundles
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from descriptors.topology.generators import tree_cotree


@pytest.fixture(scope="module")
def torus():
    return torus_of_revolution(1.0, 0.4, 24, 12)


def test_a_trivial_solve_builds_no_generators(torus):
    problem = prepare(*torus)
    s = solve_bundles(problem, 8, "trivial", workers=1)
    assert "generators" not in vars(problem)
    assert problem.beta == 2
    assert not s.bundles[0].transition.any()
    assert s.bundles[0].transition.shape == (len(problem.discretization.topo.edges),)
    # the same spectrum once the generators exist
    assert problem.generators.beta == 2
    again = solve_bundles(problem, 8, "trivial", workers=1)
    np.testing.assert_array_equal(again.bundles[0].eigenvalues, s.bundles[0].eigenvalues)


def test_generators_on_first_use_are_those_of_tree_cotree(torus):
    problem = prepare(*torus, generators="bfs", root=5)
    d = problem.discretization
    eager = tree_cotree(problem.F, problem.L, d.topo, method="bfs", root=5)
    lazy = problem.generators
    assert lazy is problem.generators  # built once, then kept
    assert lazy.beta == eager.beta == 2
    for a, b in zip(lazy.generators, eager.generators, strict=True):
        np.testing.assert_array_equal(a.edges, b.edges)
    s = solve_bundles(problem, 6, "all", workers=1)
    assert [b.chi for b in s.bundles] == ["00", "10", "01", "11"]
    assert all(b.transition.any() for b in s.bundles[1:])


def test_an_unknown_generator_method_is_refused_when_preparing(torus):
    with pytest.raises(ValueError, match="unknown generator method 'dfs'"):
        prepare(*torus, generators="dfs")


def test_a_trivial_chi_of_the_wrong_length_is_refused(torus):
    problem = prepare(*torus)
    with pytest.raises(ValueError, match="beta = 2"):
        solve_bundle(problem, "0", 4)
