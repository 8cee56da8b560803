"""Every eigensolver variant against plain shift-invert (ARPACK + CHOLMOD) and dense LAPACK."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.sparse import diags as sp_diags

from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import default_shift, solve_bundles
from descriptors.linalg import blocks, eigen, krylov
from descriptors.linalg.eigen import eigensolve
from descriptors.linalg.factorization import factorize
from descriptors.linalg.hermitian import MostlyReal
from descriptors.linalg.result import EigenSolverError
from descriptors.surfaces.flat_orientable import flat_torus
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from descriptors.topology.classes import transition_set

K = 20


def rel(a, b):
    """Relative difference, a zero eigenvalue measured on the scale of the largest."""
    a, b = np.asarray(a), np.asarray(b)
    top = np.abs(a).max()
    scale = np.where(np.abs(a) > 1e-8 * top, np.abs(a), top)
    return float(np.max(np.abs(a - b) / scale))


@pytest.fixture(scope="module")
def torus():
    V, F = torus_of_revolution(1.0, 0.4, 48, 20)  # 960 dofs
    p = prepare(V, F, 1)
    out = {}
    for chi in ("00", "10", "11"):
        A, B = p.discretization.matrices(transition_set(p.generators, chi))
        out[chi] = (A, B)
    return p, out


@pytest.fixture(scope="module")
def reference(torus):
    p, mats = torus
    sig = default_shift(p)
    ref = {}
    for chi, (A, B) in mats.items():
        lam = sla.eigh(A.toarray(), B.toarray(), subset_by_index=[0, K - 1], eigvals_only=True)
        ref[chi] = (lam, eigensolve(A, B, K, sig, method="arpack", factorization="cholmod"))
    return sig, ref


@pytest.mark.parametrize("chi", ["00", "10", "11"])
@pytest.mark.parametrize(
    "opts",
    [
        {"method": "arpack"},
        {"method": "block"},
        {"method": "block", "block": 4},
        {"method": "block", "block": 16},
        {"method": "block", "ncv": 2 * K + 8},  # forces thick restarts
        {"method": "block", "factorization": "superlu"},
        {"method": "arpack", "factorization": "superlu"},
    ],
)
def test_variants_match_shift_invert_and_dense(torus, reference, chi, opts):
    _, mats = torus
    sig, ref = reference
    A, B = mats[chi]
    dense, si = ref[chi]
    r = eigensolve(A, B, K, sig, **opts)
    assert rel(si.eigenvalues, r.eigenvalues) < 1e-8
    assert rel(dense, r.eigenvalues) < 1e-8
    assert r.residuals.max() < 1e-8
    # B-orthonormal eigenvectors
    G = r.eigenvectors.T @ (B @ r.eigenvectors)
    assert np.abs(G - np.eye(K)).max() < 1e-8
    if opts.get("factorization") == "superlu":
        assert r.factorization == "superlu"


def test_restart_path_is_taken_and_agrees(torus, reference):
    _, mats = torus
    sig, ref = reference
    A, B = mats["10"]
    solves = []

    def counting(R):
        solves.append(R.shape[1])
        return fac.solve(R)

    fac = factorize((A - sig * B).tocsc(), "cholmod")
    theta, X, steps = krylov.block_krylov_schur(B, counting, K, block=4, ncv=K + 8)
    lam = np.sort(sig + 1.0 / theta)
    assert sum(solves) > K + 8  # more columns than fit in the basis: it restarted
    assert rel(ref["10"][1].eigenvalues, lam) < 1e-8


def test_multiplicity_eight_on_square_flat_torus():
    # square flat torus: λ = 4π²(m² + n²) has multiplicity up to 8 (m, n = ±1, ±2)
    V, F, L = flat_torus(1.0, 1.0, 30, 30)
    p = prepare(V, F, 1, lengths=L)
    A, B = p.discretization.matrices(None)
    sig = default_shift(p)
    dense = sla.eigh(A.toarray(), B.toarray(), subset_by_index=[0, 29], eigvals_only=True)
    r = eigensolve(A, B, 30, sig, method="block", block=8)
    assert rel(dense, r.eigenvalues) < 1e-8
    # the default block (4) is as narrow as the discrete multiplicity: the block widens
    # during the run, and finds every copy without a second solve
    assert eigen.largest_cluster(dense) >= krylov.DEFAULT_BLOCK
    auto = eigensolve(A, B, 30, sig)
    assert auto.method == "block" and auto.attempts == 1
    assert rel(dense, auto.eigenvalues) < 1e-8
    assert eigen.largest_cluster(auto.eigenvalues) == eigen.largest_cluster(dense)


def test_warm_start_same_eigenvalues(torus, reference):
    _, mats = torus
    sig, ref = reference
    A, B = mats["11"]
    cold = ref["11"][1]
    rng = np.random.default_rng(3)
    X0 = cold.eigenvectors + 1e-3 * rng.standard_normal(cold.eigenvectors.shape)
    warm = eigensolve(A, B, K, sig, method="block", X0=X0)
    assert rel(cold.eigenvalues, warm.eigenvalues) < 1e-8
    # a start made of exact eigenvectors (invariant subspace): still the right eigenvalues
    X0 = np.repeat(cold.eigenvectors[:, :3], 3, axis=1)
    dup = eigensolve(A, B, K, sig, method="block", block=9, X0=X0)
    assert rel(cold.eigenvalues, dup.eigenvalues) < 1e-8


def test_rank_deficient_block_is_orthonormalized(torus):
    _, mats = torus
    _, B = mats["10"]
    rng = np.random.default_rng(1)
    W = rng.standard_normal((B.shape[0], 3))
    W = np.hstack([W, W[:, :2] * 2.0])  # rank 3 of 5
    Wn, BWn, R = krylov._chol_qr(W, B @ W, B, np.zeros((W.shape[0], 0)), rng)
    assert np.abs(Wn.T @ (B @ Wn) - np.eye(5)).max() < 1e-12
    assert np.abs(BWn - B @ Wn).max() < 1e-12 * np.abs(BWn).max()
    assert np.abs(Wn @ R - W).max() < 1e-10 * np.abs(W).max()


def test_auto_uses_the_block_method(torus, reference):
    _, mats = torus
    sig, ref = reference
    A, B = mats["10"]
    r = eigensolve(A, B, K, sig)
    assert r.method == "block" and r.attempts == 1
    assert rel(ref["10"][1].eigenvalues, r.eigenvalues) < 1e-10
    assert r.residuals.max() <= 1e-9
    assert set(r.seconds) == {"factorization", "solves", "products", "setup", "dense", "total"}


@pytest.mark.parametrize("method", ["block", "arpack"])
def test_phases_add_up_to_the_total(torus, method):
    _, mats = torus
    A, B = mats["10"]
    s = eigensolve(A, B, K, -0.1, method=method).seconds
    parts = ("factorization", "solves", "products", "setup", "dense")
    assert all(s[p] >= 0.0 for p in parts)
    assert s["products"] > 0.0 and s["setup"] > 0.0
    assert sum(s[p] for p in parts) == pytest.approx(s["total"], rel=1e-9)


def test_non_convergence_raises(torus, reference):
    _, mats = torus
    sig, _ = reference
    A, B = mats["10"]
    with pytest.raises(EigenSolverError, match="converged"):
        eigensolve(A, B, K, sig, method="block", maxiter=2)
    with pytest.raises(EigenSolverError, match="did not converge"):
        eigensolve(A, B, K, sig, method="arpack", maxiter=1, ncv=K + 2)


def test_auto_falls_back_to_arpack(torus, reference, monkeypatch):
    _, mats = torus
    sig, ref = reference
    A, B = mats["10"]

    def fail(*a, **kw):
        raise krylov.KrylovError("block eigensolver converged 0 of 20 eigenpairs")

    monkeypatch.setattr(eigen, "block_krylov_schur", fail)
    r = eigensolve(A, B, K, sig)
    assert r.attempts == 2
    assert rel(ref["10"][1].eigenvalues, r.eigenvalues) < 1e-8


def test_k_out_of_range_raises(torus, reference):
    _, mats = torus
    sig, _ = reference
    A, B = mats["00"]
    with pytest.raises(EigenSolverError, match="degrees of freedom"):
        eigensolve(A, B, A.shape[0] + 1, sig)
    with pytest.raises(EigenSolverError, match="at least 1"):
        eigensolve(A, B, 0, sig)


def test_solve_bundles_parallel_and_warm_start(torus):
    p, _ = torus
    one = solve_bundles(p, 10, "all", method="block")
    two = solve_bundles(p, 10, "all", method="block", workers=2)
    warm = solve_bundles(p, 10, "all", method="block", warm_start=one)
    for a, b, c in zip(one.bundles, two.bundles, warm.bundles, strict=True):
        assert a.chi == b.chi == c.chi
        assert rel(a.eigenvalues, b.eigenvalues) < 1e-10
        assert rel(a.eigenvalues, c.eigenvalues) < 1e-8


def test_keep_eigenvectors_false_same_eigenvalues(torus):
    p, _ = torus
    full = solve_bundles(p, 10, "all")
    lean = solve_bundles(p, 10, "all", keep_eigenvectors=False)
    for a, b in zip(full.bundles, lean.bundles, strict=True):
        assert b.eigenvectors is None and b.solver.eigenvectors is None
        assert np.array_equal(a.eigenvalues, b.eigenvalues)


def test_partial_reorthogonalization_changes_nothing(torus, reference, monkeypatch):
    _, mats = torus
    sig, ref = reference
    A, B = mats["10"]
    part = eigensolve(A, B, K, sig)
    monkeypatch.setattr(krylov, "_SKIP_RATIO", 0.0)  # every pass over the whole basis
    full = eigensolve(A, B, K, sig)
    monkeypatch.setattr(krylov, "_SKIP_RATIO", 200.0)
    monkeypatch.setattr(krylov, "_SKIP_GROWN", 0.0)  # the guard turns partial passes off
    guarded = eigensolve(A, B, K, sig)
    assert_same_solution((part, full, guarded), full, ref["10"][1], B)


def assert_same_solution(results, best, arpack, B):
    """Variants of the block method agree with its most careful one, ARPACK and B-orthonormality."""
    for r in results:
        assert rel(best.eigenvalues, r.eigenvalues) < 1e-12
        assert rel(arpack.eigenvalues, r.eigenvalues) < 1e-10
        G = r.eigenvectors.T @ (B @ r.eigenvectors)
        assert np.abs(G - np.eye(K)).max() < 1e-12


@pytest.fixture(scope="module")
def hermitian(torus):
    from descriptors.bundles.holonomy import problem_structure
    from descriptors.discretization.generator_phases import hermitian_matrices

    p, _ = torus
    A, B = hermitian_matrices(problem_structure(p), p.discretization, np.array([0.3, 0.15]))
    lam = sla.eigh(A.toarray(), B.toarray(), subset_by_index=[0, K - 1], eigvals_only=True)
    return A, B, lam, default_shift(p)


@pytest.mark.parametrize(
    "opts",
    [
        {},
        {"method": "block", "ncv": 2 * K + 8},  # thick restarts with a complex basis
        {"method": "arpack"},
        {"factorization": "superlu"},
    ],
)
def test_complex_hermitian_problem(hermitian, opts):
    # flat U(1) bundles: the Krylov method runs on the n complex unknowns (each eigenvalue
    # once), the solves go through the real embedding of A - sigma B
    A, B, lam, sig = hermitian
    assert np.iscomplexobj(A) and abs(A - A.conj().T).max() < 1e-14
    r = eigensolve(A, B, K, sig, **opts)
    assert r.method == opts.get("method", "block" if "factorization" not in opts else "arpack")
    assert rel(lam, r.eigenvalues) < 1e-10
    assert r.residuals.max() < 1e-9
    X = r.eigenvectors
    assert np.iscomplexobj(X) and X.shape == (A.shape[0], K)
    assert np.abs(X.conj().T @ (B @ X) - np.eye(K)).max() < 1e-9
    R = A @ X - (B @ X) * r.eigenvalues[None, :]
    assert np.abs(R).max() < 1e-8 * r.eigenvalues.max()


def test_complex_warm_start_and_real_problem_refuses_complex_start(hermitian, torus):
    A, B, lam, sig = hermitian
    cold = eigensolve(A, B, K, sig)
    warm = eigensolve(A, B, K, sig, X0=cold.eigenvectors[:, :5])
    assert rel(lam, warm.eigenvalues) < 1e-10
    with pytest.raises(ValueError, match="complex warm start"):
        krylov.block_krylov_schur(
            B.real.tocsr(), lambda R: R, 4, X0=np.ones((A.shape[0], 1), dtype=complex)
        )


def test_complex_stiffness_with_real_mass(hermitian):
    # a real (e.g. lumped) mass with a complex stiffness is still a Hermitian problem
    A, B, _, sig = hermitian
    Bd = sp_diags(np.asarray(B.real.sum(axis=1)).ravel())
    lam = sla.eigh(A.toarray(), Bd.toarray(), subset_by_index=[0, K - 1], eigvals_only=True)
    r = eigensolve(A, Bd, K, sig)
    assert r.method == "block" and rel(lam, r.eigenvalues) < 1e-10


def test_mostly_real_products_equal_the_complex_ones(hermitian):
    # the real entries act on the real view, the few complex ones separately
    A, B, _, _ = hermitian
    assert MostlyReal.worth_it(B) and not MostlyReal.worth_it(B.real)
    op = MostlyReal(B)
    assert 0 < op.rest.nnz < 0.1 * B.nnz and op.real.nnz + op.rest.nnz == B.nnz
    rng = np.random.default_rng(1)
    n = B.shape[0]
    Z = rng.standard_normal((n, 5)) + 1j * rng.standard_normal((n, 5))
    for X in (Z, np.asfortranarray(Z), Z[:, 2], Z.real, Z[:, ::2]):
        ref = B @ X
        got = op @ X
        assert got.shape == ref.shape and np.iscomplexobj(got)
        assert np.abs(got - ref).max() < 1e-15 * np.abs(ref).max()


def test_herm_dot_equals_the_conjugate_transpose_product():
    rng = np.random.default_rng(2)
    Z = rng.standard_normal((50, 6)) + 1j * rng.standard_normal((50, 6))
    Y = rng.standard_normal((50, 3)) + 1j * rng.standard_normal((50, 3))
    for X in (Z, np.asfortranarray(Z), Z.real):
        ref = X.conj().T @ Y
        assert np.abs(blocks.herm_dot(X, Y) - ref).max() < 1e-13
    assert np.allclose(
        blocks.column_dots(Z[:, :3], Y), np.einsum("ij,ij->j", Z[:, :3].conj(), Y).real
    )


def test_permuting_columns_in_place_equals_taking_them():
    rng = np.random.default_rng(5)
    X0 = rng.standard_normal((40, 7))
    swaps = np.arange(7)
    swaps[[2, 3]] = [3, 2]
    for order in (np.arange(7), swaps, rng.permutation(7)):
        X = X0.copy()
        assert blocks.permute_columns(X, order) is X
        assert np.array_equal(X, X0[:, order])


@pytest.mark.parametrize("dtype", [np.float64, np.complex128])
def test_products_over_panels_of_rows_equal_the_single_products(dtype, monkeypatch):
    def _close(got, ref):
        return np.abs(got - ref).max() <= 1e-14 * np.abs(ref).max()

    # panels of 256 rows: the 2000 rows are 7 full panels and a remainder
    small = replace(blocks.panel_sizes(), panel_bytes=256 * 8)
    monkeypatch.setattr(blocks, "panel_sizes", lambda: small)
    rng = np.random.default_rng(4)
    n, m, b = 2000, 30, 4
    Q = np.asfortranarray(krylov._random((n, m), rng, dtype))
    W = krylov._random((n, b), rng, dtype)
    assert blocks.panel_rows(m, Q.itemsize) == 256
    ref = Q.conj().T @ W
    for X in (Q, Q[:, :1], Q[:, 5:]):
        got = blocks.tall_dot(W, X)
        assert _close(got, W.conj().T @ X)
    assert _close(blocks.inner(Q, W), ref)
    assert _close(blocks.herm_dot(W, W), W.conj().T @ W)
    # both ways of W − Q h: narrow (one product per panel) and wide (one per column of W)
    Qw = np.asfortranarray(krylov._random((n, 70), rng, dtype))
    for X in (Q[:, :8], Q, Qw):
        h = krylov._random((X.shape[1], b), rng, dtype)
        V = W.copy()
        blocks.subtract(V, X, h)
        assert _close(V, W - X @ h)
    # fewer rows than two panels: one product
    assert _close(blocks.tall_dot(W[:300], Q[:300]), W[:300].conj().T @ Q[:300])


@pytest.mark.parametrize("dtype", [np.float64, np.complex128])
def test_rounding_sized_components_go_through_the_single_precision_basis(dtype):
    rng = np.random.default_rng(3)
    n, m, b = 2000, 30, 4
    Q = np.asfortranarray(krylov._random((n, m), rng, dtype))
    Q32 = Q.astype(np.complex64 if dtype == np.complex128 else np.float32, order="F")
    W = krylov._random((n, b), rng, dtype)
    norms = np.linalg.norm(W, axis=0)
    for scale, shadow in ((1e-11, True), (1e-3, False)):
        h = scale * krylov._random((m, b), rng, dtype)
        exact = W - Q @ h
        got = W.copy()
        krylov._remove(got, Q, Q32, h, norms)
        err = np.abs(got - exact).max() / np.abs(W).max()
        # the single-precision product is exact to far below double rounding of W; a large
        # h would be wrong by ~1e-8 relative there, so it takes the double-precision basis
        assert err < 1e-15
        wrong = W - (h.T.astype(Q32.dtype) @ Q32.T).T
        assert (np.abs(wrong - exact).max() / np.abs(W).max() > 1e-12) == (not shadow)


def test_skipping_the_cholqr_check_keeps_orthogonality(torus, reference, monkeypatch):
    _, mats = torus
    sig, ref = reference
    A, B = mats["11"]
    fast = eigensolve(A, B, K, sig)
    monkeypatch.setattr(krylov, "_CHOLQR_COND", 0.0)  # every block checked
    checked = eigensolve(A, B, K, sig)
    monkeypatch.setattr(krylov, "_SHADOW", -1.0)  # every pass in double precision
    double = eigensolve(A, B, K, sig)
    assert_same_solution((fast, checked, double), double, ref["11"][1], B)


@pytest.mark.parametrize(
    ("small", "big", "cols"),
    [(np.float32, np.float64, 50), (np.complex64, np.complex128, 50), (np.float32, np.float64, 60)],
)
def test_ritz_vectors_reuse_the_single_precision_basis_when_they_fit(small, big, cols):
    buf = np.zeros((1001, 107), dtype=small, order="F")  # odd sizes: no alignment by luck
    X = krylov._reuse(buf, (1001, cols), big)
    assert X.shape == (1001, cols) and X.dtype == big and X.flags.c_contiguous
    assert np.shares_memory(X, buf) == (2 * cols <= 107)


@pytest.mark.parametrize(("chi", "opts"), [("00", {"exact": "ones"}), ("10", {"ncv": 2 * K + 8})])
def test_the_basis_is_never_read_before_it_is_written(torus, reference, monkeypatch, chi, opts):
    """The basis workspace is uninitialized: NaN in it anywhere read would show."""

    def nan_filled(shape, dtype, order="C"):
        X = np.empty(shape, dtype=dtype, order=order)
        X.fill(np.nan)
        return X

    monkeypatch.setattr(krylov, "mapped_empty", nan_filled)
    _, mats = torus
    sig, ref = reference
    A, B = mats[chi]
    if opts.get("exact") == "ones":
        opts = {"exact": np.ones(A.shape[0])}
    r = eigensolve(A, B, K, sig, method="block", **opts)
    assert rel(ref[chi][1].eigenvalues, r.eigenvalues) < 1e-10
    assert np.isfinite(r.eigenvectors).all() and r.residuals.max() <= 1e-9


def test_when_every_pass_removes_most_of_the_norm_cholqr_measures_the_block(
    torus, reference, monkeypatch
):
    """DGKS never satisfied: three passes every step, and the Gram matrix carried through
    them is not trusted; CholQR measures the block itself, and the spectrum is unchanged."""
    measured = []
    chol_qr = krylov._chol_qr

    def spy(W, BW, B, Q, rng, out=None, M=None):
        measured.append(M is None)
        return chol_qr(W, BW, B, Q, rng, out=out, M=M)

    monkeypatch.setattr(krylov, "_chol_qr", spy)
    monkeypatch.setattr(krylov, "_DGKS", 1.0)  # after > before never holds
    _, mats = torus
    sig, ref = reference
    A, B = mats["10"]
    r = eigensolve(A, B, K, sig, method="block")
    assert rel(ref["10"][1].eigenvalues, r.eigenvalues) < 1e-10
    assert r.residuals.max() <= 1e-9
    assert len(measured) > 2 and all(measured[1:])
