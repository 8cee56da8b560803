"""Size sweep: every phase's cost from 10k to 1M vertices on three kinds of mesh, against LaPy.

``python -m experiments.bench.sweep [--quick] [--no-lapy] [--out DIR]`` (also
``python -m experiments.bench --only sweep``). Trivial P1, k = 50, one BLAS thread, a fresh
process per run reading an OFF file (:mod:`experiments.bench.worker`), bundledna then LaPy at
each size, one run each: the sweep is about how the cost grows, which one run shows.

Meshes: the Fibonacci sphere (10k, 31.6k, 100k, 316k, 1M vertices), the icosphere (a
subdivided icosahedron, 10k to 655k: its eigenvalues come in clusters of 2l + 1) and the
kitten of ``data/meshes`` subdivided (``igl.upsample``, 10k to 640k: generic scanned
geometry). For each kind and phase the growth exponent is the slope of a least-squares line
through log time against log vertices; the figure draws every phase on log–log axes.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from descriptors.mesh.readers import read_mesh
from descriptors.surfaces.sphere import fibonacci_sphere, sphere
from experiments.bench.figures import sweep_markdown
from experiments.bench.runner import (
    K,
    part_main,
    rel_diff,
    run_task,
)
from experiments.bench.studies import fit_exponent
from experiments.bench.targets import PHASE_NAMES, PHASES, write_off
from experiments.data import MESHES

log = logging.getLogger("experiments.bench")

# kind -> sizes (a size's meaning: vertices for the sphere, subdivision levels otherwise)
FULL = {
    "fibonacci sphere": [10_000, 31_623, 100_000, 316_228, 1_000_000],
    "icosphere": [5, 6, 7, 8],
    "kitten subdivided": [0, 1, 2, 3],
}
QUICK = {"fibonacci sphere": [5_000, 20_000], "icosphere": [4, 5], "kitten subdivided": [0, 1]}


def sweep_meshes(folder: Path, plan: dict[str, list[int]]) -> list[dict]:
    """The sweep's meshes as OFF files in ``folder`` (written once, then reused)."""
    import igl

    out = []
    for kind, sizes in plan.items():
        for s in sizes:
            if kind == "fibonacci sphere":
                path = folder / f"fibonacci_{s}.off"
                if not path.exists():
                    write_off(path, *fibonacci_sphere(s))
            elif kind == "icosphere":
                path = folder / f"icosphere_{s}.off"
                if not path.exists():
                    write_off(path, *sphere(s))
            else:
                path = folder / f"kitten_x{s}.off"
                if not path.exists():
                    V, F = read_mesh(MESHES / "kitten.off")
                    write_off(path, *(igl.upsample(V, F, s) if s else (V, F)))
            out.append({"kind": kind, "path": str(path)})
    return out


def _row(kind: str, ours: dict, lapy: dict | None) -> dict:
    row = {"kind": kind, "vertices": ours.get("vertices"), "wall": ours.get("wall")}
    row["rss_mib"] = ours.get("rss_mib")
    row["solve_count"] = ours.get("solves")  # "solves" is the phase: their seconds
    row["max_residual"] = ours.get("max_residual")
    row["start-up"] = ours["wall"] - ours["t_in_process"] if "t_in_process" in ours else None
    for name, key in zip(PHASE_NAMES, PHASES, strict=True):
        row[name] = ours.get(key)
    if lapy is not None and "error" not in lapy:
        row["lapy_wall"], row["lapy_rss_mib"] = lapy["wall"], lapy["rss_mib"]
        row["ratio"] = ours["wall"] / lapy["wall"]
        row["rss_ratio"] = ours["rss_mib"] / lapy["rss_mib"]
        row["eig_rel_diff"] = rel_diff(lapy["eigenvalues"][0], ours["eigenvalues"][0])
    return row


def run_sweep(out: Path, quick: bool = False, lapy: bool = True) -> dict:
    """Run the sweep (module docstring); rows per mesh and fitted exponents per kind and phase."""
    plan = QUICK if quick else FULL
    rows = []
    for m in sweep_meshes(out / "meshes", plan):
        base = {"mesh": m["path"], "k": K, "read": True}
        ours = run_task({"tool": "bundledna", "bundles": "trivial", **base})
        if "error" in ours:
            log.info("sweep %s %s: %s", m["kind"], m["path"], ours["error"])
            rows.append({"kind": m["kind"], "mesh": m["path"], "error": ours["error"]})
            continue
        theirs = run_task({"tool": "lapy", **base}) if lapy else None
        n = ours["vertices"]
        rows.append(_row(m["kind"], ours, theirs))
        log.info(
            "sweep %-18s %8d: %.2f s (LaPy %s), %.0f MiB",
            m["kind"],
            n,
            ours["wall"],
            f"{theirs['wall']:.2f} s" if theirs and "error" not in theirs else "—",
            ours["rss_mib"],
        )
    doc = {"k": K, "quick": quick, "phases": list(PHASE_NAMES), "rows": rows}
    doc["exponents"] = exponents(rows)
    return doc


def exponents(rows: list[dict]) -> dict:
    """Fitted growth exponent of every phase (and the wall time) per kind of mesh."""
    out: dict = {}
    for kind in dict.fromkeys(r["kind"] for r in rows):
        rs = [r for r in rows if r["kind"] == kind and "error" not in r]
        out[kind] = {}
        for name in ("wall", *PHASE_NAMES, "lapy_wall"):
            pts = [(r["vertices"], r[name]) for r in rs if r.get(name)]
            out[kind][name] = fit_exponent(*zip(*pts, strict=True)) if len(pts) >= 2 else None
    return out


def plot_sweep(doc: dict, path: Path) -> None:
    """One log–log panel per kind of mesh: every phase, the wall time and LaPy's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = list(doc["exponents"])
    fig, axes = plt.subplots(1, len(kinds), figsize=(5.2 * len(kinds), 5.4), squeeze=False)
    for ax, kind in zip(axes[0], kinds, strict=True):
        rs = sorted(
            (r for r in doc["rows"] if r["kind"] == kind and "error" not in r),
            key=lambda r: r["vertices"],
        )
        x = np.array([r["vertices"] for r in rs], float)
        styles = [("wall", "k-"), ("lapy_wall", "k--"), *((p, "o-") for p in PHASE_NAMES)]
        for name, style in styles:
            y = np.array([r.get(name) or np.nan for r in rs], float)
            if np.all(np.isnan(y)):
                continue
            ex = doc["exponents"][kind].get(name)
            label = {"wall": "bundledna (whole)", "lapy_wall": "LaPy (whole)"}.get(name, name)
            ax.loglog(x, y, style, ms=3, lw=1.6 if name.endswith("wall") else 1.0,
                      label=f"{label}: n^{ex:.2f}" if ex is not None else label)  # fmt: skip
        ax.set_title(kind)
        ax.set_xlabel("vertices")
        ax.set_ylabel("seconds")
        ax.grid(True, which="both", alpha=0.3)
        # below the axes: every line stays visible
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    fig.suptitle(f"Cost of each phase against mesh size (trivial P1, k = {doc['k']})")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _options(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--quick", action="store_true", help="two small sizes per kind")
    ap.add_argument("--no-lapy", action="store_true", help="bundledna only")


def _run(out: Path, args: argparse.Namespace) -> dict:
    doc = run_sweep(out, args.quick, not args.no_lapy)
    plot_sweep(doc, out / "sweep.png")
    return doc


def main(argv=None) -> int:
    return part_main(argv, "sweep", __doc__, _run, sweep_markdown, _options)


if __name__ == "__main__":
    raise SystemExit(main())
