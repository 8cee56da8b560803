"""Holonomy sweep: phases mapped per mesh, real ends, a tiny end-to-end run, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bundledna.cli import main as cli_main
from descriptors.bundles.holonomy import holonomy_spectrum
from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundle
from descriptors.surfaces.perturbations import remesh
from experiments import figures_sweep as FS
from experiments import holonomy_phases as P
from experiments import holonomy_sweep as H
from experiments import sweep_result, thickening


def rel_err(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))))


@pytest.fixture(scope="module")
def genus1():
    """Small genus-1 case (its tube loop is not a reference loop: w = (1, 1))."""
    case = thickening.genus_case(1, 12)
    frames = thickening.thickening_frames(case.V, case.F, case.center, case.radius, case.amount, 4)
    p1 = prepare(frames[0], case.F)
    refs = P.reference_loops(p1)
    w = P.tube_weights(p1, refs, case.tube_loop, case.along_loop)
    return case, frames, p1, refs, w


def test_phases_give_the_wanted_holonomy_around_the_tube_and_along_the_handle(genus1):
    case, frames, p1, refs, w = genus1
    # the tube loop is ± the sum of both reference loops here: "t on one reference loop, 0 on
    # the other" is another bundle (nonzero phase along the handle)
    assert w.tolist() in ([1, 1], [1, -1], [-1, 1], [-1, -1])
    for V in (frames[0], frames[-1]):
        p = p1 if V is frames[0] else prepare(V, case.F)
        E_inv = P.integer_inverse(P.exponent_matrix(p, refs))
        for t in (0.1, 0.3, 0.45):
            a = P.generator_phases(E_inv, t * w)
            assert P.circular_gap(P.loop_phase(p, case.tube_loop, a), t) < 1e-12
            assert P.circular_gap(P.loop_phase(p, case.along_loop, a), 0.0) < 1e-12
            for lp, wj in zip(refs, w, strict=True):
                assert P.circular_gap(P.loop_phase(p, lp, a), t * wj) < 1e-12
        naive = P.generator_phases(E_inv, np.array([0.3, 0.0]))
        assert P.circular_gap(P.loop_phase(p, case.along_loop, naive), 0.0) > 0.1


def test_phases_on_a_remeshing_follow_the_transferred_loops(genus1):
    case, frames, p1, refs, w = genus1
    Vr, Fr = remesh(frames[0], case.F, seed=2000)
    p = prepare(Vr, Fr)
    loops = [thickening.transfer_loop(p1.V, lp, p.V, p.F) for lp in refs]
    tube = thickening.transfer_loop(p1.V, case.tube_loop, p.V, p.F)
    along = thickening.transfer_loop(p1.V, case.along_loop, p.V, p.F)
    E_inv = P.integer_inverse(P.exponent_matrix(p, loops))
    a = P.generator_phases(E_inv, 0.2 * w)
    assert P.circular_gap(P.loop_phase(p, tube, a), 0.2) < 1e-12
    assert P.circular_gap(P.loop_phase(p, along, a), 0.0) < 1e-12


def test_non_bases_are_refused_clearly(genus1):
    case, _, p1, refs, _ = genus1
    with pytest.raises(P.PhaseMappingError, match="determinant 2"):
        P.integer_inverse(np.array([[2, 0], [0, 1]]))
    with pytest.raises(P.PhaseMappingError, match="cannot be completed"):
        P.tube_weights(p1, refs, case.tube_loop, case.tube_loop)


@pytest.mark.parametrize("frame", [0, -1])
def test_real_phases_equal_the_real_bundles(genus1, frame):
    case, frames, p1, refs, w = genus1
    p = p1 if frame == 0 else prepare(frames[frame], case.F)
    E_inv = P.integer_inverse(P.exponent_matrix(p, refs))
    chis = P.real_end_chis(p, refs, w)
    k = 8
    for t, chi in zip((0.0, 0.5), chis, strict=True):
        a = P.generator_phases(E_inv, t * w)
        real = solve_bundle(p, chi, k).eigenvalues
        s = holonomy_spectrum(p, a, k, keep_eigenvectors=False)
        assert s.real and s.chi == chi
        assert rel_err(s.eigenvalues[1:], real[1:]) < 1e-10
        # the complex solver at the mapped phases: the same bundle, not only the same label
        c = holonomy_spectrum(p, a, k, force_complex=True, keep_eigenvectors=False)
        assert not c.real
        assert rel_err(c.eigenvalues[1:], real[1:]) < 1e-10
        assert abs(c.eigenvalues[0] - real[0]) < 1e-10 * real[1]
    sweep, ends, gap = H.mesh_spectra(p, refs, w, np.array([0.0, 0.25, 0.5]), k)
    assert gap < 1e-10
    assert sweep.shape == (3, k) and ends.shape == (2, k)
    assert rel_err(sweep[[0, 2]], ends) < 1e-10


def test_kitten_tube_is_a_reference_loop_and_its_ends_are_labelled():
    case = thickening.kitten_case()
    p = prepare(case.V, case.F)
    refs = P.reference_loops(p)
    w = P.tube_weights(p, refs, case.tube_loop, case.along_loop)
    assert sorted(np.abs(w).tolist()) == [0, 1]
    assert P.real_end_chis(p, refs, w)[0] == "00"


def test_run_sweep_and_write_outputs_tiny(genus1, tmp_path):
    case = genus1[0]
    phases = [0.0, 0.25, 0.5]
    res = H.run_sweep(case, phases=phases, n_frames=3, k=5, n_noise=4, n_remesh=2)
    assert res.snr_noise.shape == res.snr_remesh.shape == (3, 3)
    assert res.eigenvalues.shape == (3, 3, 5)
    assert res.real_snr_noise.shape == (2, 3)
    assert np.all(res.snr_noise[:, 0] == 0.0)
    assert np.all(np.isfinite(res.snr_noise)) and np.all(res.snr_noise >= 0)
    assert len(res.selected) == 3 and res.remeshes_used == 2
    assert res.end_agreement < 1e-10
    # the real solver's ends give the sweep's end SNRs
    np.testing.assert_allclose(res.real_snr_noise, res.snr_noise[[0, 2]], rtol=1e-8)
    np.testing.assert_allclose(res.real_snr_remesh, res.snr_remesh[[0, 2]], rtol=1e-8)
    assert res.snr_noise_last.shape == res.snr_noise_max.shape == (3,)
    FS.write_outputs(res, tmp_path, {"test": True})
    for name in ("sweep.csv", "sweep.json", "sweep.png", "sweep.md"):
        assert (tmp_path / name).stat().st_size > 0
    csv = pd.read_csv(tmp_path / "sweep.csv")
    assert list(csv.columns[2:]) == ["phase", "frame", "snr_noise", "snr_remesh"]
    assert len(csv) == (3 + 2) * 3
    doc = json.loads((tmp_path / "sweep.json").read_text())
    g = doc["cases"]["genus1"]
    assert g["phases"] == phases and len(g["selected"]) == 3
    assert set(g["timing"]["seconds"]) >= {"complex_solves", "real_end_solves"}
    v = g["verdict"]["spread"]["noise"]
    assert v["intermediate_beats_both_ends"] in (True, False)
    assert v["fixed_settings_total"] == len(res.k_grid) * 2
    assert sweep_result.fixed_setting_curve(res).shape == (3,)


def test_run_sweep_rejects_bad_arguments(genus1):
    case = genus1[0]
    with pytest.raises(ValueError, match=r"\[0, 1/2\]"):
        H.run_sweep(case, phases=[0.0, 0.7])
    with pytest.raises(ValueError, match="4 noise draws"):
        H.run_sweep(case, n_noise=3)


def test_cli_lists_the_sweep_and_refuses_bad_options(tmp_path, capsys):
    assert cli_main(["experiment", "--help"]) == 0
    assert "holonomy-sweep" in capsys.readouterr().out
    argv = ["experiment", "holonomy-sweep", "--out", str(tmp_path), "--frames", "1"]
    assert cli_main(argv) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
