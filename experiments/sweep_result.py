"""The result of the holonomy sweep on one case, and what it shows.

:class:`SweepResult` holds the SNR curves of every swept phase t and of the two real end bundles
(t = 0 and ½); :func:`verdict` says whether an intermediate phase beats both ends at the last
frame, with the selected (k, metric), at every fixed (k, metric), and against the rough
standard error of a spread.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from experiments.holonomy_phases import PHASE_TOL
from experiments.snr import METRICS


@dataclass(frozen=True)
class SweepResult:
    """Everything measured on one case (P phases, T frames, descriptors of length k).

    ``*_last`` properties give the SNR at the last frame (the largest thickening), ``*_max``
    the largest over frames; the two real end bundles are rows 0 (t = 0) and 1 (t = ½) of the
    ``real_*`` arrays.
    """

    case: str
    description: str
    phases: np.ndarray  # (P,)
    frames: int
    k: int
    k_grid: tuple[int, ...]
    weights: np.ndarray  # (beta,) int: reference loop j has phase t·w_j
    real_chis: tuple[str, str]  # frame 1's χ of the t = 0 and t = ½ real bundles
    eigenvalues: np.ndarray = field(repr=False)  # (P, T, k) λ·A of the frames
    snr_noise: np.ndarray = field(repr=False)  # (P, T) fold B
    snr_remesh: np.ndarray = field(repr=False)  # (P, T)
    selected: tuple[dict, ...] = field(repr=False)  # per phase {"k", "metric"}
    grid_noise: np.ndarray = field(repr=False)  # (P, len(k_grid), len(METRICS)) last frame
    grid_remesh: np.ndarray = field(repr=False)
    real_eigenvalues: np.ndarray = field(repr=False)  # (2, T, k)
    real_snr_noise: np.ndarray = field(repr=False)  # (2, T)
    real_snr_remesh: np.ndarray = field(repr=False)  # (2, T)
    real_selected: tuple[dict, dict] = field(repr=False)
    end_agreement: float  # max relative gap, sweep ends vs real solver, over all meshes
    noise_draws: int
    remeshes_used: int
    remeshes_total: int
    seconds: float
    timing: dict = field(repr=False)

    @property
    def snr_noise_last(self) -> np.ndarray:
        return self.snr_noise[:, -1]

    @property
    def snr_remesh_last(self) -> np.ndarray:
        return self.snr_remesh[:, -1]

    @property
    def snr_noise_max(self) -> np.ndarray:
        return np.nanmax(self.snr_noise, axis=1)

    @property
    def snr_remesh_max(self) -> np.ndarray:
        return (
            np.nanmax(self.snr_remesh, axis=1)
            if self.remeshes_used >= 2
            else self.snr_remesh[:, -1]
        )


def fixed_setting_curve(res: SweepResult, kind: str = "noise", metric: str = "log") -> np.ndarray:
    """Last-frame SNR per phase at the largest k of the grid and one metric (no selection)."""
    grid = res.grid_noise if kind == "noise" else res.grid_remesh
    return grid[:, -1, METRICS.index(metric)]


def spread_rel_se(n: int) -> float:
    """Rough relative standard error of a standard deviation from ``n`` normal draws."""
    return 1.0 / np.sqrt(2.0 * (n - 1)) if n >= 2 else float("nan")


def verdict(res: SweepResult) -> dict:
    """Whether an intermediate phase (0 < t < ½) beats both real ends, at the last frame.

    Three views per spread (noise fold B, remeshings): with the per-phase selected (k, metric)
    (the protocol of the deformation experiment); at every fixed (k, metric) of the grid (so
    a jump of the selection between phases does not count as sensitivity); and the margin
    against the rough relative standard error ``1/√(2(n − 1))`` of a spread from n draws.
    """
    inner = np.flatnonzero((res.phases > PHASE_TOL) & (res.phases < 0.5 - PHASE_TOL))
    i0 = np.flatnonzero(res.phases < PHASE_TOL)
    ih = np.flatnonzero(res.phases > 0.5 - PHASE_TOL)
    n_draws = {
        "noise": res.noise_draws - res.noise_draws // 2,
        "remesh": res.remeshes_used,
    }
    out: dict = {"spread": {}}
    for kind, snr, real, grid in (
        ("noise", res.snr_noise_last, res.real_snr_noise[:, -1], res.grid_noise),
        ("remesh", res.snr_remesh_last, res.real_snr_remesh[:, -1], res.grid_remesh),
    ):
        ends = float(np.nanmax(real)) if np.any(np.isfinite(real)) else float("nan")
        se = spread_rel_se(n_draws[kind])
        if inner.size and np.any(np.isfinite(snr[inner])):
            best = int(inner[np.nanargmax(snr[inner])])
            doc = {
                "best_intermediate_phase": float(res.phases[best]),
                "best_intermediate_snr": float(snr[best]),
                "best_end_snr": ends,
                "snr_t0": float(real[0]),
                "snr_t_half": float(real[1]),
                "intermediate_beats_both_ends": bool(snr[best] > ends),
                "ratio_to_best_end": float(snr[best] / ends) if ends > 0 else float("nan"),
                "spread_rel_se": se,
                "margin_exceeds_spread_se": bool(snr[best] > ends * (1.0 + se)),
            }
        else:
            doc = {"intermediate_beats_both_ends": None, "best_end_snr": ends}
        if inner.size and i0.size and ih.size:
            fixed = {}
            for a, kk in enumerate(res.k_grid):
                for b, m in enumerate(METRICS):
                    col = grid[:, a, b]
                    j = int(inner[np.nanargmax(col[inner])])
                    e = max(col[i0[0]], col[ih[0]])
                    fixed[f"k={kk} {m}"] = {
                        "best_intermediate_phase": float(res.phases[j]),
                        "ratio_to_best_end": float(col[j] / e) if e > 0 else float("nan"),
                        "beats_both_ends": bool(col[j] > e),
                    }
            doc["fixed_settings"] = fixed
            doc["fixed_settings_beating"] = sum(v["beats_both_ends"] for v in fixed.values())
            doc["fixed_settings_total"] = len(fixed)
        out["spread"][kind] = doc
    out["best_phase_noise"] = float(res.phases[int(np.nanargmax(res.snr_noise_last))])
    return out
