"""Heat kernel signatures on line bundles (descriptors.signatures.heat)."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.bundles.solve import default_shift, solve_bundles
from descriptors.linalg.eigen import eigensolve
from descriptors.signatures.heat import (
    SOG,
    auto_times,
    heat_kernel_signature,
    heat_trace,
    hks_values,
    scale_invariant_hks,
    spectra_hks,
)
from descriptors.surfaces.flat_orientable import flat_torus
from descriptors.surfaces.perturbations import add_noise
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from descriptors.topology.classes import transition_set
from tests.conftest import shared_mesh


def _face_set_boundary(topo, face_mask: np.ndarray) -> np.ndarray:
    """Interior edges with exactly one of their two faces in the set (a Z2 coboundary)."""
    ef = topo.edge_faces
    interior = topo.edge_face_count == 2
    a = face_mask[ef[:, 0]]
    b = np.where(ef[:, 1] >= 0, face_mask[np.maximum(ef[:, 1], 0)], False)
    return interior & (a ^ b)


@pytest.fixture(scope="module")
def torus_spectra():
    V, F = torus_of_revolution(1.0, 0.4, 60, 24)
    return solve_bundles(prepare(V, F), 200, "all")


# (1) gauge independence ------------------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2])
def test_gauge_independence_under_face_set_boundary(order):
    # Noise breaks the torus' symmetries, so the eigenvalues are simple and the truncated sums
    # of the two gauges agree term by term (no rotation inside a degenerate cluster).
    V, F = torus_of_revolution(1.0, 0.4, 20, 9)
    V = add_noise(V, F, 0.1, seed=3)
    p = prepare(V, F, order=order)
    disc, topo, n = p.discretization, p.discretization.topo, p.info.vertices
    rng = np.random.default_rng(7)
    k = 40
    t = auto_times(np.array([0.0, 1.0, 200.0]), 5)  # a fixed spread of times
    for chi in ("10", "01", "11"):
        S = transition_set(p.generators, chi)
        D = _face_set_boundary(topo, rng.random(len(F)) < 0.4)
        S2 = S ^ D
        assert D.sum() > 10 and np.any(S2 != S)
        # the gauge really changes: some vertex signs differ between S and S2
        assert np.any(disc.node_signs(S) != disc.node_signs(S2))
        out = []
        for s_ in (S, S2):
            A, B = disc.matrices(s_)
            r = eigensolve(A, B, k, default_shift(p))
            out.append((r.eigenvalues, r.eigenvectors[:n]))
        (l1, X1), (l2, X2) = out
        np.testing.assert_allclose(l2, l1, rtol=1e-8, atol=1e-10)
        h1, h2 = hks_values(l1, X1, t), hks_values(l2, X2, t)
        assert np.max(np.abs(h2 - h1) / h1) < 1e-6
        # the gauge-dependent values themselves differ (the square is what removes the sign)
        assert np.max(np.abs(np.abs(X1[:, 1]) - np.abs(X2[:, 1]))) < 1e-6
        assert np.max(np.abs(X1[:, 1] * np.sign(X1[0, 1]) - X2[:, 1] * np.sign(X2[0, 1]))) > 1e-3


def test_hks_differs_between_bundles(torus_spectra):
    # sanity for the test above: a different class gives a different HKS
    h = spectra_hks(torus_spectra, auto_times(torus_spectra.bundles[0].eigenvalues, 5))
    assert np.max(np.abs(h[0].values - h[2].values) / h[0].values) > 0.1


# (2) HKS_trivial >= HKS_xi ---------------------------------------------------------------


def _check_domination(spectra, rtol=1e-6):
    t = auto_times(spectra.bundles[0].eigenvalues, 12)
    sigs = spectra_hks(spectra, t)
    triv = sigs[0]
    worst_gap, best_drop = np.inf, 0.0
    for s in sigs[1:]:
        ok = triv.converged(rtol) & s.converged(rtol)
        assert ok.sum() >= 6, "too few converged times for the test to mean anything"
        # rounding allowance: at short times the two agree to ~1e-14 (the difference, a heat
        # kernel between x and its far-away lift, is exponentially small)
        allow = 1e-12 * triv.values[:, ok] + 10 * rtol * triv.values[:, ok]
        gap = triv.values[:, ok] - s.values[:, ok]
        assert np.all(gap >= -allow), f"bundle {s.chi}: min gap {gap.min():.3e}"
        worst_gap = min(worst_gap, float((gap / triv.values[:, ok]).min()))
        best_drop = max(best_drop, float((gap / triv.values[:, ok]).max()))
    # the nontrivial bundles really cool down at long times
    assert best_drop > 0.5
    return worst_gap, best_drop


def test_trivial_dominates_on_torus(torus_spectra):
    _check_domination(torus_spectra)


def test_trivial_dominates_on_kitten():
    V, F = load_mesh(shared_mesh("kitten.off"))
    _check_domination(solve_bundles(prepare(V, F), 100, "all"))


def test_converged_flags_match_actual_truncation(torus_spectra):
    # the truncation check is honest: where it says converged at 1e-6 with K = 60, the
    # K = 60 sum agrees with the K = 200 sum to 1e-6
    b = torus_spectra.bundles[1]
    t = auto_times(b.eigenvalues[:60], 20)

    class Cut:
        eigenvalues = b.eigenvalues[:60]
        eigenvectors = b.eigenvectors[:, :60]

    short = heat_kernel_signature(Cut, t)
    full = heat_kernel_signature(b, t)
    ok = short.converged(1e-6)
    assert 0 < ok.sum() < len(t)  # the range has both kinds of times
    err = np.max(np.abs(short.values - full.values) / full.values, axis=0)
    assert np.all(err[ok] < 1e-6)
    assert err[~ok].max() > 1e-6  # and the flag is not merely pessimistic everywhere


# (3) torus of revolution: HKS depends on the tube angle only -----------------------------


def test_torus_hks_depends_only_on_tube_angle(torus_spectra):
    # Rotation by 2π/nu about the axis maps this mesh onto itself exactly and fixes every
    # Z2 class, so the discrete HKS is invariant under i -> i+1 up to the solver tolerance —
    # provided every eigenspace is either wholly in the truncated sum or wholly out. Eigenvalues
    # come in ±k pairs: drop the last cluster. Tolerance 1e-8 relative (eigenvector residuals
    # ~1e-12; the square roots of eigenvalue splits inside clusters set the floor).
    nu, nv = 60, 24
    for b in torus_spectra.bundles:
        lam = b.eigenvalues
        last = np.flatnonzero(np.abs(lam - lam[-1]) <= 1e-6 * lam[-1])[0]
        t = auto_times(lam, 8)
        H = hks_values(lam[:last], b.eigenvectors[:, :last], t).reshape(nu, nv, len(t))
        spread = (H.max(axis=0) - H.min(axis=0)) / H.mean(axis=0)
        assert spread.max() < 1e-8, f"{b.chi}: {spread.max():.2e}"
        # and it does depend on the tube angle (outer vs inner equator)
        assert np.max(np.abs(H[0, 0] - H[0, nv // 2]) / H[0, 0]) > 1e-2


# (4) heat trace and time range -----------------------------------------------------------


def test_heat_trace_weyl_small_t():
    # Z(t) = A/(4πt) + χ/6 + O(t) with χ = 0 on a torus. At t = 0.08 the truncated sum
    # (K = 300) has converged (estimated tail 7e-10) and the deviation is the P1 error
    # (eigenvalues too large by O(h²λ²)) plus the O(t) curvature term: measured 1.2 %;
    # allow 2 %. Nontrivial bundles have the same local leading term.
    V, F = torus_of_revolution(1.0, 0.4, 90, 36)
    p = prepare(V, F)
    s = solve_bundles(p, 300, "all")
    A = p.info.area
    t = np.array([0.08])
    weyl = A / (4 * np.pi * t)
    for h in spectra_hks(s, t):
        assert h.trace_tail[0] < 1e-6
        assert abs(h.trace[0] / weyl[0] - 1) < 0.02
    # and the trace at large time: trivial -> 1 (λ_0 = 0), nontrivial -> 0
    big = np.array([50.0])
    assert heat_trace(s.bundles[0].eigenvalues, big)[0] == pytest.approx(1.0, abs=1e-6)
    assert heat_trace(s.bundles[1].eigenvalues, big)[0] < 1e-3


def test_heat_trace_flat_torus_all_bundles():
    # flat torus: Poisson summation gives Z = A/(4πt) (1 + O(e^{-b²/4t})) for every bundle;
    # at t = 0.01 only the P1 error is left (measured 0.57 %); allow 1 %.
    V, F, L = flat_torus(1.0, 0.7, 60, 42)
    p = prepare(V, F, lengths=L)
    s = solve_bundles(p, 150, "all")
    t = np.array([0.01])
    for h in spectra_hks(s, t):
        assert abs(h.trace[0] * 4 * np.pi * t[0] / p.info.area - 1) < 0.01


def test_auto_times_ranges(torus_spectra):
    triv, non = torus_spectra.bundles[0], torus_spectra.bundles[1]
    t = auto_times(triv.eigenvalues, 50)
    assert len(t) == 50 and np.all(np.diff(np.log(t)) > 0)
    np.testing.assert_allclose(np.diff(np.log(t)), np.log(t[1] / t[0]), rtol=1e-10)
    assert t[0] == pytest.approx(SOG / triv.eigenvalues[-1], rel=1e-12)
    assert t[-1] == pytest.approx(SOG / triv.eigenvalues[1], rel=1e-12)  # λ_0 = 0 skipped
    t2 = auto_times(non.eigenvalues, 50)
    assert t2[-1] == pytest.approx(SOG / non.eigenvalues[0], rel=1e-12)  # λ_0 > 0 used
    assert auto_times(triv.eigenvalues, 1)[0] == pytest.approx(np.sqrt(t[0] * t[-1]))
    with pytest.raises(ValueError):
        auto_times(np.zeros(3), 5)
    with pytest.raises(ValueError):
        auto_times(triv.eigenvalues, 0)


def test_scaled_hks_and_trace_identity(torus_spectra):
    # scaled = raw / Z; and Z = Σ_k e^{−tλ_k} f_kᵀ B f_k (B-orthonormality of the vectors)
    b = torus_spectra.bundles[2]
    t = auto_times(b.eigenvalues, 6)
    raw = heat_kernel_signature(b, t)
    sc = heat_kernel_signature(b, t, scaled=True)
    np.testing.assert_allclose(sc.values * raw.trace[None, :], raw.values, rtol=1e-13)
    assert sc.scaled and not raw.scaled and raw.chi == b.chi
    # Σ_k e^{−tλ_k} fᵀ B f = Z: the quadratic form (B-orthonormality), vectorized
    _, B = torus_spectra.problem.discretization.matrices(b.transition)
    X = b.eigenvectors
    Z = np.exp(-np.outer(t, b.eigenvalues)) @ np.einsum("ik,ik->k", X, B @ X)
    np.testing.assert_allclose(Z, raw.trace, rtol=1e-10)


def test_scale_invariant_hks_under_scaling():
    # uniform scaling by s: λ -> λ/s², f_k(x)² -> f_k(x)²/s². With the default τ window taken
    # from the automatic range (which moves by exactly 2 log_α s), the SI-HKS is unchanged
    V, F = torus_of_revolution(1.0, 0.4, 30, 12)
    outs = []
    for s in (1.0, 2.5):
        sp_ = solve_bundles(prepare(V * s, F), 60, "01")
        b = sp_.bundles[0]
        outs.append(scale_invariant_hks(b.eigenvalues, b.eigenvectors, n_freq=6))
    a, c = outs
    assert a.values.shape == (len(V), 6)
    # same mesh scaled: the eigenpairs scale exactly, the τ grid shifts exactly (measured
    # 3e-13 relative); 1e-8 allows for the solver
    rel = np.abs(a.values - c.values).max() / np.abs(a.values).max()
    assert rel < 1e-8
    # while the raw HKS at fixed times changes a lot under the same scaling
    sp1 = solve_bundles(prepare(V, F), 60, "01").bundles[0]
    sp2 = solve_bundles(prepare(V * 2.5, F), 60, "01").bundles[0]
    tt = [0.5]
    assert (
        np.max(
            np.abs(
                hks_values(sp1.eigenvalues, sp1.eigenvectors, tt)
                / hks_values(sp2.eigenvalues, sp2.eigenvectors, tt)
                - 1
            )
        )
        > 0.1
    )


def test_bad_inputs():
    lam = np.array([0.0, 1.0, 2.0])
    X = np.ones((5, 3))
    with pytest.raises(ValueError):
        hks_values(lam, X, [-1.0])
    with pytest.raises(ValueError):
        hks_values(lam, X[:, :2], [1.0])
    with pytest.raises(ValueError):
        scale_invariant_hks(lam, X, alpha=1.0)
