"""Outputs of the holonomy sweep (:mod:`experiments.holonomy_sweep`): the table, the JSON
document and the figure of SNR against the holonomy phase.

Everything here reads a :class:`experiments.sweep_result.SweepResult`; the sweep itself imports
this module to write its outputs.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.outputs import markdown_table, write_json
from experiments.snr import METRICS
from experiments.sweep_result import SweepResult, fixed_setting_curve, verdict


def _case_doc(res: SweepResult) -> dict:
    E = res.eigenvalues
    first_change = E[:, -1, 0] / E[:, 0, 0] - 1.0
    mean10 = np.mean(np.abs(E[:, -1, :10] / E[:, 0, :10] - 1.0), axis=1)
    return {
        "case": res.case,
        "description": res.description,
        "phases": res.phases,
        "frames": res.frames,
        "k": res.k,
        "k_grid": list(res.k_grid),
        "metrics": list(METRICS),
        "reference_loop_weights": res.weights,
        "real_chis": {"t0": res.real_chis[0], "t_half": res.real_chis[1]},
        "selected": list(res.selected),
        "snr_noise": res.snr_noise,
        "snr_remesh": res.snr_remesh,
        "snr_noise_last": res.snr_noise_last,
        "snr_remesh_last": res.snr_remesh_last,
        "snr_noise_max": res.snr_noise_max,
        "snr_remesh_max": res.snr_remesh_max,
        "grid_last": {
            "axes": ["phase", "k", "metric"],
            "noise": res.grid_noise,
            "remesh": res.grid_remesh,
        },
        "rel_change_first_eigenvalue": first_change,
        "mean_abs_rel_change_10": mean10,
        "eigenvalues_times_area": E,
        "real": {
            "chis": list(res.real_chis),
            "phases": [0.0, 0.5],
            "selected": list(res.real_selected),
            "snr_noise": res.real_snr_noise,
            "snr_remesh": res.real_snr_remesh,
            "snr_noise_last": res.real_snr_noise[:, -1],
            "snr_remesh_last": res.real_snr_remesh[:, -1],
        },
        "end_agreement": res.end_agreement,
        "noise_draws": res.noise_draws,
        "remeshes_used": res.remeshes_used,
        "remeshes_total": res.remeshes_total,
        "seconds": res.seconds,
        "timing": res.timing,
        "verdict": verdict(res),
    }


def table_rows(res: SweepResult) -> list[dict]:
    """One row per phase (and per real end): last-frame and max SNRs and the selection."""
    rows = []
    for i, t in enumerate(res.phases):
        rows.append(
            {
                "case": res.case,
                "source": "u1",
                "phase": float(t),
                "k": res.selected[i]["k"],
                "metric": res.selected[i]["metric"],
                "snr_noise_last": float(res.snr_noise_last[i]),
                "snr_remesh_last": float(res.snr_remesh_last[i]),
                "snr_noise_max": float(res.snr_noise_max[i]),
                "snr_remesh_max": float(res.snr_remesh_max[i]),
            }
        )
    for j, t in enumerate((0.0, 0.5)):
        rows.append(
            {
                "case": res.case,
                "source": f"real {res.real_chis[j]}",
                "phase": t,
                "k": res.real_selected[j]["k"],
                "metric": res.real_selected[j]["metric"],
                "snr_noise_last": float(res.real_snr_noise[j, -1]),
                "snr_remesh_last": float(res.real_snr_remesh[j, -1]),
                "snr_noise_max": float(np.nanmax(res.real_snr_noise[j])),
                "snr_remesh_max": float(np.nanmax(res.real_snr_remesh[j]))
                if res.remeshes_used >= 2
                else float("nan"),
            }
        )
    return rows


def write_outputs(
    results: SweepResult | Sequence[SweepResult],
    out_dir: str | os.PathLike,
    params: dict | None = None,
) -> dict:
    """Write ``sweep.csv``, ``sweep.md``, ``sweep.json`` and ``sweep.png`` for one or more cases.

    Parameters
    ----------
    results : SweepResult or sequence of SweepResult
    out_dir : path-like
    params : dict, optional
        Run parameters, stored in the JSON.

    Returns
    -------
    dict
        The JSON document (without parameters and versions).
    """
    results = [results] if isinstance(results, SweepResult) else list(results)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for res in results:
        for i, t in enumerate(res.phases):
            for f in range(res.frames):
                rows.append(
                    (res.case, "u1", float(t), f + 1, res.snr_noise[i, f], res.snr_remesh[i, f])
                )
        for j, t in enumerate((0.0, 0.5)):
            for f in range(res.frames):
                rows.append(
                    (
                        res.case,
                        f"real {res.real_chis[j]}",
                        t,
                        f + 1,
                        res.real_snr_noise[j, f],
                        res.real_snr_remesh[j, f],
                    )
                )
    cols = ["case", "source", "phase", "frame", "snr_noise", "snr_remesh"]
    pd.DataFrame(rows, columns=cols).to_csv(out / "sweep.csv", index=False)
    table = pd.DataFrame([r for res in results for r in table_rows(res)])
    (out / "sweep.md").write_text(markdown_table(table), encoding="utf-8")
    doc = {
        "snr": "last frame (largest thickening); *_max: largest over frames",
        "cases": {res.case: _case_doc(res) for res in results},
        "table": table.to_dict(orient="records"),
        "files": {"csv": "sweep.csv", "table": "sweep.md", "figure": "sweep.png"},
    }
    write_json(out / "sweep.json", doc, params)
    plot_sweep(results, out / "sweep.png")
    return doc


def plot_sweep(results: Sequence[SweepResult], path: str | os.PathLike) -> None:
    """Last-frame SNR against t, one curve per case; real bundles (real solver) at 0 and ½."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), dpi=110, sharex=True)
    colors = plt.get_cmap("tab10")
    for c, res in enumerate(results):
        color = colors(c % 10)
        for ax, kind, snr, snr_max, real in (
            (axes[0], "noise", res.snr_noise_last, res.snr_noise_max, res.real_snr_noise[:, -1]),
            (
                axes[1],
                "remesh",
                res.snr_remesh_last,
                res.snr_remesh_max,
                res.real_snr_remesh[:, -1],
            ),
        ):
            # one setting for every phase: what changes along the curve is the bundle only
            ax.plot(
                res.phases,
                fixed_setting_curve(res, kind),
                "--",
                color=color,
                lw=1.0,
                alpha=0.8,
                label=f"{res.case} (fixed k={res.k_grid[-1]}, log)",
            )
            ax.plot(
                res.phases,
                snr,
                "-o",
                color=color,
                ms=4,
                lw=1.6,
                label=f"{res.case} ((k, metric) selected per phase)",
            )
            if np.any(np.abs(snr_max - snr) > 1e-9 * np.abs(snr)):
                ax.plot(res.phases, snr_max, ":", color=color, lw=1.0, label=f"{res.case} (max)")
            ax.plot(
                [0.0, 0.5],
                real,
                "s",
                ms=11,
                mfc="none",
                mec=color,
                mew=1.6,
                label=f"{res.case}: real bundles χ={res.real_chis[0]} (t=0), "
                f"χ={res.real_chis[1]} (t=½)",
            )
            for t_end, value, chi in zip((0.0, 0.5), real, res.real_chis, strict=True):
                if np.isfinite(value):
                    ax.annotate(
                        f"χ={chi}",
                        (t_end, value),
                        xytext=(10 if t_end == 0 else -10, 7),
                        textcoords="offset points",
                        ha="left" if t_end == 0 else "right",
                        fontsize=7,
                        color=color,
                    )
    titles = [
        "spread over noise draws of frame 1 (fold B)",
        "spread over remeshings of frame 1",
    ]
    from matplotlib.ticker import LogLocator, ScalarFormatter

    for ax, title in zip(axes, titles, strict=True):
        ax.set_yscale("log")
        # plain numbers: SNRs span one or two decades, 6×10¹-style labels are hard to read
        ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlim(-0.03, 0.53)
        ax.margins(y=0.12)
        ax.set_xticks(np.linspace(0, 0.5, 6))
        ax.set_xlabel("holonomy phase t around the thickened tube (turns)")
        ax.set_ylabel("SNR at the last frame")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(
        "Flat U(1) bundles: deformation SNR vs holonomy around the tube "
        "(t = 0: trivial; t = ½: real bundle with −1 around the tube; squares: real solver)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
