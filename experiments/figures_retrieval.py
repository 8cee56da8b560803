"""The retrieval study's table (Markdown) and figure, from its summary rows.

:func:`experiments.retrieval_study.run_study` writes both next to the raw numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from experiments.outputs import markdown_table
from retrieval.evaluate import METRIC_NAMES, RECALL_LEVELS


def markdown(table: list[dict]) -> str:
    """The six measures of every descriptor, mean [95 % bootstrap interval], and its selection.

    Parameters
    ----------
    table : list of dict
        One row per descriptor: ``descriptor``, every measure ``m`` with ``m_lo`` and
        ``m_hi``, and ``selected``.
    """
    df = pd.DataFrame(table)
    show = df[["descriptor", *METRIC_NAMES, "selected"]].copy()
    for m in METRIC_NAMES:
        show[m] = [f"{r[m]:.3f} [{r[m + '_lo']:.3f}, {r[m + '_hi']:.3f}]" for r in table]
    return markdown_table(show)


def plot_study(df: pd.DataFrame, pr: dict, path: Path, name: str, n: int, c: int) -> None:
    """Bar chart of the six measures with CIs, and the precision–recall curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(
        1, 2, figsize=(12, 4.5), dpi=100, gridspec_kw={"width_ratios": [1.6, 1]}
    )
    w = 0.8 / len(df)
    x = np.arange(len(METRIC_NAMES))
    colors = {
        "baseline": "tab:gray",
        "trivial": "tab:blue",
        "pooled": "tab:red",
        "ranked": "tab:orange",
    }
    for j, row in enumerate(df.to_dict("records")):
        mean = np.array([row[m] for m in METRIC_NAMES])
        lo = np.array([row[f"{m}_lo"] for m in METRIC_NAMES])
        hi = np.array([row[f"{m}_hi"] for m in METRIC_NAMES])
        ax1.bar(
            x + (j - (len(df) - 1) / 2) * w,
            mean,
            w,
            yerr=[mean - lo, hi - mean],
            capsize=2,
            color=colors.get(row["descriptor"]),
            label=row["descriptor"],
        )
        ax2.plot(
            RECALL_LEVELS,
            pr[row["descriptor"]],
            marker=".",
            color=colors.get(row["descriptor"]),
            label=row["descriptor"],
        )
    ax1.set_xticks(x, METRIC_NAMES)
    ax1.set_ylim(0, 1.05)
    ax1.set_ylabel("score (95 % bootstrap CI)")
    ax1.legend(fontsize=8, loc="lower right")
    ax1.set_title(f"{name}: {n} shapes, {c} classes; k and distance by 2-fold CV", fontsize=9)
    ax1.grid(alpha=0.3, axis="y")
    ax2.set_xlabel("recall")
    ax2.set_ylabel("interpolated precision")
    ax2.set_ylim(0, 1.02)
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    ax2.set_title("precision–recall (held-out queries)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
