"""The result of the Fisher combination on one case, and the table of what it shows.

:class:`FisherResult` holds the held-out SNR curves of every method in both fold directions;
:func:`table_rows` gives one row per case with the last-frame SNRs, their ratios to trivial
Shape-DNA and whether the goal ratio :data:`GOAL` is reached.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

METHODS = (
    "fisher_all",
    "fisher_trivial",
    "projection_trivial",
    "trivial",
    "pooled",
    "best_bundle",
)
GOAL = 1.5


@dataclass(frozen=True)
class FisherResult:
    """Held-out SNR curves of one case in both fold directions."""

    case: str
    frames: int
    n_noise: int
    n_remesh: int
    remeshes_total: int
    snr: dict  # direction ("A->B", "B->A") -> method -> (frames,) held-out SNR
    selected: dict  # direction -> method -> what the fit fold chose
    seconds: float

    def mean_snr(self, method: str) -> np.ndarray:
        """SNR curve averaged over the two fold directions."""
        return np.mean([self.snr[d][method] for d in self.snr], axis=0)


def table_rows(results: list[FisherResult]) -> list[dict]:
    """One row per case: held-out SNR at the last frame per method and direction."""
    rows = []
    for r in results:
        row = {"case": r.case, "draws": f"{r.n_noise} noise + {r.n_remesh} remesh"}
        for m in METHODS:
            a, b = (float(r.snr[d][m][-1]) for d in ("A->B", "B->A"))
            row[f"{m}_AB"], row[f"{m}_BA"], row[m] = a, b, 0.5 * (a + b)
        row["fisher_all/trivial"] = row["fisher_all"] / row["trivial"]
        row["fisher_trivial/trivial"] = row["fisher_trivial"] / row["trivial"]
        row["best_bundle/trivial"] = row["best_bundle"] / row["trivial"]
        row["fisher_all/fisher_trivial"] = row["fisher_all"] / row["fisher_trivial"]
        row["goal_reached"] = bool(row["fisher_all/trivial"] >= GOAL)
        row["seconds"] = r.seconds
        rows.append(row)
    return rows
