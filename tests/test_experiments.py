"""Quick modes of the experiments: files written, numbers sane."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bundledna.cli import main as cli_main
from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.surfaces.genus_surface import genus_surface
from descriptors.surfaces.perturbations import remesh
from descriptors.surfaces.torus_of_revolution import torus_loops, torus_of_revolution
from experiments import deformation as D
from experiments import labelled_spectra, thickening
from experiments.datasets import write_dataset
from experiments.figures import fig7_spectra, fig9_boundary, validation_table
from experiments.report.view3d import bundle_view
from experiments.retrieval_descriptors import cotan_spectrum
from experiments.retrieval_protocol import (
    bootstrap_ci,
    cross_validated,
    rankings,
    tolerant_distances,
)
from experiments.retrieval_study import run_study


@pytest.fixture(scope="module")
def genus1_case():
    return thickening.genus_case(1, 14)


def test_thickening_frames_start_at_frame_one_and_grow_inside_the_bump(genus1_case):
    c = genus1_case
    frames = thickening.thickening_frames(c.V, c.F, c.center, c.radius, c.amount, 5)
    assert np.array_equal(frames[0], c.V)
    disp = [np.linalg.norm(f - c.V, axis=1) for f in frames]
    outside = np.linalg.norm(c.V - c.center, axis=1) >= c.radius
    assert all(np.all(d[outside] == 0) for d in disp)
    assert np.all(np.diff([d.max() for d in disp]) > 0)
    w = thickening.bump_weights(c.V, c.center, c.radius)
    assert disp[-1].max() == pytest.approx(c.amount * w.max(), rel=1e-6)


def test_reference_loops_are_nontrivial_and_independent(genus1_case):
    c = genus1_case
    p = prepare(c.V, c.F)
    s = solve_bundles(p, 2)
    tube = [labelled_spectra.holonomies(p, b.transition, [c.tube_loop])[0] for b in s.bundles]
    along = [labelled_spectra.holonomies(p, b.transition, [c.along_loop])[0] for b in s.bundles]
    # the two loops form a basis of H_1: the four bundles have four distinct signatures
    assert len(set(zip(tube, along, strict=True))) == 4
    assert sorted(tube) == [-1, -1, 1, 1]


def test_transfer_loop_keeps_the_homology_class():
    V, F = torus_of_revolution(1.0, 0.4, 30, 12)

    V2, F2 = remesh(V, F, seed=3)
    par, mer = torus_loops(30, 12)
    p1, p2 = prepare(V, F), prepare(V2, F2)
    s1, s2 = solve_bundles(p1, 2), solve_bundles(p2, 2)
    loops2 = [thickening.transfer_loop(V, lp, p2.V, p2.F) for lp in (par, mer)]
    sig1 = sorted(labelled_spectra.holonomies(p1, b.transition, [par, mer]) for b in s1.bundles)
    sig2 = sorted(labelled_spectra.holonomies(p2, b.transition, loops2) for b in s2.bundles)
    assert sig1 == sig2 == sorted([(1, 1), (1, -1), (-1, 1), (-1, -1)])


def test_deformation_quick_run_writes_sane_files(genus1_case, tmp_path):
    res = D.run_case(genus1_case, n_frames=6, k=10, n_noise=6, n_remesh=2)
    for name, snr in res.snr_noise.items():
        assert snr[0] == 0.0, name  # frame 1 is the reference
        assert np.all(np.isfinite(snr)) and np.all(snr >= 0)
    for chi, E in res.eigenvalues.items():
        assert E.shape == (6, 10)
        # spectral curves are continuous: small relative steps between consecutive frames
        assert np.max(np.abs(np.diff(E, axis=0)) / E[:-1]) < 0.1, chi
    assert res.remeshes_used == 2
    doc = D.write_outputs(res, tmp_path, {"test": True})
    for f in doc["files"].values():
        assert (tmp_path / f).stat().st_size > 0
    saved = json.loads((tmp_path / "genus1.json").read_text())
    assert saved["versions"]["numpy"] == np.__version__
    assert set(saved["verdict"]["ranking"]) == set(res.chis)
    csv = pd.read_csv(tmp_path / "genus1_eigenvalues.csv", dtype={"chi": str})
    assert len(csv) == 4 * 6 * 10


def test_cotan_baseline_equals_trivial_p1_spectrum():
    V, F = genus_surface(1, 14)
    lam_b, area = cotan_spectrum(V, F, 12)
    p = prepare(V, F, order=1)
    lam = solve_bundles(p, 12, bundles="trivial").bundles[0].eigenvalues
    assert area == pytest.approx(p.info.area, rel=1e-12)
    np.testing.assert_allclose(lam_b[1:], lam[1:], rtol=1e-8)
    assert abs(lam_b[0]) < 1e-8


def test_validation_table_quick_converges_at_the_theoretical_rates(tmp_path):
    df = validation_table(tmp_path, quick=True, k=10)
    assert (tmp_path / "validation.csv").is_file() and (tmp_path / "validation.md").is_file()
    assert (tmp_path / "validation.png").stat().st_size > 0
    flat = df[~df["shape"].str.contains("revolution")].dropna(subset=["rate"])
    for order in (1, 2, 3):
        rates = flat[flat["order"] == order]["rate"]
        assert rates.min() > 2 * order - 0.8, (order, rates.tolist())
    finest = flat.groupby(["shape", "order"]).tail(1)
    bounds = {1: 0.2, 2: 5e-3, 3: 5e-5}  # 12-cell grids, first 10 eigenvalues
    for row in finest.itertuples():
        assert row.max_rel_error < bounds[row.order], (row.shape, row.order)
    torus = df[df["shape"].str.contains("revolution")].dropna(subset=["rate"])
    assert torus["rate"].between(1.5, 2.5).all()  # polyhedral geometry: O(h^2) at every order


def test_dataset_is_deterministic_under_the_seed(tmp_path):
    kw = dict(quick=True, members=2, classes=("torus_r30", "g2_plain"))
    m1 = write_dataset(tmp_path / "a", seed=5, **kw)
    write_dataset(tmp_path / "b", seed=5, **kw)
    write_dataset(tmp_path / "c", seed=6, **kw)
    rows = pd.read_csv(m1)
    assert len(rows) == 4 and set(rows["label"]) == {"torus_r30", "g2_plain"}
    for rel in rows["path"]:
        assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes()
    assert any(
        (tmp_path / "a" / rel).read_bytes() != (tmp_path / "c" / rel).read_bytes()
        for rel in rows["path"]
    )


def test_retrieval_study_tiny(tmp_path):
    m = write_dataset(
        tmp_path / "ds", quick=True, members=3, classes=("torus_r30", "torus_r34", "ring_stretched")
    )
    doc = run_study(m, tmp_path / "out", k_max=10, jobs=1, name="tiny")
    assert [r["descriptor"] for r in doc["table"]] == ["baseline", "trivial", "pooled", "ranked"]
    for r in doc["table"]:
        for m_ in ("NN", "FT", "ST", "E", "DCG", "mAP"):
            assert 0 <= r[f"{m_}_lo"] <= r[m_] <= r[f"{m_}_hi"] <= 1
    assert doc["baseline_vs_trivial_max_rel_diff"] < 1e-8
    assert doc["queries"] == 9
    for f in doc["files"].values():
        assert (tmp_path / "out" / f).stat().st_size > 0


def test_bootstrap_interval_contains_the_mean_and_shrinks():
    rng = np.random.default_rng(0)
    small = rng.uniform(size=20)
    big = rng.uniform(size=2000)
    m, lo, hi = bootstrap_ci(small)
    M, LO, HI = bootstrap_ci(big)
    assert lo <= m <= hi and LO <= M <= HI
    assert HI - LO < (hi - lo) / 3


def test_tolerant_rule_compares_per_value_and_across_beta():
    k = 3
    X = [
        np.array([1.0, 2.0, 3.0]),  # beta 0
        np.array([1.0, 2.0, 3.5]),  # beta 0
        np.array([1.0, 2.0, 3.0, 9.0, 9.0, 9.0]),  # beta 1: same trivial block as shape 0
        np.array([1.0, 2.0, 3.2, 4.0, 4.0, 4.0]),  # beta 1
    ]
    beta = np.array([0, 0, 1, 1])
    D = tolerant_distances(X, beta, "euclidean", np.arange(4))
    assert D[0, 1] == pytest.approx(0.5 / np.sqrt(k))  # same beta: full, per value
    assert D[0, 2] == pytest.approx(0.0)  # other beta: trivial blocks only
    assert D[2, 3] == pytest.approx(np.linalg.norm(X[2] - X[3]) / np.sqrt(2 * k))
    assert np.allclose(D, D.T)
    labels = ["a", "b", "a", "b"]
    ranked = rankings(X, beta, labels, "euclidean", np.arange(4), rule="tolerant")
    assert ranked[0] == ["a", "b", "b"]  # shape 2 (other beta) first, the query left out
    # the beta rule puts the same-beta shape first instead
    assert rankings(X, beta, labels, "euclidean", np.arange(1))[0][0] == "b"
    # descriptors of one length: the plain ranking over all shapes
    T = [x[:k] for x in X]
    Dt = tolerant_distances(T, beta, "log", np.arange(4))
    L = np.log(np.vstack(T))
    assert np.allclose(Dt, np.linalg.norm(L[:, None] - L[None], axis=2) / np.sqrt(k))
    with pytest.raises(ValueError, match="rule"):
        rankings(X, beta, labels, "euclidean", np.arange(1), rule="nearest")


def test_cross_validation_on_a_subset_of_queries():
    rng = np.random.default_rng(0)
    labels = [c for c in "abc" for _ in range(6)]
    centre = {"a": 1.0, "b": 2.0, "c": 3.0}
    X = [centre[c] + 0.05 * rng.standard_normal(4) for c in labels]
    queries = np.array([i for i in range(len(labels)) if i % 6])  # member 0 of each: database
    res = cross_validated({(4, "euclidean"): X}, np.zeros(18, int), labels, queries=queries)
    assert res["per_query"]["query"].tolist() == queries.tolist()
    assert len(res["curves"]) == len(queries)
    assert res["per_query"]["mAP"].min() == 1.0


def test_experiment_cli_rejects_bad_options(tmp_path, capsys):
    assert cli_main(["experiment", "deformation", "--out", str(tmp_path), "--frames", "1"]) == 1
    assert capsys.readouterr().err.startswith("error: ")
    assert cli_main(["experiment", "--help"]) == 0
    assert "deformation" in capsys.readouterr().out
    assert cli_main(["experiment", "nonsense", "--out", str(tmp_path)]) == 1


@pytest.mark.slow
def test_figures_quick(tmp_path):
    doc = fig7_spectra(tmp_path, quick=True, k=10)
    assert doc["distinct_spectra"] >= 6  # 16 bundles, symmetric shape: some coincide
    assert (tmp_path / "fig7_spectra.png").stat().st_size > 0
    doc = fig9_boundary(tmp_path, quick=True, shared=False, k=6)
    assert doc["dirichlet_above_neumann"]
    assert (tmp_path / "fig9_eigenfunctions.png").stat().st_size > 0


def test_view3d_of_a_torus_shows_the_sign_flip_across_the_transition_set():
    V, F = torus_of_revolution(1.0, 0.4, 32, 12)
    fig, doc = bundle_view(V, F, k=8, n_eigenfunctions=2)
    mesh = fig.data[0]
    assert mesh.type == "mesh3d" and mesh.intensitymode == "cell"
    assert len(mesh.intensity) == len(F) and len(mesh.x) == len(V)
    # the first eigenfunction keeps its sign in the gauge except across S and its zero set
    assert doc["face_sign_changes"]["across_S"] > 0.9
    assert doc["face_sign_changes"]["elsewhere"] < 0.1
    assert doc["beta"] == 2 and doc["chi"] != "00"
    # one colouring per eigenfunction, the trivial log HKS and a ratio per nontrivial bundle
    buttons = fig.layout.updatemenus[0].buttons
    assert len(buttons) == 2 + 1 + 3
    lines = [t for t in fig.data if t.type == "scatter3d"]
    assert len(lines) == 3 + 1  # three zero sets and the transition set
    assert doc["zero_sets"][doc["chi"]]["class"] == doc["chi"]
    assert all(0 <= r["min"] <= r["max"] <= 1 + 1e-9 for r in doc["hks_ratio"].values())
