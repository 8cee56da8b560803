"""CHOLMOD through its C interface: factors, shared analyses, refusal, fallback to cholespy."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from descriptors.bundles.problem import prepare
from descriptors.bundles.solid_problem import prepare_solid
from descriptors.bundles.solve import default_shift, solve_bundles
from descriptors.linalg import (
    cholespy_solver,
    cholmod,
    cholmod_library,
    eigen,
    factorization,
    metis,
)
from descriptors.surfaces.solids import solid_torus
from descriptors.surfaces.torus_of_revolution import torus_of_revolution


@pytest.fixture(scope="module")
def problem():
    V, F = torus_of_revolution(1.0, 0.4, 40, 16)
    return prepare(V, F, 1)


def shifted(problem, chi="00"):
    from descriptors.topology.classes import transition_set

    A, B = problem.discretization.matrices(transition_set(problem.generators, chi))
    return (A - default_shift(problem) * B).tocsc()


def test_the_library_loads_and_its_layout_is_checked():
    lib = cholmod_library.load()
    assert lib is not None
    assert cholmod_library.layout_ok(lib)
    assert cholmod_library.probe() == (lib, None)


def test_factor_solves_blocks_and_vectors(problem):
    C = shifted(problem, "10")
    f = cholmod.Factor(C)
    rng = np.random.default_rng(0)
    R = rng.standard_normal((C.shape[0], 5))
    X = f.solve(R)
    assert X.shape == R.shape and X.flags.c_contiguous
    ref = spla.spsolve(C, R)
    assert np.abs(X - ref).max() < 1e-10 * np.abs(ref).max()
    x = f.solve(R[:, 2])
    assert x.shape == (C.shape[0],) and np.abs(x - ref[:, 2]).max() < 1e-10 * np.abs(ref).max()
    # the same factor again, with other block widths (CHOLMOD's workspace is reused)
    assert np.abs(f.solve(R[:, :2]) - ref[:, :2]).max() < 1e-10 * np.abs(ref).max()


def test_one_analysis_serves_every_matrix_with_its_pattern(problem):
    analyses = factorization.Analyses()
    C0, C1 = shifted(problem, "00"), shifted(problem, "11")
    a0 = analyses.of(cholmod.Lower(C0), cholmod.Analysis)
    assert analyses.of(cholmod.Lower(C1), cholmod.Analysis) is a0 and len(analyses) == 1
    f_shared, f_own = cholmod.Factor(C1, a0), cholmod.Factor(C1)
    R = np.random.default_rng(1).standard_normal((C1.shape[0], 3))
    assert np.abs(f_shared.solve(R) - f_own.solve(R)).max() < 1e-12 * np.abs(f_own.solve(R)).max()
    # another pattern gets its own analysis
    C2 = C0 + sp.diags(np.ones(C0.shape[0] - 5), 5) + sp.diags(np.ones(C0.shape[0] - 5), -5)
    assert analyses.of(cholmod.Lower(C2), cholmod.Analysis) is not a0 and len(analyses) == 2


def test_indefinite_matrix_is_refused_and_eigensolve_falls_back_to_superlu(problem):
    C = shifted(problem)
    with pytest.raises(ValueError, match="not positive definite"):
        cholmod.Factor(C - 1e3 * sp.identity(C.shape[0], format="csc"))
    A, B = problem.discretization.matrices()
    r = eigen.eigensolve(A, B, 8, 0.5 * (2.0 + 3.0))  # a shift inside the spectrum
    assert r.factorization == "superlu"


def _counting(real, calls):
    """``real`` wrapped to record the shape of every matrix it is called with."""

    def counted(C, *args, **kwargs):
        calls.append(C.shape)
        return real(C, *args, **kwargs)

    return counted


def test_bundles_share_one_analysis_per_process(problem, monkeypatch):
    made = []
    monkeypatch.setattr(cholmod, "Analysis", _counting(cholmod.Analysis, made))
    s = solve_bundles(problem, 10, "all", workers=1)
    assert len(s.bundles) == 4 and len(made) == 1


def test_without_the_c_interface_cholespy_gives_the_same_spectra(problem, monkeypatch):
    ref = solve_bundles(problem, 12, "all", workers=1)
    used = []
    monkeypatch.setattr(cholespy_solver, "factor", _counting(cholespy_solver.factor, used))
    monkeypatch.setattr(factorization, "cholmod_backend", lambda: cholespy_solver)
    other = solve_bundles(problem, 12, "all", workers=1)
    assert len(used) == 4
    for a, b in zip(ref.bundles, other.bundles, strict=True):
        assert np.abs(a.eigenvalues - b.eigenvalues).max() < 1e-10 * a.eigenvalues.max()
        assert b.solver.factorization == "cholmod"


def test_metis_called_directly_orders_like_cholmods_own_metis(problem, monkeypatch):
    C = shifted(problem, "01")
    low = cholmod.Lower(C)
    order = metis.metis_order(low.n, low.indptr, low.indices, cholmod_library.load())
    assert order is not None and np.array_equal(np.sort(order), np.arange(C.shape[0]))
    # with METIS' default ten refinement iterations, the graph handed over is the one
    # CHOLMOD's own METIS interface builds: the same fill
    monkeypatch.setattr(metis, "_ITERATIONS", 10)
    direct = cholmod.Analysis(low, ordering="metis")  # this small pattern would get AMD
    monkeypatch.setattr(cholmod, "metis_order", lambda n, indptr, rows, lib: None)
    own = cholmod.Analysis(low, ordering="metis")
    assert direct.lnz == own.lnz
    monkeypatch.undo()
    # one iteration: about the same fill (0.6 % more at 100k), the same solutions
    fast = cholmod.Analysis(low, ordering="metis")
    assert 0.95 * own.lnz <= fast.lnz <= 1.05 * own.lnz
    R = np.random.default_rng(2).standard_normal((C.shape[0], 4))
    ref = cholmod.Factor(low, own).solve(R)
    assert np.abs(cholmod.Factor(low, fast).solve(R) - ref).max() < 1e-12 * np.abs(ref).max()


def test_small_patterns_are_ordered_by_amd_with_the_same_solutions(problem, monkeypatch):
    low = cholmod.Lower(shifted(problem, "01"))
    called = []
    monkeypatch.setattr(cholmod, "metis_order", lambda *a: called.append(a))
    amd = cholmod.Analysis(low)
    assert not called and amd.ordering == "amd"
    assert amd.session.c.method[0].ordering == cholmod_library.AMD
    monkeypatch.undo()
    nd = cholmod.Analysis(low, ordering="metis")
    assert nd.lnz != amd.lnz
    R = np.random.default_rng(3).standard_normal((low.n, 4))
    ref = cholmod.Factor(low, nd).solve(R)
    assert np.abs(cholmod.Factor(low, amd).solve(R) - ref).max() < 1e-12 * np.abs(ref).max()


def test_complex_patterns_are_ordered_by_metis_at_any_size(problem):
    C = shifted(problem, "01").tocoo()
    a = np.random.default_rng(4).uniform(0.0, 2.0 * np.pi, C.shape[0])
    gauged = sp.csc_matrix((C.data * np.exp(1j * (a[C.row] - a[C.col])), (C.row, C.col)))
    assert cholmod.Analysis(gauged).ordering == "metis"
    assert cholmod.Analysis(C).ordering == "amd"


def test_one_factorization_gets_amd_and_several_get_metis(problem, monkeypatch):
    """A surface factorized once (one bundle) is ordered by AMD; an analysis that serves
    several factorizations (a worker's bundles) by METIS, whose order it pays once."""
    assert cholmod.Analysis(cholmod.Lower(shifted(problem)), factorizations=2).ordering == "metis"
    C = shifted(prepare(*torus_of_revolution(1.0, 0.4, 160, 100)))
    low = cholmod.Lower(C)
    once = cholmod.Analysis(low)
    assert once.ordering == "amd"
    assert once.lnz <= cholmod.AMD_FILL_PER_LEVEL * np.log2(low.n) * low.indptr[-1]
    assert cholmod.Analysis(low, factorizations=4).ordering == "metis"
    # the expected factorizations reach the analysis through Analyses
    seen = []
    monkeypatch.setattr(cholmod, "Analysis", lambda p, **kw: seen.append(kw) or once)
    cholmod.factor(C, factorization.Analyses(factorizations=8))
    cholmod.factor(C, factorization.Analyses())
    assert seen == [{"factorizations": 8}, {"factorizations": 1}]


def test_bundle_analyses_expect_every_bundle_asked_for(monkeypatch):
    made = []
    real = factorization.Analyses

    def spy(factorizations=1):
        made.append(factorizations)
        return real(factorizations)

    monkeypatch.setattr("descriptors.bundles.solve.Analyses", spy)
    p = prepare(*torus_of_revolution(1.0, 0.4, 24, 12))
    solve_bundles(p, 4, "trivial", workers=1)
    solve_bundles(p, 4, "all", workers=1)
    solve_bundles(p, 4, "00,10", workers=2)  # one each, but the order is that of two
    assert made == [1, 4, 2]


@pytest.mark.parametrize("factorizations", [1, 3])
def test_a_small_solid_whose_amd_fill_is_large_gets_metis(factorizations):
    A, B = prepare_solid(*solid_torus(1.0, 0.4, 40, 5)).discretization.matrices(None)
    low = cholmod.Lower((A + 1e-2 * B).tocsc())
    amd = cholmod.Analysis(low, ordering="amd")
    # 19 entries per entry of the matrix, 1.6 per level of nested dissection
    assert amd.lnz > cholmod.AMD_FILL_PER_LEVEL * np.log2(low.n) * low.indptr[-1]
    chosen = cholmod.Analysis(low, factorizations=factorizations)
    assert chosen.ordering == "metis" and chosen.lnz < amd.lnz
    assert chosen.lnz == cholmod.Analysis(low, ordering="metis").lnz


def test_a_metis_without_64_bit_indices_is_not_called(monkeypatch):
    lib = cholmod_library.load()
    assert metis.takes_64_bit_indices(lib)
    monkeypatch.setattr(metis, "takes_64_bit_indices", lambda lib: False)
    low = cholmod.Lower(sp.identity(10, format="csc"))
    assert metis.metis_order(low.n, low.indptr, low.indices, lib) is None


_BLAS_CHECK = """
import sys
import numpy as np, scipy.sparse as sp
{first}
from descriptors.linalg import cholmod
from descriptors.linalg.runtime import blas_library, configure_process
settings = configure_process()
n = 3000  # a 2-D grid Laplacian: supernodes large enough for CHOLMOD to call the BLAS
T = sp.diags([-1.0, 2.01, -1.0], [-1, 0, 1], shape=(60, 60))
C = (sp.kron(sp.eye(50), T) + sp.kron(sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(50, 50)),
     sp.eye(60))).tocsc()
f = cholmod.Factor(cholmod.Lower(C))
b = np.random.default_rng(0).standard_normal((n, 4))
x = f.solve(b)
print(blas_library() == settings.blas, blas_library())
print(float(np.abs(C @ x - b).max() / np.abs(b).max()))
"""


_NO_CVXOPT = (
    "import importlib.util as u; f = u.find_spec; "
    "u.find_spec = lambda name, *a: None if name == 'cvxopt' else f(name, *a)"
)


@pytest.mark.parametrize("first", ["", "import cholespy", _NO_CVXOPT])
def test_cholmod_calls_cvxopts_openblas_unless_cholespy_came_first(first):
    import os
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", _BLAS_CHECK.format(first=first)],
        capture_output=True, text=True, check=True, timeout=120,
    ).stdout.split()  # fmt: skip
    same, blas, residual = out[-3], out[-2], float(out[-1])
    assert same == "True" and residual < 1e-12
    if first:
        # cholespy's BLAS calls were bound at its import, or there is no cvxopt: the
        # reference BLAS, and the same solutions
        assert blas == "None"
    elif sys.platform.startswith("linux"):
        assert os.path.basename(blas).startswith("libopenblas")
