"""The robustness benchmark's table (markdown) and figure, from its JSON document.

:func:`experiments.shrec_robustness.run_benchmark` writes both next to the raw numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from experiments.outputs import markdown_table
from experiments.shrec_evaluation import DESCRIPTORS, MEASURES


def _cell(r: dict, m: str) -> str:
    return f"{r[m]:.3f} [{r[m + '_lo']:.3f}, {r[m + '_hi']:.3f}]"


def markdown(doc: dict) -> str:
    """The tables of the benchmark as Markdown."""
    parts = []
    table = pd.DataFrame(doc["table"])
    order = [*doc["transformations"], "all", "beta changed", "beta kept"]
    for rule in doc["rules"]:
        for m in MEASURES:
            t = table[table["rule"] == rule]
            rows = []
            for name in order:
                g = t[t["queries"] == name]
                if g.empty:
                    continue
                row = {"queries": name, "n": int(g["n"].iloc[0])}
                for r in g.to_dict("records"):
                    row[r["descriptor"]] = _cell(r, m)
                rows.append(row)
            parts.append(f"**{m}, {rule} rule** (mean [95 % bootstrap interval])\n")
            parts.append(markdown_table(pd.DataFrame(rows)))
    diffs = pd.DataFrame(doc["differences"])
    for rule in doc["rules"]:
        d = diffs[diffs["rule"] == rule]
        rows = []
        for name in order:
            g = d[d["queries"] == name]
            if g.empty:
                continue
            row = {"queries": name}
            for r in g.to_dict("records"):
                row[r["difference"]] = _cell(r, "mAP")
            rows.append(row)
        parts.append(f"**Paired mAP differences, {rule} rule**\n")
        parts.append(markdown_table(pd.DataFrame(rows)))
    if doc["rule_effect"]:
        eff = pd.DataFrame(doc["rule_effect"])
        eff["NN"] = [_cell(r, "NN") for r in doc["rule_effect"]]
        eff["mAP"] = [_cell(r, "mAP") for r in doc["rule_effect"]]
        parts.append("**Tolerant − beta rule, paired, per descriptor**\n")
        parts.append(markdown_table(eff[["descriptor", "queries", "n", "NN", "mAP"]]))
    return "\n".join(p if p.endswith("\n") else p + "\n" for p in parts)


COLORS = {
    "baseline": "tab:gray",
    "trivial": "tab:blue",
    "pooled": "tab:red",
    "ranked": "tab:orange",
    "hks": "tab:green",
    "hks-bundle": "tab:purple",
}


PLOTTED_DIFFERENCES = ("pooled-trivial", "ranked-trivial", "hks-bundle-hks")


def interval_bars(
    ax, t: pd.DataFrame, key: str, names, measure: str, groups: list, colors: dict,
    gkey: str = "queries",
) -> None:  # fmt: skip
    """One bar per group (the rows' ``gkey``) and name (the rows whose ``key`` is that name),
    with the intervals ``measure_lo`` to ``measure_hi``."""
    x = np.arange(len(groups))
    w = 0.8 / len(names)
    for n, name in enumerate(names):
        g = t[t[key] == name].set_index(gkey).reindex(groups)
        mean = g[measure].to_numpy(dtype=float)
        err = [mean - g[f"{measure}_lo"].to_numpy(float), g[f"{measure}_hi"].to_numpy(float) - mean]
        ax.bar(
            x + (n - (len(names) - 1) / 2) * w,
            mean,
            w,
            yerr=err,
            capsize=1.5,
            color=colors[name],
            label=name,
            error_kw={"elinewidth": 0.8},
        )


def plot(doc: dict, path: Path) -> None:
    """NN and mAP per transformation and descriptor for each rule; paired bundle differences."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = pd.DataFrame(doc["table"])
    diffs = pd.DataFrame(doc["differences"])
    groups = [*doc["transformations"], "all", "beta changed"]
    groups = [g for g in groups if (table["queries"] == g).any()]
    labels = [g.replace("_", " ") for g in groups]
    rules = doc["rules"]
    fig, axes = plt.subplots(
        len(rules) + 1, 2, figsize=(15, 3.6 * (len(rules) + 1) + 0.6), dpi=100, squeeze=False
    )
    x = np.arange(len(groups))
    for i, rule in enumerate(rules):
        for j, m in enumerate(MEASURES):
            ax = axes[i, j]
            t = table[table["rule"] == rule]
            interval_bars(ax, t, "descriptor", DESCRIPTORS, m, groups, COLORS)
            ax.set_xticks(x, labels, rotation=30, ha="right")
            ax.set_ylim(0, 1.05)
            ax.grid(alpha=0.3, axis="y")
            ax.set_ylabel(f"{m} (95 % CI)")
            ax.set_title(f"{m}, {rule} rule", fontsize=10)
    # last row: where bundles help (> 0) and hurt (< 0), mAP paired differences, both rules
    dcolors = {"pooled-trivial": "tab:red", "ranked-trivial": "tab:orange"}
    dcolors["hks-bundle-hks"] = "tab:purple"
    for j, rule in enumerate(rules):
        ax = axes[-1, j]
        t = diffs[diffs["rule"] == rule]
        interval_bars(ax, t, "difference", PLOTTED_DIFFERENCES, "mAP", groups, dcolors)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(x, labels, rotation=30, ha="right")
        ax.grid(alpha=0.3, axis="y")
        ax.set_ylabel("mAP difference (95 % CI)")
        ax.set_title(f"paired mAP differences, {rule} rule (> 0: bundles help)", fontsize=10)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.3 * (hi - lo))  # room for the legend above the bars
        ax.legend(fontsize=8, loc="upper left", ncol=len(PLOTTED_DIFFERENCES))
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="upper right", ncol=len(DESCRIPTORS), fontsize=9)
    fig.suptitle(
        f"Robustness benchmark: {doc['bases']} bases, {doc['shapes']} shapes, "
        f"{doc['queries']} queries; k and distance by 2-fold CV",
        fontsize=11,
        x=0.01,
        ha="left",
    )
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path)
    plt.close(fig)
