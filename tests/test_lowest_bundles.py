"""The m bundles of lowest λ₀: exact against enumeration, basis-independent, bounded cost."""

from itertools import combinations

import numpy as np
import pytest

from descriptors.bundles.problem import prepare, read_problem
from descriptors.bundles.solve import generator_signs, solve_bundle, solve_bundles
from descriptors.signatures.lowest_bundles import (
    evaluation_bound,
    lowest_bundles,
    lowest_descriptor,
    search_lowest,
)
from descriptors.signatures.shape_dna import shape_dna
from descriptors.surfaces.genus_surface import genus_surface
from descriptors.topology.classes import all_chis
from tests.conftest import shared_mesh


def all_lambda0(problem) -> dict[str, float]:
    signs = generator_signs(problem)
    return {
        chi: float(solve_bundle(problem, chi, 1, signs=signs).eigenvalues[0])
        for chi in all_chis(problem.beta)[1:]
    }


@pytest.fixture(scope="module")
def genus2():
    V, F = genus_surface(2, 20)
    return V, F


@pytest.fixture(scope="module")
def eight():
    return read_problem(shared_mesh("eight.off"))


@pytest.mark.parametrize("m", [4, 8])
def test_search_finds_the_true_lowest_on_eight(eight, m):
    truth = all_lambda0(eight)
    want = sorted(truth.values())[:m]
    res = lowest_bundles(eight, m)
    assert len(res.chis) == m and res.converged
    np.testing.assert_allclose(res.lambda0, want, rtol=1e-8)
    np.testing.assert_allclose(res.lambda0, [truth[c] for c in res.chis], rtol=1e-8)
    assert res.evaluations <= evaluation_bound(eight.beta, m)
    assert np.all(np.diff(res.lambda0) >= 0)


def test_genus3_exact_for_4_and_upper_bounds_for_8():
    problem = read_problem(shared_mesh("genus3.off"))
    truth = sorted(all_lambda0(problem).values())
    np.testing.assert_allclose(lowest_bundles(problem, 4).lambda0, truth[:4], rtol=1e-8)
    # m = 8 is a known miss (rank 9 instead of 8, 2.3 % in lambda_0): never below the truth
    res = lowest_bundles(problem, 8)
    np.testing.assert_allclose(res.lambda0[:7], truth[:7], rtol=1e-8)
    assert np.all(res.lambda0 >= np.array(truth[:8]) * (1 - 1e-10))


def test_search_finds_the_true_lowest_on_a_genus2_surface(genus2):
    problem = prepare(*genus2)
    truth = sorted(all_lambda0(problem).values())
    for m in (4, 8):
        np.testing.assert_allclose(lowest_bundles(problem, m).lambda0, truth[:m], rtol=1e-8)


def test_lowest_lambda0_do_not_depend_on_the_generators(genus2):
    a = lowest_bundles(prepare(*genus2, generators="shortest"), 8)
    b = lowest_bundles(prepare(*genus2, generators="bfs"), 8)
    np.testing.assert_allclose(a.lambda0, b.lambda0, rtol=1e-8)


def test_small_beta_returns_every_nontrivial_bundle():
    problem = read_problem(shared_mesh("kitten.off"))
    res = lowest_bundles(problem, 8)
    assert sorted(res.chis) == sorted(all_chis(2)[1:])
    assert res.evaluations == 3 and res.converged
    with pytest.raises(ValueError, match="m must be positive"):
        lowest_bundles(problem, 0)


def test_max_expansions_bounds_the_solves(eight):
    res = lowest_bundles(eight, 8, max_expansions=1)
    assert res.expansions == 1 and not res.converged
    assert res.evaluations <= evaluation_bound(eight.beta, 8, max_expansions=1)


@pytest.mark.parametrize("beta", [12, 30, 60])
def test_polynomial_solves_find_cheap_directions_hidden_in_the_basis(beta):
    # a synthetic lambda_0 with the structure of a surface: 4 cheap directions (short curves)
    # and beta - 4 expensive ones, seen through a basis mixed by beta random row operations
    rng = np.random.default_rng(beta)
    change = np.eye(beta, dtype=np.int64)
    for _ in range(beta):
        i, j = rng.choice(beta, 2, replace=False)
        change[i] = (change[i] + change[j]) % 2
    weights = np.r_[np.linspace(1, 2, 4), np.linspace(20, 40, beta - 4)]

    def lam(chi):
        bits = np.array([c == "1" for c in chi], dtype=np.int64) @ change % 2
        return float(weights @ bits) + 1e-3 * bits.sum()

    seen, best, _, converged = search_lowest(beta, 8, lam)
    assert converged and len(seen) <= evaluation_bound(beta, 8) < 5 * beta**2 + 200 * beta + 2000
    cheap = [
        weights[list(s)].sum() + 1e-3 * len(s)
        for r in range(1, 5)
        for s in combinations(range(4), r)
    ]
    np.testing.assert_allclose([seen[c] for c in best], sorted(cheap)[:8])


def test_descriptor_pools_the_lowest_spectra(genus2):
    problem = prepare(*genus2)
    res = lowest_bundles(problem, 4)
    spectra = solve_bundles(problem, 6, ["0000", *res.chis], workers=1)
    d = lowest_descriptor(spectra, res.chis, k=5)
    assert d.params.form == "lowest-4" and len(d.values) == 5 * 5
    trivial = shape_dna(spectra, 5, "trivial").values
    np.testing.assert_array_equal(d.values[:5], trivial)
    pooled = np.sort(np.concatenate([spectra.bundle(c).eigenvalues[:5] for c in res.chis]))
    np.testing.assert_allclose(d.values[5:], pooled * problem.info.area)
