"""Deformation sensitivity of the bundle spectra (the paper §4.1.3, Fig. 6).

One handle of a shape thickens over a sequence of frames (:mod:`experiments.thickening`); for
every frame, the first ``k`` eigenvalues of every bundle are computed (P1), with bundle labels
fixed by holonomy (:mod:`experiments.labelled_spectra`), and every bundle's descriptor gets an
SNR curve against the spread over perturbed copies of frame 1 (:mod:`experiments.snr`). Each
bundle's holonomies along the tube loop and the along loop of the thickened handle are recorded
(``hol_tube``, ``hol_along``), so the verdict can say whether the most responsive bundle is one
whose sections flip sign around the tube. Figures: :mod:`experiments.figures_deformation`.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.deformation_result import DeformationResult, summary_rows, verdict
from experiments.figures_deformation import plot_curves, plot_snr, render_frames
from experiments.labelled_spectra import case_spectra, holonomies
from experiments.outputs import markdown_table, write_json
from experiments.snr import DETECT, K_GRID, METRICS, descriptor_vectors, distance, first_above
from experiments.thickening import KITTEN, Case, genus_case, kitten_case


def run_case(
    case: Case,
    n_frames: int = 30,
    k: int = 30,
    n_noise: int = 20,
    n_remesh: int = 10,
    noise_sigma: float = 0.1,
    seed: int = 0,
    progress=None,
) -> DeformationResult:
    """Run the deformation experiment on one case.

    Parameters
    ----------
    case : Case
    n_frames : int
    k : int
        Eigenvalues per bundle (descriptor values; the trivial bundle computes k + 1).
    n_noise : int
        Noise draws of frame 1 (split into two folds for the cross-validation of (k, metric)).
    n_remesh : int
        Independent remeshings of frame 1 (0 to skip).
    noise_sigma : float
        Normal noise, relative to the mean edge length.
    seed : int
    progress : callable, optional
        ``progress(message)``.

    Returns
    -------
    DeformationResult
    """
    t0 = time.perf_counter()
    data = case_spectra(case, n_frames, k, n_noise, n_remesh, noise_sigma, seed, progress)
    p1, s1, chis = data.p1, data.s1, data.chis
    hol_tube = {b.chi: holonomies(p1, b.transition, [case.tube_loop])[0] for b in s1.bundles}
    hol_along = {b.chi: holonomies(p1, b.transition, [case.along_loop])[0] for b in s1.bundles}
    specs, noise, remeshes, total = data.frames, data.noise, data.remeshes, data.remeshes_total

    names = list(chis) + ["pooled"]
    kgrid = [kk for kk in K_GRID if kk <= k] or [k]
    half = n_noise // 2
    fold_a, fold_b = noise[:half], noise[half:]
    snr_noise, snr_remesh, selected, det_n, det_r = {}, {}, {}, {}, {}

    def snr_of(name, kk, metric, draws):
        ref = descriptor_vectors(specs[0], kk)[name]
        d = np.array([distance(descriptor_vectors(sp_, kk)[name], ref, metric) for sp_ in specs])
        spread = np.std(
            [distance(descriptor_vectors(dr, kk)[name], ref, metric) for dr in draws], ddof=1
        )
        return d / spread if spread > 0 else np.full(len(d), np.inf)

    for name in names:
        best = max(
            ((kk, m) for kk in kgrid for m in METRICS),
            key=lambda km: float(np.mean(snr_of(name, km[0], km[1], fold_a))),
        )
        selected[name] = {"k": best[0], "metric": best[1]}
        snr_noise[name] = snr_of(name, best[0], best[1], fold_b)
        snr_remesh[name] = (
            snr_of(name, best[0], best[1], remeshes)
            if len(remeshes) >= 2
            else np.full(n_frames, np.nan)
        )
        det_n[name] = first_above(snr_noise[name])
        det_r[name] = first_above(snr_remesh[name])
    eig = {c: np.array([sp_[c] for sp_ in specs]) for c in chis}
    return DeformationResult(
        case.name,
        case.description,
        chis,
        hol_tube,
        hol_along,
        n_frames,
        eig,
        snr_noise,
        snr_remesh,
        selected,
        det_n,
        det_r,
        len(remeshes),
        total,
        time.perf_counter() - t0,
    )


def write_outputs(
    res: DeformationResult, out: Path, params: dict, case: Case | None = None
) -> dict:
    """Write the CSV/JSON numbers and the figures of one case; return the summary document."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for c in res.chis:
        E = res.eigenvalues[c]
        for t in range(E.shape[0]):
            for i in range(E.shape[1]):
                rows.append((c, t + 1, i, float(E[t, i])))
    pd.DataFrame(rows, columns=["chi", "frame", "i", "eigenvalue_times_area"]).to_csv(
        out / f"{res.case}_eigenvalues.csv", index=False
    )
    snr = pd.DataFrame({"frame": np.arange(1, res.frames + 1)})
    for name in list(res.chis) + ["pooled"]:
        snr[f"{name}_noise"] = res.snr_noise[name]
        snr[f"{name}_remesh"] = res.snr_remesh[name]
    snr.to_csv(out / f"{res.case}_snr.csv", index=False)
    summary = pd.DataFrame(summary_rows(res))
    summary.to_csv(out / f"{res.case}_summary.csv", index=False)
    (out / f"{res.case}_summary.md").write_text(markdown_table(summary), encoding="utf-8")
    doc = {
        "case": res.case,
        "description": res.description,
        "frames": res.frames,
        "chis": list(res.chis),
        "hol_tube": res.hol_tube,
        "hol_along": res.hol_along,
        "selected": res.selected,
        "detect_noise": res.detect_noise,
        "detect_remesh": res.detect_remesh,
        "snr_noise": res.snr_noise,
        "snr_remesh": res.snr_remesh,
        "remeshes_used": res.remeshes_used,
        "remeshes_total": res.remeshes_total,
        "seconds": res.seconds,
        "verdict": verdict(res),
        "summary": summary_rows(res),
        "files": {
            "curves": f"{res.case}_curves.png",
            "snr": f"{res.case}_snr.png",
            "eigenvalues": f"{res.case}_eigenvalues.csv",
            "snr_csv": f"{res.case}_snr.csv",
            "summary": f"{res.case}_summary.csv",
        },
    }
    if case is not None:
        doc["files"]["frames"] = f"{res.case}_frames.png"
        doc["frames_rendered"] = render_frames(case, res.frames, out / f"{res.case}_frames.png")
    write_json(out / f"{res.case}.json", doc, params)
    plot_curves(res, out / f"{res.case}_curves.png")
    plot_snr(res, out / f"{res.case}_snr.png")
    return doc


def main(
    out: str | os.PathLike, frames: int = 30, quick: bool = False, kitten: bool | None = None
) -> dict:
    """Run the deformation experiment (genus 1, genus 2, and the kitten when present).

    Parameters
    ----------
    out : path-like
        Output folder.
    frames : int
        Frames per sequence.
    quick : bool
        Smaller meshes, fewer eigenvalues and draws (for the demo and the tests).
    kitten : bool, optional
        Run the kitten case (default: when the file exists and not ``quick``).

    Returns
    -------
    dict
        ``{case: summary document}``.
    """
    out = Path(out)

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    if quick:
        cfg = dict(k=20, n_noise=20, n_remesh=10)
        cases = [genus_case(1, 16), genus_case(2, 12)]
    else:
        cfg = dict(k=30, n_noise=20, n_remesh=10)
        cases = [genus_case(1, 24), genus_case(2, 18)]
    if kitten is None:
        kitten = KITTEN.exists() and not quick
    if kitten:
        cases.append(kitten_case())
    docs = {}
    for case in cases:
        params = {
            "case": case.name,
            "description": case.description,
            "frames": frames,
            "quick": quick,
            "noise_sigma": 0.1,
            "order": 1,
            "normalization": "area",
            "k_grid": list(K_GRID),
            "metrics": list(METRICS),
            "detect": DETECT,
            "vertices": int(len(case.V)),
            "faces": int(len(case.F)),
            **cfg,
        }
        progress(f"deformation {case.name}: {len(case.V)} vertices, {frames} frames")
        res = run_case(case, n_frames=frames, progress=progress, **cfg)
        docs[case.name] = write_outputs(res, out, params, case=case)
        v = docs[case.name]["verdict"]
        progress(
            f"deformation {case.name}: most responsive bundle {v['most_responsive']} "
            f"(mean SNR {v['most_responsive_mean_snr']:.1f}, flips around the tube: "
            f"{v['most_responsive_flips_tube']}), {res.seconds:.0f} s"
        )
    return docs
