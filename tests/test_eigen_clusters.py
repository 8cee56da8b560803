"""The block method against the ARPACK path where k = 50 falls inside a cluster.

The icosphere's Laplacian has clusters of 2l + 1 eigenvalues near l(l + 1), split by the
icosahedral symmetry into exactly repeated groups of 1, 3, 4 and 5; k = 50 takes the first
member of the 15-member l = 7 cluster. The square flat torus has λ = 4π²(m² + n²), 8 times
for m² + n² = 17 ((±1, ±4), (±4, ±1)), which the triangulation splits into two exact groups
of 4; k = 50 cuts that cluster too. Eigenvalues equal to 1e-10 relative, residuals at most
1e-9, and no second solve from scratch with a wider block (solve counts are deterministic;
times are not tested).
"""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import default_shift
from descriptors.linalg import eigen
from descriptors.linalg.eigen import eigensolve
from descriptors.surfaces.flat_orientable import flat_torus
from descriptors.surfaces.sphere import sphere
from tests.test_eigen import rel

K = 50


def _problem(name: str):
    if name == "icosphere":
        p = prepare(*sphere(5), 1)  # 10242 vertices
    else:
        V, F, L = flat_torus(1.0, 1.0, 100, 100)
        p = prepare(V, F, 1, lengths=L)
    A, B = p.discretization.matrices(None)
    return A, B, default_shift(p), np.ones(A.shape[0])


@pytest.fixture(scope="module", params=["icosphere", "flat torus"])
def solved(request):
    A, B, shift, exact = _problem(request.param)
    block = eigensolve(A, B, K, shift, exact=exact)
    ref = eigensolve(A, B, K, shift, method="arpack", exact=exact)
    return request.param, (A, B, shift, exact), block, ref


def _groups(lam: np.ndarray, rtol: float = 1e-8) -> list[int]:
    """Sizes of the runs of equal sorted eigenvalues."""
    cut = np.flatnonzero(np.diff(lam) > rtol * np.abs(lam[1:]))
    return np.diff(np.concatenate([[0], cut + 1, [lam.size]])).tolist()


def test_eigenvalues_equal_the_arpack_path(solved):
    _, _, block, ref = solved
    assert block.method == "block" and ref.method == "arpack"
    assert rel(ref.eigenvalues, block.eigenvalues) < 1e-10
    assert block.residuals.max() <= 1e-9
    # every copy of every repeated eigenvalue, as ARPACK finds them
    assert _groups(block.eigenvalues) == _groups(ref.eigenvalues)
    assert eigen.largest_cluster(block.eigenvalues) >= 4  # the default block's width


def test_no_second_solve_from_scratch(solved):
    _, _, block, ref = solved
    # the block widens during the run instead; before, "auto" solved again with 8 columns
    # (538 and 472 solves against ARPACK's 211 and 206)
    assert block.attempts == 1
    assert block.solves <= 1.3 * ref.solves


def test_the_whole_cut_cluster_at_larger_k(solved):
    name, (A, B, shift, exact), _, _ = solved
    # k = 64 reaches past the cluster k = 50 cuts: all of its members, as ARPACK finds them
    k = 64 if name == "icosphere" else 57
    block = eigensolve(A, B, k, shift, exact=exact)
    ref = eigensolve(A, B, k, shift, method="arpack", exact=exact)
    assert rel(ref.eigenvalues, block.eigenvalues) < 1e-10
    assert block.residuals.max() <= 1e-9
    lam = block.eigenvalues
    if name == "icosphere":
        # l = 7: 15 eigenvalues within 0.1 % of each other, in exact groups of 3, 5, 4, 3
        top = lam[K - 1 :]
        assert top.size == 15 and (top.max() - top.min()) < 1e-3 * top.min()
        assert sorted(_groups(top)) == [3, 3, 4, 5]
    else:
        # 4π² · 17 split in two exact groups of 4
        top = lam[K - 1 :]
        assert _groups(top) == [4, 4]
        assert abs(top.mean() / (4 * np.pi**2 * 17) - 1) < 0.01


def test_a_narrow_block_widens_and_finds_every_copy(solved):
    _, (A, B, shift, exact), _, ref = solved
    # blocks of 2 hold at most 2 copies of a repeated eigenvalue until they widen; without
    # widening they missed copies of the icosphere's groups of 5 (eigenvalues off by 30 %)
    r = eigensolve(A, B, K, shift, method="block", block=2, exact=exact)
    assert r.attempts == 1
    assert rel(ref.eigenvalues, r.eigenvalues) < 1e-10
    assert r.residuals.max() <= 1e-9
