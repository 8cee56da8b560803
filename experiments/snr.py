"""The sensitivity measurement: descriptors, their distances, and the SNR of a deformation.

For a descriptor (the first k area-normalized eigenvalues λ·A of one bundle, or the pooled
multi-bundle descriptor) and frame t: ``d_t`` = distance (Euclidean or log) between the
descriptors of frame t and frame 1; the spread ``s`` = standard deviation of the same distance
between independent perturbed copies of frame 1 (normal noise draws, same connectivity; and
remeshings) and frame 1; SNR_t = d_t / s (0 at frame 1). The detection frame is the first frame
with SNR > 3. So that the choice of (k, distance) does not inflate the SNR it reports, it is
chosen per descriptor by cross-validation: the draws are split in two folds, the pair with the
largest mean SNR on fold A is selected and the SNR reported is computed with the spread of
fold B (never seen by the selection).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

K_GRID = (5, 10, 20, 30)
METRICS = ("euclidean", "log")
DETECT = 3.0


def pooled(spec: dict[str, np.ndarray], k: int) -> np.ndarray:
    """Basis-invariant multi-bundle descriptor: trivial block, then all nontrivial sorted."""
    chis = sorted(spec)
    triv = [c for c in chis if set(c) == {"0"}][0]
    rest = np.sort(np.concatenate([spec[c][:k] for c in chis if c != triv]))
    return np.concatenate([spec[triv][:k], rest])


def descriptor_vectors(spec: dict[str, np.ndarray], k: int) -> dict[str, np.ndarray]:
    """Every descriptor of one labelled spectrum: each bundle's first ``k``, and ``"pooled"``."""
    d = {c: v[:k] for c, v in spec.items()}
    d["pooled"] = pooled(spec, k)
    return d


def distance(a: np.ndarray, b: np.ndarray, metric: str) -> float:
    """Euclidean distance of two descriptors, or of their logarithms (``metric="log"``)."""
    if metric == "log":
        return float(np.linalg.norm(np.log(a) - np.log(b)))
    return float(np.linalg.norm(a - b))


def first_above(snr: np.ndarray, level: float = DETECT) -> int | None:
    """The detection frame: first frame (1-based) whose SNR exceeds ``level``; None if none."""
    hit = np.flatnonzero(np.nan_to_num(snr, nan=0.0) > level)
    return int(hit[0]) + 1 if len(hit) else None


def snr_curve(frames: np.ndarray, draws: np.ndarray, kk: int, metric: str) -> np.ndarray:
    """SNR per frame: distance to frame 1 over the std (ddof 1) of the draws' distances to it.

    Parameters
    ----------
    frames : (T, k) array
    draws : (n, k) array
        Perturbed copies of frame 1 (n ≥ 2; otherwise NaN).
    kk : int
        Leading eigenvalues used.
    metric : {"euclidean", "log"}
    """
    if len(draws) < 2:
        return np.full(len(frames), np.nan)
    ref = frames[0, :kk]
    d = np.array([distance(f[:kk], ref, metric) for f in frames])
    spread = float(np.std([distance(x[:kk], ref, metric) for x in draws], ddof=1))
    return d / spread if spread > 0 else np.full(len(d), np.inf)


def select_and_score(
    frames: np.ndarray,
    noise: np.ndarray,
    remeshes: np.ndarray,
    kgrid: Sequence[int],
) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(k, metric) chosen on noise fold A; SNR curves with fold B's and the remeshes' spreads.

    Returns
    -------
    selected : dict
        ``{"k", "metric"}``.
    snr_noise, snr_remesh : (T,) arrays
        With the selection.
    grid_noise, grid_remesh : (len(kgrid), len(METRICS)) arrays
        Last-frame SNR of every (k, metric) (fold B; remeshes), to see what the selection
        chose from.
    """
    half = len(noise) // 2
    fold_a, fold_b = noise[:half], noise[half:]
    pairs = [(kk, m) for kk in kgrid for m in METRICS]
    best = max(pairs, key=lambda km: float(np.mean(snr_curve(frames, fold_a, *km))))
    grid_n = np.array([[snr_curve(frames, fold_b, kk, m)[-1] for m in METRICS] for kk in kgrid])
    grid_r = np.array([[snr_curve(frames, remeshes, kk, m)[-1] for m in METRICS] for kk in kgrid])
    return (
        {"k": int(best[0]), "metric": best[1]},
        snr_curve(frames, fold_b, *best),
        snr_curve(frames, remeshes, *best),
        grid_n,
        grid_r,
    )
