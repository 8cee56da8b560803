"""The default (block) eigensolver against the ARPACK path on real meshes of genus 1, 2 and 3.

Every bundle at P1, every bundle at P2 on genus 1 and 2 and eight bundles at P2 on genus 3
(all 64 there would take a minute): eigenvalues equal to 1e-10 relative (a zero eigenvalue
measured on the scale of the largest), residuals at most 1e-9.
"""

from __future__ import annotations

import pytest

from descriptors.bundles.problem import read_problem
from descriptors.bundles.solve import solve_bundles
from descriptors.topology.classes import all_chis
from tests.conftest import shared_mesh
from tests.test_eigen import rel

K = 30


CASES = [
    ("kitten.off", 1, "all"),
    ("eight.off", 1, "all"),
    ("genus3.off", 1, "all"),
    ("kitten.off", 2, "all"),
    ("eight.off", 2, "all"),
    ("genus3.off", 2, all_chis(6)[::8]),
]


@pytest.mark.parametrize(
    ("name", "order", "bundles"), CASES, ids=[f"{c[0]}-P{c[1]}" for c in CASES]
)
def test_block_equals_arpack(name, order, bundles):
    problem = read_problem(shared_mesh(name), order=order)
    block = solve_bundles(problem, K, bundles, workers=1, keep_eigenvectors=False)
    ref = solve_bundles(problem, K, bundles, workers=1, keep_eigenvectors=False, method="arpack")
    for b, r in zip(block.bundles, ref.bundles, strict=True):
        assert b.chi == r.chi
        assert b.solver.method == "block" and r.solver.method == "arpack"
        assert rel(r.eigenvalues, b.eigenvalues) < 1e-10, b.chi
        assert b.residuals.max() <= 1e-9, b.chi
