"""The Fisher combination of bundles: known answers on synthetic draws, folds, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from bundledna.cli import main as cli_main
from experiments import fisher_snr as FS


def _gaussian(p=8, n=4000, seed=0):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(p, p))
    cov = A @ A.T / p + 0.1 * np.eye(p)
    d = rng.normal(size=p)
    draws = rng.multivariate_normal(np.zeros(p), cov, size=n)
    return cov, d, draws


def test_fisher_snr_on_held_out_draws_approaches_the_mahalanobis_norm():
    cov, d, draws = _gaussian()
    fit, held = draws[:2000], draws[2000:]
    w, shrink = FS.fisher_direction(d, fit)
    snr = FS.projection_snr(w, np.array([np.zeros_like(d), d]), held)
    best = float(np.sqrt(d @ np.linalg.solve(cov, d)))
    assert snr[0] == 0.0
    assert abs(snr[1] - best) / best < 0.05
    assert 0.0 <= shrink < 0.05  # many draws: little shrinkage needed
    # no single coordinate (the best a one-feature descriptor can do) comes close
    single = np.abs(d) / np.sqrt(np.diag(cov))
    assert snr[1] > 1.2 * single.max()


def test_fisher_with_fewer_draws_than_features_is_finite_and_beats_coordinates():
    cov, d, draws = _gaussian(p=40, n=2030, seed=1)
    fit, held = draws[:30], draws[30:]  # p > n: Σ alone is singular, shrinkage is needed
    w, shrink = FS.fisher_direction(d, fit)
    snr = FS.projection_snr(w, d[None], held)[0]
    assert np.isfinite(snr) and shrink > 0
    assert snr <= np.sqrt(d @ np.linalg.solve(cov, d)) * 1.05  # cannot beat the optimum
    assert snr > np.max(np.abs(d) / np.sqrt(np.diag(cov)))


def test_folds_are_disjoint_stratified_and_the_fit_reads_only_its_fold():
    kinds = ["noise"] * 11 + ["remesh"] * 5
    a, b = FS.split_folds(kinds, seed=3)
    assert not set(a) & set(b) and sorted([*a, *b]) == list(range(16))
    for fold in (a, b):
        assert {kinds[i] for i in fold} == {"noise", "remesh"}

    # synthetic CaseData: poisoning the held-out draws must not change the fitted direction
    rng = np.random.default_rng(0)
    chis = ("00", "01")
    frames = [{c: 1.0 + 0.01 * t + np.arange(1, 6.0) for c in chis} for t in range(4)]
    draws = [{c: np.arange(1, 6.0) + 0.01 * rng.normal(size=5) for c in chis} for _ in kinds]
    data = FS.CaseData("syn", chis, "00", frames, draws, tuple(kinds))
    fit1 = FS.fit_fisher(data, chis, a, kgrid=(3, 5))
    poisoned = [dict(dr) for dr in draws]
    for i in b:
        poisoned[i] = {c: v * 50.0 for c, v in draws[i].items()}
    data2 = FS.CaseData("syn", chis, "00", frames, poisoned, tuple(kinds))
    fit2 = FS.fit_fisher(data2, chis, a, kgrid=(3, 5))
    assert (fit1["k"], fit1["transform"]) == (fit2["k"], fit2["transform"])
    np.testing.assert_array_equal(fit1["w"], fit2["w"])


def test_fisher_cli_quick_writes_the_files(tmp_path):
    assert (
        cli_main(
            [
                "experiment",
                "fisher",
                "--out",
                str(tmp_path),
                "--quick",
                "--no-shared",
                "--frames",
                "3",
            ]
        )
        == 0
    )
    for f in ("fisher.json", "fisher.csv", "fisher.md", "fisher.png"):
        assert (tmp_path / f).stat().st_size > 0, f
    doc = json.loads((tmp_path / "fisher.json").read_text())
    assert set(doc["cases"]) == {"genus1", "genus2"}
    table = pd.read_csv(tmp_path / "fisher.csv")
    for m in FS.METHODS:
        assert np.all(np.isfinite(table[m])) and np.all(table[m] > 0), m
    assert "fisher_all/trivial" in (tmp_path / "fisher.md").read_text()
