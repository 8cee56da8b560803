"""What one deformation case measured, and what it shows.

:class:`DeformationResult` holds the spectral curves and SNR curves of every bundle of one case;
:func:`summary_rows` gives one table row per descriptor and :func:`verdict` says which bundle
responds most and whether its sections flip sign around the thickened tube.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DeformationResult:
    """Everything measured on one case."""

    case: str
    description: str
    chis: tuple[str, ...]
    hol_tube: dict
    hol_along: dict
    frames: int
    eigenvalues: dict  # chi -> (frames, k) area-normalized
    snr_noise: dict  # descriptor -> (frames,) SNR against the noise spread (fold B)
    snr_remesh: dict  # descriptor -> (frames,) SNR against the remesh spread
    selected: dict  # descriptor -> {"k", "metric"} chosen on fold A
    detect_noise: dict  # descriptor -> first frame with SNR > 3 (None: never)
    detect_remesh: dict
    remeshes_used: int
    remeshes_total: int
    seconds: float


def summary_rows(res: DeformationResult) -> list[dict]:
    """One row per descriptor: selection, final SNRs, detection frames, holonomies."""
    rows = []
    for name in list(res.chis) + ["pooled"]:
        if name in res.eigenvalues:
            E = res.eigenvalues[name]
            rel = E[-1] / E[0] - 1.0
            first, mean10 = float(rel[0]), float(np.mean(np.abs(rel[:10])))
        else:
            first = mean10 = None
        rows.append(
            {
                "case": res.case,
                "descriptor": name,
                "hol_tube": res.hol_tube.get(name, 0),
                "hol_along": res.hol_along.get(name, 0),
                "rel_change_first": first,
                "mean_abs_rel_change_10": mean10,
                "k": res.selected[name]["k"],
                "metric": res.selected[name]["metric"],
                "snr_noise_last": float(res.snr_noise[name][-1]),
                "snr_noise_mean": float(np.mean(res.snr_noise[name])),
                "detect_noise": res.detect_noise[name],
                "snr_remesh_last": float(res.snr_remesh[name][-1]),
                "detect_remesh": res.detect_remesh[name],
            }
        )
    return rows


def verdict(res: DeformationResult) -> dict:
    """Which bundle responds most, and whether it flips around the thickened handle's tube."""
    bundles = [c for c in res.chis]
    score = {c: float(np.mean(res.snr_noise[c])) for c in bundles}
    best = max(score, key=score.get)
    flip = [c for c in bundles if res.hol_tube[c] < 0]
    noflip = [c for c in bundles if res.hol_tube[c] > 0]
    trivial = [c for c in bundles if set(c) == {"0"}][0]
    first = {
        c: abs(float(res.eigenvalues[c][-1, 0] / res.eigenvalues[c][0, 0] - 1)) for c in bundles
    }
    return {
        "largest_first_eigenvalue_change": max(first, key=first.get),
        "largest_first_eigenvalue_change_value": max(first.values()),
        "mean_first_change_tube_flip": float(np.mean([first[c] for c in flip])),
        "mean_first_change_no_tube_flip": float(np.mean([first[c] for c in noflip])),
        "most_responsive": best,
        "most_responsive_mean_snr": score[best],
        "most_responsive_flips_tube": bool(res.hol_tube[best] < 0),
        "most_responsive_flips_along": bool(res.hol_along[best] < 0),
        "mean_snr_tube_flip": float(np.mean([score[c] for c in flip])),
        "mean_snr_no_tube_flip": float(np.mean([score[c] for c in noflip])),
        "trivial_mean_snr": score[trivial],
        "pooled_mean_snr": float(np.mean(res.snr_noise["pooled"])),
        "ranking": sorted(score, key=score.get, reverse=True),
    }
