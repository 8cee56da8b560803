"""The table and figure of the Fisher combination (:mod:`experiments.fisher_snr`).

Both read :class:`experiments.fisher_result.FisherResult` objects (or their table rows); the
study writes them with :func:`experiments.fisher_snr.write_outputs`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from experiments.fisher_result import GOAL, METHODS, FisherResult


def markdown(rows: list[dict]) -> str:
    """The SNR table (last frame, mean of the two fold directions; A→B / B→A in brackets)."""
    ratios = ["fisher_all/trivial", "fisher_trivial/trivial", "fisher_all/fisher_trivial"]
    head = ["case", "draws", *METHODS, *ratios]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["case"], r["draws"]]
        cells += [f"{r[m]:.1f} ({r[m + '_AB']:.1f} / {r[m + '_BA']:.1f})" for m in METHODS]
        cells += [f"{r[q]:.2f}" for q in ratios]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(
        "Held-out SNR at the last frame under remeshing plus noise (mean of the two fold "
        "directions; fit A → score B / fit B → score A in brackets). Goal: fisher_all/trivial "
        f"≥ {GOAL}."
    )
    return "\n".join(lines) + "\n"


def plot(results: list[FisherResult], path: Path) -> None:
    """SNR against frame per case, every method (mean of the two fold directions)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    style = {
        "fisher_all": dict(color="black", lw=2.2, label="Fisher, all bundles"),
        "fisher_trivial": dict(color="tab:gray", lw=1.8, ls="--", label="Fisher, trivial only"),
        "projection_trivial": dict(
            color="tab:purple", lw=1.2, ls="-.", label="trivial, unweighted projection w = d"
        ),
        "trivial": dict(color="tab:blue", lw=1.4, label="trivial Shape-DNA"),
        "pooled": dict(color="tab:green", lw=1.4, label="pooled descriptor"),
        "best_bundle": dict(color="tab:red", lw=1.4, ls=":", label="best single bundle"),
    }
    fig, axes = plt.subplots(
        1, len(results), figsize=(4.8 * len(results), 4.2), dpi=100, squeeze=False
    )
    for ax, r in zip(axes[0], results, strict=True):
        frames = np.arange(1, r.frames + 1)
        for m in METHODS:
            ax.plot(frames, r.mean_snr(m), **style[m])
        ratio = r.mean_snr("fisher_all")[-1] / r.mean_snr("trivial")[-1]
        ax.set_title(
            f"{r.case} ({r.n_noise} noise + {r.n_remesh} remesh draws)\n"
            f"last frame: Fisher-all / trivial = {ratio:.2f}",
            fontsize=9,
        )
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(bottom=0.0)
        ax.set_xlabel("frame")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("held-out SNR (remeshing + noise)")
    # below the panels: inside, the legend hides the early frames
    fig.legend(
        *axes[0][0].get_legend_handles_labels(),
        loc="lower center",
        ncol=len(METHODS),
        fontsize=8,
        bbox_to_anchor=(0.5, 0.0),
    )
    fig.suptitle(
        "Sensitivity-optimal combination of bundles: SNR on held-out draws "
        "(mean of both fold directions)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path)
    plt.close(fig)
