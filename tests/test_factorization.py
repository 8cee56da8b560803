"""The factorization interface: its backends, the choice, one warning per fallback, provenance."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import igl
import numpy as np
import pytest
import scipy.sparse as sp

from descriptors.common.provenance import package_versions
from descriptors.linalg import cholespy_solver, cholmod, factorization, superlu
from descriptors.linalg.factorization import (
    Analyses,
    FactorizationError,
    SingularMatrixError,
    backend_info,
    factorize,
)
from descriptors.provenance import provenance
from descriptors.surfaces.torus_of_revolution import torus_of_revolution

ROOT = Path(__file__).resolve().parents[1]


def grid_laplacian(n: int = 30, shift: float = 0.01) -> sp.csc_matrix:
    T = sp.diags([-1.0, 2.0 + shift, -1.0], [-1, 0, 1], shape=(n, n))
    return (sp.kron(sp.eye(n), T) + sp.kron(T, sp.eye(n))).tocsc()


@pytest.mark.parametrize("backend", [cholmod, cholespy_solver, superlu])
def test_every_backend_solves_vectors_and_blocks(backend):
    C = grid_laplacian()
    fac = factorization.Factorization(C, backend, Analyses())
    assert (fac.backend, fac.description, fac.kind) == (
        backend.NAME,
        backend.DESCRIPTION,
        backend.LIBRARY,
    )
    R = np.random.default_rng(0).standard_normal((C.shape[0], 3))
    X = fac.solve(R)
    assert np.abs(C @ X - R).max() < 1e-10 * np.abs(R).max()
    assert np.abs(C @ fac.solve(R[:, 1]) - R[:, 1]).max() < 1e-10 * np.abs(R).max()
    assert fac.solves == 4 and fac.factor_seconds > 0.0


def _hermitian_grid() -> sp.csc_matrix:
    C = grid_laplacian().astype(complex)
    return (C + 0.003j * (sp.eye(C.shape[0], k=1) - sp.eye(C.shape[0], k=-1))).tocsc()


def test_cholmod_factorizes_a_complex_hermitian_matrix_itself():
    C = _hermitian_grid()
    fac = factorize(C)
    assert not fac.embedded and fac.kind == "cholmod"
    b = np.random.default_rng(1).standard_normal(C.shape[0]) * (1 + 1j)
    x = fac.solve(b)
    assert np.iscomplexobj(x) and np.abs(C @ x - b).max() < 1e-10 * np.abs(b).max()
    R = np.random.default_rng(2).standard_normal((C.shape[0], 5)) * (1 - 2j)
    X = fac.solve(R)
    assert X.shape == R.shape and np.abs(C @ X - R).max() < 1e-10 * np.abs(R).max()
    assert fac.solves == 6


def test_a_complex_matrix_goes_through_its_real_embedding_without_a_complex_backend():
    C = _hermitian_grid()
    fac = factorize(C, "superlu")
    assert fac.embedded and fac.kind == "superlu"
    b = np.random.default_rng(1).standard_normal(C.shape[0]) * (1 + 1j)
    x = fac.solve(b)
    assert np.iscomplexobj(x) and np.abs(C @ x - b).max() < 1e-10 * np.abs(b).max()


def test_a_complex_factor_shares_the_analysis_of_its_real_pattern():
    C = _hermitian_grid()
    analyses = Analyses()
    real = factorize(C.real.tocsc(), analyses=analyses)
    cplx = factorize(C, analyses=analyses)
    assert len(analyses) == 1
    b = np.random.default_rng(3).standard_normal(C.shape[0])
    assert np.abs(C.real @ real.solve(b) - b).max() < 1e-10 * np.abs(b).max()
    assert np.abs(C @ cplx.solve(b) - b).max() < 1e-10 * np.abs(b).max()


def test_the_choice_and_its_errors():
    C = grid_laplacian()
    assert factorize(C).backend == "cholmod"
    assert factorize(C, "superlu").backend == "superlu"
    # not positive definite: "auto" falls back to SuperLU, "cholmod" says why
    indefinite = (C - 1.0 * sp.eye(C.shape[0])).tocsc()
    assert factorize(indefinite).backend == "superlu"
    with pytest.raises(FactorizationError, match="CHOLMOD failed: Matrix is not positive"):
        factorize(indefinite, "cholmod")
    with pytest.raises(SingularMatrixError):
        factorize(sp.csc_matrix((C.shape[0], C.shape[0])), "superlu")
    with pytest.raises(ValueError, match="factorization must be one of"):
        factorize(C, "dense")


def test_backend_info_and_provenance_name_the_backend_and_its_blas():
    info = backend_info()
    assert info["factorization"] == factorization.auto_backend().NAME == "cholmod"
    assert info["description"] == cholmod.DESCRIPTION
    assert info["blas"] == "reference" or Path(info["blas"]).name.startswith("libopenblas")
    prov = provenance()
    assert {k: prov[k] for k in package_versions()} == package_versions()
    assert (prov["factorization"], prov["blas"]) == (info["factorization"], info["blas"])


# A fresh process with one thing broken before the first factorization; two solves, and the
# fallback said once on stderr.
_FALLBACK = """
import sys
{breakage}
from descriptors.linalg.eigen import eigensolve
from descriptors.linalg.factorization import backend_info
from descriptors.spectra import prepare, solve_bundles
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
p = prepare(*torus_of_revolution(1.0, 0.4, 40, 16))
s = solve_bundles(p, 8, "all", workers=1)
print(s.bundles[0].solver.factorization, backend_info()["factorization"], backend_info()["blas"])
print(" ".join(repr(float(b.eigenvalues[3])) for b in s.bundles))
"""

_BREAKAGES = {
    "layout": (
        "import descriptors.linalg.cholmod_library as c; c.layout_ok = lambda lib: False",
        "does not have the cholmod_common layout",
        ("cholmod", "cholespy"),
    ),
    "metis": (
        # all four bundles share one analysis: METIS orders it
        "import descriptors.linalg.metis as m; m.takes_64_bit_indices = lambda lib: False",
        "does not take 64-bit indices",
        ("cholmod", "cholmod"),
    ),
    "no cholespy": (
        "sys.modules['cholespy'] = None",
        "cholespy is not installed",
        ("superlu", "superlu"),
    ),
}


def _run(breakage: str) -> tuple[list[str], str]:
    out = subprocess.run(
        [sys.executable, "-c", _FALLBACK.format(breakage=breakage)],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines(), out.stderr


@pytest.mark.parametrize("case", sorted(_BREAKAGES))
def test_a_fallback_warns_once_and_gives_the_same_spectra(case):
    breakage, message, (used, active) = _BREAKAGES[case]
    (line, values), stderr = _run(breakage)
    assert stderr.count(message) == 1, stderr
    got_used, got_active, blas = line.split()
    assert (got_used, got_active) == (used, active)
    assert (blas == "None") == (active == "superlu")
    (_, ref), clean = _run("")
    assert clean.strip() == ""  # nothing said when nothing falls back
    a, b = np.array(ref.split(), dtype=float), np.array(values.split(), dtype=float)
    assert np.abs(a - b).max() < 1e-9 * a.max()


def test_every_cli_json_has_the_provenance_and_verbose_prints_it(tmp_path):
    V, F = torus_of_revolution(1.0, 0.4, 24, 10)
    mesh = tmp_path / "torus.off"
    igl.write_triangle_mesh(str(mesh), V, F)
    out = tmp_path / "s.json"
    run = subprocess.run(
        [sys.executable, "-m", "bundledna.cli", "-v", "spectrum", str(mesh), "--k", "4",
         "--json", str(out)],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    doc = json.loads(out.read_text())
    assert list(doc)[-1] == "provenance"  # after the document's own keys
    assert {k: doc["provenance"][k] for k in package_versions()} == package_versions()
    assert doc["provenance"]["factorization"] == "cholmod"
    line = next(ln for ln in run.stderr.splitlines() if "provenance: " in ln)
    assert json.loads(line.split("provenance: ", 1)[1]) == doc["provenance"]
    # without -v: the same document, nothing about provenance on stderr
    quiet = subprocess.run(
        [sys.executable, "-m", "bundledna.cli", "spectrum", str(mesh), "--k", "4", "--json", "-"],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
    )  # fmt: skip
    assert quiet.returncode == 0 and "provenance" not in quiet.stderr
    assert json.loads(quiet.stdout)["provenance"] == doc["provenance"]
