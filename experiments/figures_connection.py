"""The connection descriptor study's tables (Markdown) and figure, from its JSON document.

:func:`experiments.connection_descriptor_study.run_study` writes both next to the raw numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from experiments.connection_descriptors import BLOCK_LABELS, VARIANTS
from experiments.figures_shrec import interval_bars
from experiments.outputs import markdown_table

RETRIEVAL_MEASURES = ("NN", "FT", "ST", "DCG", "mAP")
COLORS = {
    "trivial": "tab:blue",
    "tangent": "tab:cyan",
    "trivial+tangent": "tab:green",
    "trivial+magnetic": "tab:olive",
    "connection-only": "tab:orange",
    "connection": "tab:red",
    "connection-convention": "tab:purple",
}
# the paired differences of each variant against the trivial descriptor, in its colour
DIFFERENCES = [f"{v}-trivial" for v in VARIANTS if v != "trivial"]
DIFFERENCE_COLORS = {f"{v}-trivial": c for v, c in COLORS.items()}
FLOOR = 1e-4  # the stability panel's floor: exact invariance (scaling) is ~1e-13
# the colours of the variants made of each block alone, so that the panels read together
BLOCK_COLORS = {"trivial": "tab:blue", "T1": "tab:cyan", "L1": "tab:olive", "L2": "tab:brown"}


def _cell(r: dict, m: str, signed: bool = False) -> str:
    f = "+.3f" if signed else ".3f"
    return f"{r[m]:{f}} [{r[m + '_lo']:{f}}, {r[m + '_hi']:{f}}]"


def _robustness_tables(rob: dict, table: list, diffs: list, title: str) -> list[str]:
    parts = []
    if not table:
        return parts
    t, d = pd.DataFrame(table), pd.DataFrame(diffs)
    order = [*rob["transformations"], "all", "beta changed", "beta kept"]
    for rule in t["rule"].unique():
        rows = []
        for name in order:
            g = t[(t["rule"] == rule) & (t["queries"] == name)]
            if g.empty:
                continue
            row = {"queries": name, "n": int(g["n"].iloc[0])}
            row.update({r["descriptor"]: _cell(r, "mAP") for r in g.to_dict("records")})
            rows.append(row)
        parts.append(f"**{title}: mAP, {rule} rule** (mean [95 % bootstrap interval])\n")
        parts.append(markdown_table(pd.DataFrame(rows)))
        rows = []
        for name in order:
            g = d[(d["rule"] == rule) & (d["queries"] == name)]
            if g.empty:
                continue
            row = {"queries": name}
            row.update({r["difference"]: _cell(r, "mAP", True) for r in g.to_dict("records")})
            rows.append(row)
        parts.append(f"**{title}: paired mAP differences, {rule} rule**\n")
        parts.append(markdown_table(pd.DataFrame(rows)))
    return parts


def markdown(doc: dict) -> str:
    """The tables of the study as Markdown."""
    parts = []
    for part in doc["retrieval"]:
        t = pd.DataFrame(part["table"])
        show = t[["descriptor", "n"]].copy()
        for m in RETRIEVAL_MEASURES:
            show[m] = [_cell(r, m) for r in part["table"]]
        show["selected"] = t["selected"]
        parts.append(
            f"**Retrieval, {part['name']}** ({part['shapes']} shapes, {part['classes']} classes, "
            f"β counts {part['beta_counts']}; mean [95 % bootstrap interval])\n"
        )
        parts.append(markdown_table(show))
        d = pd.DataFrame(part["differences"])
        show = d[["difference"]].copy()
        show["NN"] = [_cell(r, "NN", True) for r in part["differences"]]
        show["mAP"] = [_cell(r, "mAP", True) for r in part["differences"]]
        show["verdict"] = d["verdict"]
        parts.append(f"**Retrieval, {part['name']}: paired differences**\n")
        parts.append(markdown_table(show))
    rob = doc.get("robustness")
    if rob:
        parts += _robustness_tables(rob, rob["table"], rob["differences"], "Robustness, all")
        parts += _robustness_tables(
            rob,
            rob["genus0_table"],
            rob["genus0_differences"],
            f"Robustness, genus-0 bases ({', '.join(rob['genus0_bases'])})",
        )
        s = pd.DataFrame(rob["stability"])
        rows = []
        for t in [*rob["transformations"], "all"]:
            row = {"transformation": t}
            for group in ("genus 0", "beta >= 1"):
                for block in BLOCK_LABELS:
                    g = s[
                        (s["transformation"] == t) & (s["bases"] == group) & (s["block"] == block)
                    ]
                    if not g.empty:
                        row[f"{block} ({group})"] = _cell(g.iloc[0].to_dict(), "r")
            rows.append(row)
        parts.append(
            f"**Block stability** (distance to the base over the median distance between "
            f"bases, log metric, k = {rob['stability_k']}; L blocks of β ≥ 1 with the "
            "solver's flat-part convention)\n"
        )
        parts.append(markdown_table(pd.DataFrame(rows)))
    return "\n".join(p if p.endswith("\n") else p + "\n" for p in parts)


def _bars(ax, frame: pd.DataFrame, key: str, names, measure: str, groups, gkey: str, colors):
    interval_bars(ax, frame, key, names, measure, groups, colors, gkey)
    ax.set_xticks(np.arange(len(groups)), [str(g).replace("_", " ") for g in groups],
                  rotation=30, ha="right")  # fmt: skip
    ax.grid(alpha=0.3, axis="y")


def _show_zero(ax, frame: pd.DataFrame) -> None:
    """Keep both signs in view: a difference axis cut at 0 hides where gains would be."""
    lo = min(float(frame["mAP_lo"].min()), -0.02)
    hi = max(float(frame["mAP_hi"].max()), 0.02)
    pad = 0.05 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)


def plot(doc: dict, path: Path) -> None:
    """Retrieval mAP and paired differences; robustness differences; block stability."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(15, 9.5), dpi=100)
    rob = doc.get("robustness")
    if doc["retrieval"]:
        table = pd.DataFrame([r for p in doc["retrieval"] for r in p["table"]])
        diffs = pd.DataFrame([r for p in doc["retrieval"] for r in p["differences"]])
        names = [p["name"] for p in doc["retrieval"]]
        _bars(axes[0, 0], table, "descriptor", VARIANTS, "mAP", names, "dataset", COLORS)
        axes[0, 0].set_ylim(0, 1.05)
        axes[0, 0].set_ylabel("mAP (95 % CI)")
        axes[0, 0].set_title("retrieval: mAP per dataset", fontsize=10)
        _bars(
            axes[0, 1], diffs, "difference", DIFFERENCES, "mAP", names, "dataset", DIFFERENCE_COLORS
        )
        axes[0, 1].axhline(0, color="k", lw=0.8)
        _show_zero(axes[0, 1], diffs)
        axes[0, 1].set_ylabel("mAP − trivial mAP (95 % CI)")
        axes[0, 1].set_title("retrieval: paired differences (> 0: gain)", fontsize=10)
    if rob:
        d = pd.DataFrame(rob["differences"])
        d = d[d["rule"] == rob["main_rule"]]
        d0 = pd.DataFrame(rob["genus0_differences"])
        if not d0.empty:
            d0 = d0[(d0["rule"] == rob["main_rule"]) & (d0["queries"] == "all")]
            d = pd.concat([d, d0.assign(queries="all, genus 0")])
        groups = [*rob["transformations"], "all"] + (["all, genus 0"] if not d0.empty else [])
        _bars(axes[1, 0], d, "difference", DIFFERENCES, "mAP", groups, "queries", DIFFERENCE_COLORS)
        axes[1, 0].axhline(0, color="k", lw=0.8)
        _show_zero(axes[1, 0], d)
        axes[1, 0].set_ylabel("mAP − trivial mAP (95 % CI)")
        axes[1, 0].set_title(
            f"robustness: paired differences, {rob['main_rule']} rule", fontsize=10
        )
        s = pd.DataFrame(rob["stability"])
        for group, ls in (("genus 0", 1.0), ("beta >= 1", 0.45)):
            g = s[s["bases"] == group]
            if g.empty:
                continue
            x = np.arange(len(rob["transformations"]) + 1)
            w = 0.8 / len(BLOCK_LABELS)
            for n, block in enumerate(BLOCK_LABELS):
                b = g[g["block"] == block].set_index("transformation")
                b = b.reindex([*rob["transformations"], "all"])
                axes[1, 1].plot(
                    x + (n - 1.5) * w,
                    np.maximum(b["r"].to_numpy(float), FLOOR),
                    "o" if group == "genus 0" else "x",
                    color=BLOCK_COLORS[block],
                    alpha=ls,
                    label=f"{block} ({group})",
                )
        axes[1, 1].set_yscale("log")
        axes[1, 1].set_xticks(
            np.arange(len(rob["transformations"]) + 1),
            [t.replace("_", " ") for t in [*rob["transformations"], "all"]],
            rotation=30,
            ha="right",
        )
        axes[1, 1].grid(alpha=0.3, axis="y")
        axes[1, 1].set_ylabel("distance to base / median base distance")
        axes[1, 1].set_title(
            f"block stability (k = {rob['stability_k']}, log metric; "
            f"below {FLOOR:g} drawn at {FLOOR:g})",
            fontsize=10,
        )
        axes[1, 1].legend(fontsize=7, ncol=2)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(
            handles,
            labels,
            loc="upper center",
            bbox_to_anchor=(0.5, 0.955),
            ncol=len(VARIANTS),
            fontsize=9,
        )
    fig.suptitle(
        "Connection Shape-DNA (trivial + TM, and L1 + L2 where beta = 0) vs classic Shape-DNA "
        "(trivial); k and distance by 2-fold CV, 95 % bootstrap intervals",
        fontsize=11,
        x=0.01,
        y=0.995,
        ha="left",
    )
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    fig.savefig(path)
    plt.close(fig)
