"""Figures of the deformation experiment: the thickening frames, spectral curves and SNR curves.

Every function reads a :class:`experiments.deformation_result.DeformationResult` (or a
:class:`experiments.thickening.Case`) and writes one PNG; the numbers behind them are written by
:func:`experiments.deformation.write_outputs`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")  # no display: must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402

from experiments.deformation_result import DeformationResult
from experiments.report.render import render_panels
from experiments.snr import DETECT
from experiments.thickening import Case, thickening_frames


def bundle_legend(res: DeformationResult, chi: str) -> str:
    """``χ=0101 (tube −, along +)`` style label."""
    if chi == "pooled":
        return "pooled (all bundles)"
    t = "−" if res.hol_tube[chi] < 0 else "+"
    a = "−" if res.hol_along[chi] < 0 else "+"
    return f"χ={chi} (tube {t}, along {a})"


def render_frames(case: Case, n_frames: int, path: Path) -> list[int]:
    """Render frames 1, ≈n/3, ≈2n/3 and n of the sequence, coloured by the normal offset."""
    frames = thickening_frames(case.V, case.F, case.center, case.radius, case.amount, n_frames)
    picks = sorted({0, (n_frames - 1) // 3, 2 * (n_frames - 1) // 3, n_frames - 1})
    vmax = float(np.linalg.norm(frames[-1] - frames[0], axis=1).max()) or 1.0
    # look at the bump from outside: camera azimuth towards the bump's centre
    c = case.center - case.V.mean(axis=0)
    horiz = (0, 1) if case.up == "z" else (2, 0)
    view = (30.0, float(np.degrees(np.arctan2(c[horiz[1]], c[horiz[0]]))) - 35.0)
    panels = [
        dict(
            V=frames[t],
            F=case.F,
            values=np.linalg.norm(frames[t] - frames[0], axis=1),
            cmap="YlOrRd",
            vmin=0.0,
            vmax=vmax,
            view=view,
            up=case.up,
            title=f"frame {t + 1} (offset up to {vmax * t / (n_frames - 1):.3f})",
        )
        for t in picks
    ]
    render_panels(
        panels,
        path,
        ncols=len(panels),
        panel_px=(360, 360),
        suptitle=f"{case.name}: thickening sequence",
    )
    return [t + 1 for t in picks]


def plot_curves(res: DeformationResult, path: Path) -> None:
    """Spectral curves (eigenvalue·area vs frame), one panel per bundle."""
    n = len(res.chis)
    ncols = min(4, n)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(3.2 * ncols, 2.8 * nrows),
        dpi=100,
        sharex=True,
        sharey=True,
        squeeze=False,
    )
    frames = np.arange(1, res.frames + 1)
    for ax, c in zip(axes.ravel(), res.chis, strict=False):
        E = res.eigenvalues[c]
        color = "tab:red" if res.hol_tube[c] < 0 else "tab:blue"
        ax.plot(frames, E, color=color, lw=0.8)
        ax.set_title(bundle_legend(res, c), fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("frame")
    for ax in axes[:, 0]:
        ax.set_ylabel("λ · area")
    fig.suptitle(
        f"{res.case}: spectral curves (red: sections flip sign around the thickened tube)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_snr(res: DeformationResult, path: Path) -> None:
    """SNR vs frame per descriptor (noise spread solid, remesh spread dashed)."""
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.6), dpi=100, sharex=True)
    frames = np.arange(1, res.frames + 1)
    cmap = plt.get_cmap("tab20")
    names = list(res.chis) + ["pooled"]
    for j, name in enumerate(names):
        style = (
            dict(color="black", lw=2.2) if name == "pooled" else dict(color=cmap(j % 20), lw=1.2)
        )
        if name != "pooled":
            style["ls"] = "-" if res.hol_tube[name] < 0 else ":"
        sel = res.selected[name]
        lab = f"{bundle_legend(res, name)} k={sel['k']} {sel['metric']}"
        axes[0].plot(frames, res.snr_noise[name], label=lab, **style)
        axes[1].plot(frames, res.snr_remesh[name], **style)
    titles = [
        "spread over noise draws of frame 1",
        f"spread over {res.remeshes_used} remeshings of frame 1",
    ]
    for ax, title in zip(axes, titles, strict=True):
        ax.axhline(DETECT, color="grey", lw=1, ls="--")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(bottom=0.0)  # SNR is a ratio of non-negative numbers
        ax.set_xlabel("frame")
        ax.set_ylabel("distance to frame 1 / spread")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
    # outside the axes: with 16 bundles an inside legend hides the curves
    axes[1].legend(
        *axes[0].get_legend_handles_labels(),
        fontsize=6,
        ncol=1 if len(names) < 8 else 2,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
    )
    fig.suptitle(
        f"{res.case}: deformation sensitivity (solid: flips around the tube; dotted: "
        "does not; dashed line: SNR 3)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
