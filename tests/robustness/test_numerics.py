"""Numerical faults: non-convergence, k too large, a shift at an
eigenvalue, not enough memory; API and CLI."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

import descriptors.bundles.memory as resources
import descriptors.bundles.solve as spectra
import descriptors.common.machine as machine
import descriptors.linalg.eigen as eigen
from descriptors.bundles.memory import ResourceError, check_memory, estimate_factor_memory
from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundle
from descriptors.linalg.krylov import KrylovError
from descriptors.linalg.result import EigenSolverError
from descriptors.surfaces.sphere import sphere
from tests.robustness.helpers import cli_error, cli_ok, write_off

REAL_EIGSH = spla.eigsh


@pytest.fixture(scope="module")
def problem():
    return prepare(*sphere(3))  # 642 unknowns: above DENSE_LIMIT, the sparse path


@pytest.fixture
def arpack_only(monkeypatch):
    """Make the block method (when present) fail, so that ARPACK and its retry run."""
    if hasattr(eigen, "block_krylov_schur"):

        def no_block(*a, **kw):
            raise KrylovError("block method disabled by the test")

        monkeypatch.setattr(eigen, "block_krylov_schur", no_block)


def failing_eigsh(times: int, calls: list):
    def fake(A, k=6, **kw):
        calls.append(kw.get("ncv"))
        if len(calls) <= times:
            raise spla.ArpackNoConvergence("no convergence (test)", np.zeros(0), np.zeros((0, 0)))
        return REAL_EIGSH(A, k=k, **kw)

    return fake


def test_nonconvergence_once_is_retried(problem, monkeypatch, arpack_only):
    calls: list = []
    monkeypatch.setattr(spla, "eigsh", failing_eigsh(1, calls))
    b = solve_bundle(problem, "", 6)
    assert len(calls) == 2 and calls[1] > calls[0]  # retried with a larger Krylov space
    assert b.solver.attempts >= 2 and b.residuals.max() < 1e-8


def test_nonconvergence_always_is_a_clear_error(
    problem, monkeypatch, arpack_only, tmp_path, capsys
):
    calls: list = []
    monkeypatch.setattr(spla, "eigsh", failing_eigsh(10**6, calls))
    with pytest.raises(EigenSolverError, match="eigensolver did not converge for k=6"):
        solve_bundle(problem, "", 6)
    assert len(calls) == 2
    p = write_off(tmp_path / "s.off", problem.V, problem.F)
    line = cli_error(["spectrum", str(p), "--k", "6"], capsys)
    assert "eigensolver did not converge" in line and "try a smaller k" in line


def test_k_larger_than_dofs(problem, tmp_path, capsys):
    with pytest.raises(
        EigenSolverError,
        match="k = 700 eigenpairs requested but the problem has only 642 degrees of freedom",
    ):
        solve_bundle(problem, "", 700)
    p = write_off(tmp_path / "s.off", problem.V, problem.F)
    assert "only 642 degrees of freedom" in cli_error(["spectrum", str(p), "--k", "700"], capsys)
    assert "--k must be positive" in cli_error(["spectrum", str(p), "--k", "0"], capsys)


def test_shift_at_an_eigenvalue_recovers(problem):
    """Documented recovery: CHOLMOD refuses the singular A − σB, SuperLU factorizes it (the
    pivot is tiny, not zero) and shift-invert still returns the right eigenvalues."""
    ref = solve_bundle(problem, "", 6)
    lam1 = float(ref.eigenvalues[1])
    # exactly at λ0 = 0: A is singular by construction; CHOLMOD refuses it or (in the
    # bandwidth-reducing order) meets a rounding-sized positive pivot, and either way the
    # constants are locked, so the eigenvalues are right
    b = solve_bundle(problem, "", 6, shift=0.0)
    assert b.solver.factorization in ("superlu", "cholmod")
    np.testing.assert_allclose(b.eigenvalues, ref.eigenvalues, rtol=1e-9, atol=1e-9)
    # exactly at a computed λ1 the factor may have a zero pivot in floating point: then the
    # error must be the clear one, otherwise the eigenvalues must be right
    try:
        b = solve_bundle(problem, "", 6, shift=lam1)
    except EigenSolverError as exc:
        assert "singular" in str(exc) and "choose another shift" in str(exc)
    else:
        np.testing.assert_allclose(b.eigenvalues, ref.eigenvalues, rtol=1e-9, atol=1e-9)
    with pytest.raises(EigenSolverError, match="CHOLMOD failed: Matrix is not positive definite"):
        solve_bundle(problem, "", 6, shift=1.5 * lam1, factorization="cholmod")


def test_shift_exactly_singular_is_a_clear_error(problem, monkeypatch):
    def singular(*a, **kw):
        raise RuntimeError("Factor is exactly singular")

    lam1 = float(solve_bundle(problem, "", 6).eigenvalues[1])
    monkeypatch.setattr(spla, "splu", singular)
    with pytest.raises(EigenSolverError, match="singular"):  # CHOLMOD refuses, SuperLU fails
        solve_bundle(problem, "", 6, shift=1.5 * lam1)


def test_memory_estimate_and_refusal(problem):
    A, B = problem.discretization.matrices(spectra.transition_set(problem.generators, ""))
    C = (A + 0.1 * B).tocsc()
    est = estimate_factor_memory(C)
    n = C.shape[0]
    assert est == int(61.2 * n * np.log2(n) + 22.4 * C.nnz)
    assert check_memory(C, available=10 * 2**30, k=6) >= est
    with pytest.raises(
        ResourceError,
        match=r"not enough memory: factorizing A - sigma B \(642 "
        r"unknowns, .* KiB \(x1.5 margin\), 1000 B available; use a lower "
        r"--order or a coarser mesh",
    ):
        check_memory(C, available=1000, k=6)
    assert isinstance(ResourceError("x"), ValueError)  # the CLI maps it to exit 1
    assert machine.available_memory() is None or machine.available_memory() > 0


def test_memory_refusal_through_cli(problem, monkeypatch, tmp_path, capsys):
    p = write_off(tmp_path / "s.off", problem.V, problem.F)
    monkeypatch.setattr(resources, "available_memory", lambda: 100_000)
    line = cli_error(["spectrum", str(p), "--k", "6"], capsys)
    assert "not enough memory" in line
    monkeypatch.undo()
    cli_ok(["spectrum", str(p), "--k", "6"], capsys)
