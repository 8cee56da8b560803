"""Small Hermitian eigenproblems: the divide-and-conquer driver's failures fall back to MRRR.

``data/zheevd_fails.npy`` is a Rayleigh–Ritz matrix of the degree-1 bundle on the level-4
icosphere (k = 16) on which OpenBLAS 0.3.31's ``zheevd`` did not converge."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from descriptors.linalg import small_eigh

H_FAILS = Path(__file__).parent / "data" / "zheevd_fails.npy"
ROOT = Path(__file__).resolve().parents[1]


def _check(H, w, U):
    assert np.all(np.diff(w) >= 0)
    # MRRR's orthogonality on near-degenerate clusters is a few hundred ulps
    assert np.abs(U.conj().T @ U - np.eye(len(w))).max() < 1e-12
    assert np.abs(H @ U - U * w).max() < 1e-13 * np.abs(H).max()


def test_the_matrix_zheevd_failed_on():
    H = np.load(H_FAILS)
    assert np.iscomplexobj(H) and np.array_equal(H, H.conj().T)
    w, U = small_eigh.eigh(H)
    _check(H, w, U)
    np.testing.assert_allclose(w, np.linalg.eigvalsh(H), rtol=0, atol=1e-15)


def test_a_failing_driver_falls_back(monkeypatch):
    rng = np.random.default_rng(0)
    Z = rng.standard_normal((30, 30)) + 1j * rng.standard_normal((30, 30))
    H = Z + Z.conj().T

    def fails(_):
        raise np.linalg.LinAlgError("Eigenvalues did not converge")

    monkeypatch.setattr(small_eigh.np.linalg, "eigh", fails)
    w, U = small_eigh.eigh(H)
    _check(H, w, U)


def test_the_monopole_spectrum_after_the_process_tuning():
    """End to end, in a process tuned as the command line tunes it (where the failure showed):
    the degree-1 bundle on the unit sphere, l(l + 1) − 1/4 with multiplicity 2l + 1."""
    code = (
        "from descriptors.linalg.runtime import configure_process; configure_process()\n"
        "from descriptors.spectra import prepare\n"
        "from descriptors.bundles.connection_spectrum import connection_spectrum\n"
        "from descriptors.surfaces.sphere import sphere\n"
        "s = connection_spectrum(prepare(*sphere(4)), 0, 1, k=16)\n"
        "print(' '.join(map(repr, s.eigenvalues.tolist())))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    lam = np.array(out.stdout.split(), dtype=float)
    ref = np.repeat([0.5, 3.5, 8.5, 15.5], [2, 4, 6, 8])[:16]
    np.testing.assert_allclose(lam, ref, rtol=0.02)
