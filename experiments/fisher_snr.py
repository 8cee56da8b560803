"""A sensitivity-optimal linear combination of all bundles' eigenvalues.

The deformation experiment (:mod:`experiments.deformation`) measures, per bundle, the SNR of a
handle's thickening against perturbed copies of frame 1. Here every bundle's area-normalized
eigenvalues are concatenated into one feature vector ``f`` (labels fixed by holonomy as in
:func:`experiments.labelled_spectra.labelled_spectra`; the trivial bundle without λ₀ = 0),
optionally log-transformed, and projected on the Fisher direction ``w = Σ⁻¹ d``:
``d = f(last frame) − f(frame 1)`` and ``Σ`` the Ledoit–Wolf shrunk covariance of
``f(draw) − f(frame 1)`` over the perturbed copies of frame 1 (normal-noise draws and
remeshings pooled). The held-out SNR of frame t is ``|wᵀ(f_t − f_1)| / std_draws wᵀ(f_draw − f_1)``.

Folds
-----
The draws are split in two folds, each holding half of the noise draws and half of the
remeshings. Everything learned (``w``, the shrinkage, ``k`` and the transform for Fisher; ``k``,
the metric and which bundle for the baselines) is fitted on one fold and the SNR is computed with
the spread of the other; then the folds are swapped. Both directions are reported, and their mean.
``k`` and the transform of the Fisher direction are chosen by an inner two-fold split of the fit
fold (largest mean SNR over frames), then ``w`` is refitted on the whole fit fold.

Baselines (same held-out draws): trivial Shape-DNA, the pooled descriptor and the best single
bundle, with the deformation experiment's distance SNR (``d_t / std`` of the distance to frame 1)
and (k, metric) chosen on the fit fold; and the Fisher construction on the trivial bundle's
eigenvalues only, which separates the gain from the bundles from the gain from the weighting.
The projection SNR and the distance SNR are different statistics (a signed projection against
its spread vs a non-negative distance against the spread of distances), so the trivial
bundle's unweighted projection ``w = d`` (``projection_trivial``) is reported too: it separates
the change of statistic from the gain of the whitening.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.covariance import LedoitWolf

from experiments.figures_fisher import markdown, plot
from experiments.fisher_result import GOAL, METHODS, FisherResult, table_rows
from experiments.labelled_spectra import case_spectra
from experiments.outputs import write_json
from experiments.snr import K_GRID, METRICS, descriptor_vectors, distance
from experiments.thickening import KITTEN, Case, genus_case, kitten_case

TRANSFORMS = ("linear", "log")


# ---------------------------------------------------------------------------------------------
# Data
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CaseData:
    """Labelled spectra of the frames and of the perturbed copies of frame 1."""

    name: str
    chis: tuple[str, ...]
    trivial: str
    frames: list = field(repr=False)  # per frame: {chi: (k,) area-normalized eigenvalues}
    draws: list = field(repr=False)  # per draw: {chi: (k,)}
    kinds: tuple[str, ...] = ()  # "noise" or "remesh", per draw
    remeshes_total: int = 0


def collect(
    case: Case,
    n_frames: int = 30,
    k: int = 30,
    n_noise: int = 30,
    n_remesh: int = 15,
    noise_sigma: float = 0.1,
    seed: int = 0,
    progress=None,
) -> CaseData:
    """Spectra of the thickening frames and of noise draws and remeshings of frame 1.

    The spectra of :func:`experiments.labelled_spectra.case_spectra` (the deformation experiment's
    seeds and labelling by holonomy), with the noise draws and matched remeshings pooled.

    Parameters
    ----------
    case : Case
    n_frames : int
    k : int
        Eigenvalues per bundle.
    n_noise, n_remesh : int
        Noise draws and remeshings of frame 1.
    noise_sigma : float
        Normal noise relative to the mean edge length.
    seed : int
    progress : callable, optional

    Returns
    -------
    CaseData
    """
    data = case_spectra(case, n_frames, k, n_noise, n_remesh, noise_sigma, seed, progress)
    trivial = next(b.chi for b in data.s1.bundles if b.trivial)
    noise = [lab for lab in data.noise if lab]
    draws = noise + data.remeshes
    kinds = ["noise"] * len(noise) + ["remesh"] * len(data.remeshes)
    return CaseData(case.name, data.chis, trivial, data.frames, draws, tuple(kinds), n_remesh)


def features(spec: dict, chis, k: int, transform: str) -> np.ndarray:
    """Concatenated first ``k`` eigenvalues of the bundles ``chis`` (``log`` or ``linear``)."""
    f = np.concatenate([np.asarray(spec[c][:k], dtype=float) for c in chis])
    return np.log(f) if transform == "log" else f


def split_folds(kinds, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Two disjoint folds of draw indices, each with half of every kind of draw.

    Stratified so that both folds see remeshings: their spread is several times the noise one,
    and a fold without them would fit a nuisance it is not scored on.
    """
    rng = np.random.default_rng(seed)
    kinds = np.asarray(kinds)
    a, b = [], []
    for kind in sorted(set(kinds)):
        idx = rng.permutation(np.flatnonzero(kinds == kind))
        a.extend(idx[: len(idx) // 2])
        b.extend(idx[len(idx) // 2 :])
    return np.sort(np.asarray(a, dtype=int)), np.sort(np.asarray(b, dtype=int))


# ---------------------------------------------------------------------------------------------
# Fisher direction
# ---------------------------------------------------------------------------------------------


def fisher_direction(signal: np.ndarray, nuisance: np.ndarray) -> tuple[np.ndarray, float]:
    """``w = Σ⁻¹ d`` with Σ the Ledoit–Wolf covariance of the nuisance rows.

    Parameters
    ----------
    signal : (p,) array
        Signal direction d.
    nuisance : (n, p) array
        Perturbed copies minus the reference (fewer rows than columns is fine: shrinkage).

    Returns
    -------
    w : (p,) array
    shrinkage : float
    """
    # features differ by orders of magnitude (λ_1·A vs λ_30·A): standardize so that the
    # shrinkage target (a multiple of the identity) is not dominated by the largest ones
    scale = nuisance.std(axis=0, ddof=1)
    scale = np.where(scale > 0, scale, 1.0)
    lw = LedoitWolf().fit(nuisance / scale)
    w = np.linalg.solve(lw.covariance_, signal / scale) / scale
    return w, float(lw.shrinkage_)


def projection_snr(w: np.ndarray, traj: np.ndarray, nuisance: np.ndarray) -> np.ndarray:
    """``|wᵀ traj_t| / std(wᵀ nuisance)`` per frame (``traj`` and ``nuisance`` minus frame 1)."""
    spread = float(np.std(nuisance @ w, ddof=1))
    proj = np.abs(traj @ w)
    return proj / spread if spread > 0 else np.full(len(proj), np.inf)


def _deltas(data: CaseData, chis, k: int, transform: str) -> tuple[np.ndarray, np.ndarray]:
    ref = features(data.frames[0], chis, k, transform)
    traj = np.array([features(s, chis, k, transform) - ref for s in data.frames])
    nuis = np.array([features(s, chis, k, transform) - ref for s in data.draws])
    return traj, nuis


def fit_fisher(
    data: CaseData,
    chis,
    fit: np.ndarray,
    kgrid=K_GRID,
    transforms=TRANSFORMS,
    whiten: bool = True,
) -> dict:
    """Choose (k, transform) by an inner split of the fit draws, then fit ``w`` on all of them.

    Only the draws ``fit`` are read (the held-out fold never enters). ``whiten=False`` gives
    the matched filter ``w = d`` (Σ = identity): the projection SNR without the learned
    weighting, so that the change of SNR definition (projection instead of distance) is
    separated from the gain of the weighting.
    """

    def direction(signal, nuisance):
        return fisher_direction(signal, nuisance) if whiten else (signal, 0.0)

    inner_a, inner_b = fit[0::2], fit[1::2]
    best, best_score = None, -np.inf
    for kk in kgrid:
        for tr in transforms:
            traj, nuis = _deltas(data, chis, kk, tr)
            score = 0.0
            for f_, s_ in ((inner_a, inner_b), (inner_b, inner_a)):
                w, _ = direction(traj[-1], nuis[f_])
                score += float(np.mean(projection_snr(w, traj, nuis[s_])))
            if score > best_score:
                best, best_score = (kk, tr), score
    traj, nuis = _deltas(data, chis, *best)
    w, shrink = direction(traj[-1], nuis[fit])
    return {"k": best[0], "transform": best[1], "w": w, "shrinkage": shrink}


# ---------------------------------------------------------------------------------------------
# Baselines: the deformation experiment's distance SNR
# ---------------------------------------------------------------------------------------------


def distance_snr(data: CaseData, name: str, k: int, metric: str, idx: np.ndarray) -> np.ndarray:
    """``d_t / std`` of the distance to frame 1 over the draws ``idx`` (as in ``run_case``)."""
    ref = descriptor_vectors(data.frames[0], k)[name]
    d = np.array([distance(descriptor_vectors(s, k)[name], ref, metric) for s in data.frames])
    spread = np.std(
        [distance(descriptor_vectors(data.draws[i], k)[name], ref, metric) for i in idx], ddof=1
    )
    return d / spread if spread > 0 else np.full(len(d), np.inf)


def _select(data: CaseData, name: str, fit: np.ndarray, kgrid) -> tuple[int, str]:
    return max(
        ((kk, m) for kk in kgrid for m in METRICS),
        key=lambda km: float(np.mean(distance_snr(data, name, km[0], km[1], fit))),
    )


# ---------------------------------------------------------------------------------------------
# The experiment
# ---------------------------------------------------------------------------------------------


def evaluate(data: CaseData, k: int, seed: int = 0) -> tuple[dict, dict]:
    """Held-out SNR of every method, fitted on one fold and scored on the other, both ways."""
    kgrid = [kk for kk in K_GRID if kk <= k] or [k]
    fold_a, fold_b = split_folds(data.kinds, seed)
    bundles = [c for c in data.chis if c != data.trivial]
    all_chis = (data.trivial, *bundles)
    snr, selected = {}, {}
    for label, fit, held in (("A->B", fold_a, fold_b), ("B->A", fold_b, fold_a)):
        assert not set(fit) & set(held)
        s, sel = {}, {}
        for method, chis, whiten in (
            ("fisher_all", all_chis, True),
            ("fisher_trivial", (data.trivial,), True),
            ("projection_trivial", (data.trivial,), False),
        ):
            fw = fit_fisher(data, chis, fit, kgrid, whiten=whiten)
            traj, nuis = _deltas(data, chis, fw["k"], fw["transform"])
            s[method] = projection_snr(fw["w"], traj, nuis[held])
            sel[method] = {kk: fw[kk] for kk in ("k", "transform", "shrinkage")}
        for method, name in (("trivial", data.trivial), ("pooled", "pooled")):
            kk, m = _select(data, name, fit, kgrid)
            s[method] = distance_snr(data, name, kk, m, held)
            sel[method] = {"k": kk, "metric": m}
        # which bundle is "best" is itself learned on the fit fold
        choice = {c: _select(data, c, fit, kgrid) for c in data.chis}
        best = max(data.chis, key=lambda c: float(np.mean(distance_snr(data, c, *choice[c], fit))))
        s["best_bundle"] = distance_snr(data, best, *choice[best], held)
        sel["best_bundle"] = {"chi": best, "k": choice[best][0], "metric": choice[best][1]}
        snr[label], selected[label] = s, sel
    return snr, selected


def run_case(
    case: Case,
    n_frames: int = 30,
    k: int = 30,
    n_noise: int = 30,
    n_remesh: int = 15,
    seed: int = 0,
    progress=None,
) -> FisherResult:
    """Collect the spectra of one case and evaluate every method on held-out draws."""
    t0 = time.perf_counter()
    data = collect(case, n_frames, k, n_noise, n_remesh, seed=seed, progress=progress)
    snr, selected = evaluate(data, k, seed)
    return FisherResult(
        case.name,
        n_frames,
        data.kinds.count("noise"),
        data.kinds.count("remesh"),
        data.remeshes_total,
        snr,
        selected,
        time.perf_counter() - t0,
    )


# ---------------------------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------------------------


def write_outputs(results: list[FisherResult], out: Path, params: dict) -> dict:
    """Write ``fisher.json``, ``fisher.csv``, ``fisher.md`` and ``fisher.png``."""
    out.mkdir(parents=True, exist_ok=True)
    rows = table_rows(results)
    pd.DataFrame(rows).to_csv(out / "fisher.csv", index=False)
    (out / "fisher.md").write_text(markdown(rows), encoding="utf-8")
    plot(results, out / "fisher.png")
    doc = {
        "table": rows,
        "cases": {
            r.case: {
                "frames": r.frames,
                "n_noise": r.n_noise,
                "n_remesh": r.n_remesh,
                "remeshes_total": r.remeshes_total,
                "seconds": r.seconds,
                "selected": r.selected,
                "snr": r.snr,
            }
            for r in results
        },
        "files": ["fisher.json", "fisher.csv", "fisher.md", "fisher.png"],
    }
    write_json(out / "fisher.json", doc, params)
    return doc


def main(
    out: str | os.PathLike, quick: bool = False, kitten: bool = True, frames: int | None = None
) -> dict:
    """Run the Fisher combination on genus 1, genus 2 and (optionally) the kitten tail.

    Parameters
    ----------
    out : path-like
    quick : bool
        Small meshes, few frames, eigenvalues and draws (about a minute).
    kitten : bool
        Include the kitten tail (when the mesh file exists).
    frames : int, optional
        Frames per sequence (default 30; quick: 6).

    Returns
    -------
    dict
        The document written to ``fisher.json``.
    """
    out = Path(out)

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    if quick:
        cfg = dict(n_frames=frames or 6, k=10, n_noise=12, n_remesh=6)
        cases = [lambda: genus_case(1, 12), lambda: genus_case(2, 10)]
    else:
        cfg = dict(n_frames=frames or 30, k=30, n_noise=30, n_remesh=15)
        cases = [lambda: genus_case(1, 24), lambda: genus_case(2, 18)]
    if kitten and KITTEN.exists():
        cases.append(kitten_case)
    results = []
    for make in cases:
        case = make()
        progress(f"fisher {case.name}: {len(case.V)} vertices")
        r = run_case(case, progress=progress, **cfg)
        progress(
            f"fisher {case.name}: {r.seconds:.0f} s; last-frame SNR "
            + ", ".join(f"{m} {r.mean_snr(m)[-1]:.1f}" for m in METHODS)
        )
        results.append(r)
    params = {
        "quick": quick,
        "noise_sigma": 0.1,
        "k_grid": list(K_GRID),
        "metrics": list(METRICS),
        "transforms": list(TRANSFORMS),
        "goal": GOAL,
        "fold_split_seed": 0,
        "folds": "stratified two-fold, both directions",
        **cfg,
    }
    return write_outputs(results, out, params)
