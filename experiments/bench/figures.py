"""The benchmark's tables (Markdown) and plots, from its JSON documents.

:func:`markdown` and :func:`plots` read the document :mod:`experiments.bench.run` writes
(``bench/results.json``); :func:`scorecard_markdown` the one of
:mod:`experiments.bench.scorecard` (``bench/scorecard.json``, also the first section of the full
run's table) and :func:`targets_markdown` that of :mod:`experiments.bench.targets`.
"""

from __future__ import annotations

import os
from pathlib import Path

from experiments.bench.runner import K


def _f(x, fmt="{:.2f}") -> str:
    return "—" if x is None else fmt.format(x)


def markdown(doc: dict) -> str:
    L = [
        f"# bundledna vs LaPy {doc['lapy_version']} — k = {K}, consistent mass, CHOLMOD",
        "",
        f"Whole-process wall time and peak RSS, fresh subprocess per run, "
        f"OPENBLAS_NUM_THREADS=1, median of {doc['reps']} alternating repetitions "
        f"(all bundles: {doc.get('reps_all', 1)}; largest size: "
        f"{doc.get('reps_largest', 1)}; real meshes: {doc.get('reps_real', 1)}, trivial only). "
        f"Machine: {os.cpu_count()} cores. "
        f"Run took {doc['duration_s'] / 60:.1f} min. Command: `{doc['command']}`.",
        "",
    ]
    if doc.get("scorecard"):
        L += [scorecard_markdown(doc["scorecard"])]
    if doc.get("targets"):
        L += [targets_markdown(doc["targets"])]
    if doc.get("solid"):
        L += [solid_markdown(doc["solid"])]
    if doc.get("sweep"):
        L += [sweep_markdown(doc["sweep"])]
    if doc.get("compare"):
        L += [
            "## Sizes and real meshes",
            "",
            "| mesh | V | β | LaPy s | ours trivial s | ratio | LaPy MiB | ours MiB | "
            "max rel Δλ | all bundles s (n) | all / LaPy | all MiB / LaPy |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
    for e in doc.get("compare", []):
        L.append(
            f"| {e['mesh']} | {e['vertices']} | {e.get('beta', '—')} | {_f(e.get('lapy_wall'))} "
            f"| {_f(e.get('trivial_wall'))} | {_f(e.get('ratio_trivial'))} "
            f"| {_f(e.get('lapy_rss'), '{:.0f}')} | {_f(e.get('trivial_rss'), '{:.0f}')} "
            f"| {_f(e.get('eig_rel_diff'), '{:.1e}')} "
            f"| {_f(e.get('all_wall'))} ({e.get('n_bundles', '—')}) "
            f"| {_f(e.get('ratio_all'))} | {_f(e.get('ratio_all_rss'))} |"
        )
    if doc.get("parallel"):
        p = doc["parallel"]
        L += [
            "",
            f"All bundles of {p['mesh']} with workers=2 (forked processes): "
            f"{_f(p.get('wall'))} s, parent {_f(p.get('rss'), '{:.0f}')} MiB, worker peak "
            f"{_f(p.get('worker_rss'), '{:.0f}')} MiB (VmHWM) "
            f"(workers=1 in the table above: ratio to LaPy {_f(p.get('ratio'))} vs the table's).",
        ]
    if doc.get("warm"):
        w = doc["warm"]
        L += [
            "",
            f"Warm start ({w['mesh']}, bent frame, all bundles): cold "
            f"{_f(w.get('t_cold'))} s ({w.get('solves_cold')} solves), warm "
            f"{_f(w.get('t_warm'))} s ({w.get('solves_warm')} solves), max Δλ/λmax "
            f"{_f(w.get('warm_diff'), '{:.1e}')}.",
        ]
    if doc.get("memory"):
        m = doc["memory"]
        L += [
            "",
            f"Peak memory, {m['mesh']} (worker VmHWM): LaPy trivial "
            f"{_f(m.get('lapy_rss'), '{:.0f}')} MiB, bundledna trivial "
            f"{_f(m.get('trivial_rss'), '{:.0f}')} MiB, all bundles with "
            f"keep_eigenvectors=False {_f(m.get('all_lean_rss'), '{:.0f}')} MiB "
            f"({_f(m.get('all_lean_wall'))} s).",
        ]
    if doc.get("variants"):
        L += [
            "",
            f"## Solver variants ({doc['variants_mesh']}, bundle 1000, whole process)",
            "",
            "| variant | wall s | solve s | solves | MiB | max residual | Δλ vs ARPACK |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for v in doc["variants"]:
            L.append(
                f"| {v['variant']} | {_f(v['wall'])} | {_f(v['solve'])} | {v['solves']} "
                f"| {_f(v['rss'], '{:.0f}')} | {_f(v['max_residual'], '{:.1e}')} "
                f"| {_f(v.get('eig_rel_diff_vs_arpack'), '{:.1e}')} |"
            )
    if doc.get("assembly"):
        L += [
            "",
            "## Assembly at 200k vertices (genus 2)",
            "",
            "| order | DOFs | nnz | edge_topology s | discretize s | process MiB |",
            "|---|---:|---:|---:|---:|---:|",
        ]
        for a in doc["assembly"]:
            L.append(
                f"| P{a['order']} | {a.get('n_dofs')} | {a.get('nnz')} "
                f"| {_f(a.get('t_topology'))} | {_f(a.get('t_discretize'))} "
                f"| {_f(a.get('rss_mib'), '{:.0f}')} |"
            )
    if doc.get("scaling"):
        L += [
            "",
            "## Growth with size (torus, trivial, k = 50): fitted exponents",
            "",
            "| order | DOFs range | time exponent | memory exponent |",
            "|---|---|---:|---:|",
        ]
        for order, ex in doc["scaling_exponents"].items():
            L.append(f"| P{order} | {ex['range']} | {_f(ex['time'])} | {_f(ex['memory'])} |")
    if doc.get("flat_torus"):
        L += [
            "",
            "## Flat torus 1 x 0.8, first 20 eigenvalues vs analytic",
            "",
            "| order | grid | DOFs | wall s | solve s | max rel error |",
            "|---|---|---:|---:|---:|---:|",
        ]
        for r in doc["flat_torus"]:
            L.append(
                f"| P{r['order']} | {r['nx']}x{r['ny']} | {r['n_dofs']} | {_f(r['wall'])} "
                f"| {_f(r['t_solve'])} | {r['max_rel_error']:.2e} |"
            )
    return "\n".join(L) + "\n"


def scorecard_markdown(doc: dict) -> str:
    """The rows as a Markdown table (ratio, target, met, solves against ARPACK's)."""
    lines = [
        f"## Speed targets (k = {doc['k']}, one BLAS thread, median of {doc['reps']})",
        "",
        "| row | bundledna | LaPy | ratio | target | met | solves: block / ARPACK |",
        "|---|---:|---:|---:|---:|---|---|",
    ]
    for name, r in doc["rows"].items():
        unit = "{:.0f} MiB" if r["kind"] == "memory" else "{:.3f} s"
        solves = "—"
        if r.get("solves") is not None and r.get("arpack_solves") is not None:
            mark = "met" if r["solves"] <= r["arpack_solves"] else "not met"
            solves = f"{r['solves']} / {r['arpack_solves']} ({mark})"
        met = "—" if r["met"] is None else ("yes" if r["met"] else "**no**")
        lines.append(
            f"| {name} | {_f(r['bundledna'], unit)} | {_f(r['lapy'], unit)} | "
            f"{_f(r['ratio'], '{:.3f}')} | ≤ {r['target']} | {met} | {solves} |"
        )
    lines += ["", "Per-phase seconds of the whole-process rows (median):", ""]
    names = ("read", "prepare", "order", "factorization", "solves", "products", "dense")
    lines += [
        "| mesh | run | wall s | start-up | " + " | ".join(names) + " | solves (n) | peak MiB |",
        "|---|---|" + "---:|" * (len(names) + 4),
    ]
    for mesh, runs in doc["phases"].items():
        for run, ph in runs.items():
            cells = " | ".join(_f(ph[n]) for n in names)
            lines.append(
                f"| {mesh} | {run} | {_f(ph['wall'])} | {_f(ph['start-up'])} | {cells} | "
                f"{_f(ph['solves_count'], '{}')} | {_f(ph['rss_mib'], '{:.0f}')} |"
            )
    return "\n".join(lines) + "\n"


def targets_markdown(doc: dict) -> str:
    lines = [
        f"## Eigensolver targets (k = {doc['k']}, whole processes, one BLAS thread, "
        f"median of {doc['reps']})",
        "",
        "Per-phase seconds inside the process; start-up = whole-process wall − in-process "
        "time. Several bundles: phases summed over bundles and workers.",
        "",
        "| case | run | wall s | start-up | read | prepare | order | factorization | solves | "
        "products | dense | dense / solves | solves (n) | max residual | peak MiB |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for cname, case in doc["cases"].items():
        for run, ph in case.items():
            if not isinstance(ph, dict):
                continue
            per = ph["dense"] / ph["solves"] if ph["dense"] and ph["solves"] else None
            lines.append(
                f"| {cname} | {run} | {_f(ph['wall'])} | {_f(ph['start-up'])} | "
                f"{_f(ph['read'])} | {_f(ph['prepare'])} | {_f(ph['order'])} | "
                f"{_f(ph['factorization'])} | {_f(ph['solves'])} | {_f(ph['products'])} | "
                f"{_f(ph['dense'])} | {_f(per)} | {_f(ph['solves_count'], '{}')} | "
                f"{_f(ph['max_residual'], '{:.1e}')} | {_f(ph['rss_mib'], '{:.0f}')} |"
            )
    lines.append("")
    for cname, case in doc["cases"].items():
        extras = {k: v for k, v in case.items() if not isinstance(v, dict)}
        if extras:
            txt = ", ".join(
                f"{k} = {v:.3g}" if isinstance(v, float) else f"{k} = {v}"
                for k, v in extras.items()
            )
            lines.append(f"- {cname}: {txt}")
    return "\n".join(lines) + "\n"


def solid_markdown(doc: dict) -> str:
    """The solid row (:mod:`experiments.bench.solid`): both tools' phases and the ratio."""
    ours, lapy = doc["bundledna"], doc["lapy"]
    lines = [
        f"## Solids: trivial P1, k = {doc['k']}, {doc['mesh']} "
        f"({ours.get('vertices')} vertices, {ours.get('tetrahedra')} tetrahedra)",
        "",
        f"Fresh process per run, one BLAS thread, LaPy {doc['lapy_version']} and bundledna "
        f"alternating, minimum of {doc['reps']} runs (each phase its own minimum); seconds. "
        "LaPy's eigensolve includes its factorization.",
        "",
        "| run | whole process | in process | start-up | "
        + " | ".join(doc["phases"])
        + " | solves | peak MiB |",
        "|---|" + "---:|" * (len(doc["phases"]) + 5),
    ]
    for name, ph in ((f"LaPy {doc['lapy_version']} TetMesh", lapy), ("bundledna", ours)):
        if ph.get("error"):
            lines.append(f"| {name} | error: {ph['error']} |" + " |" * (len(doc["phases"]) + 3))
            continue
        cells = [ph.get(f"t_{p}") for p in doc["phases"]]
        lines.append(
            f"| {name} | {_f(ph['wall'])} | {_f(ph['t_in_process'])} | {_f(ph['start-up'])} | "
            + " | ".join(_f(c) for c in cells)
            + f" | {_f(ph.get('solves'), '{}')} | {_f(ph.get('rss_mib'), '{:.0f}')} |"
        )
    lines.append("")
    if doc.get("ratio") is not None:
        lines.append(
            f"bundledna / LaPy: {doc['ratio']:.3f} whole process, "
            f"{doc['ratio_in_process']:.3f} in process; max relative eigenvalue difference "
            f"{doc['eig_rel_diff']:.1e}; largest residual {_f(ours.get('max_residual'), '{:.1e}')}."
        )
    return "\n".join(lines) + "\n"


def sweep_markdown(doc: dict) -> str:
    """The size sweep (:mod:`experiments.bench.sweep`): its table and fitted exponents."""
    lines = [
        f"## Size sweep (trivial P1, k = {doc['k']}, one run per size, one BLAS thread)",
        "",
        "Whole-process seconds and in-process phases; ratio = bundledna / LaPy 1.7 (whole "
        "process), memory = peak RSS ratio.",
        "",
        "| mesh | V | wall s | LaPy s | ratio | memory | "
        + " | ".join(doc["phases"])
        + " | solves | peak MiB |",
        "|---|---:|---:|---:|---:|---:|" + "---:|" * (len(doc["phases"]) + 2),
    ]

    def f(x, fmt="{:.2f}"):
        return "—" if x is None else fmt.format(x)

    for r in doc["rows"]:
        if "error" in r:
            lines.append(f"| {r['kind']} | — | error: {r['error']} |")
            continue
        lines.append(
            f"| {r['kind']} | {r['vertices']} | {f(r['wall'])} | {f(r.get('lapy_wall'))} | "
            f"{f(r.get('ratio'), '{:.3f}')} | {f(r.get('rss_ratio'), '{:.2f}')} | "
            + " | ".join(f(r[p]) for p in doc["phases"])
            + f" | {f(r['solve_count'], '{}')} | {f(r['rss_mib'], '{:.0f}')} |"
        )
    lines += ["", "Fitted exponents (slope of log time against log vertices):", ""]
    names = ("wall", *doc["phases"], "lapy_wall")
    lines += ["| mesh | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    for kind, ex in doc["exponents"].items():
        lines.append(f"| {kind} | " + " | ".join(f(ex.get(n)) for n in names) + " |")
    return "\n".join(lines) + "\n"


def plots(out: Path, doc: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ft = doc.get("flat_torus", [])
    if ft:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for order in (1, 2, 3):
            r = [x for x in ft if x["order"] == order]
            if r:
                ax.loglog(
                    [x["wall"] for x in r], [x["max_rel_error"] for x in r], "o-", label=f"P{order}"
                )
                for x in r:
                    ax.annotate(
                        f"{x['n_dofs'] // 1000}k" if x["n_dofs"] >= 1000 else str(x["n_dofs"]),
                        (x["wall"], x["max_rel_error"]),
                        fontsize=7,
                        textcoords="offset points",
                        xytext=(3, 3),
                    )
        ax.set_xlabel("whole-process wall time [s]")
        ax.set_ylabel("max relative error, eigenvalues 1..19")
        ax.set_title("Flat torus 1 x 0.8, trivial bundle: accuracy per second")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "flat_torus_accuracy.png", dpi=120)
        plt.close(fig)
    sc = doc.get("scaling", [])
    if sc:
        fig, axs = plt.subplots(1, 2, figsize=(10, 4))
        for order in (1, 2, 3):
            r = [x for x in sc if x["order"] == order]
            if not r:
                continue
            n = [x["n_dofs"] for x in r]
            axs[0].loglog(n, [x["wall"] for x in r], "o-", label=f"P{order}")
            axs[1].loglog(n, [x["rss_mib"] for x in r], "o-", label=f"P{order}")
        axs[0].set_ylabel("whole-process wall time [s]")
        axs[1].set_ylabel("peak RSS [MiB]")
        for ax in axs:
            ax.set_xlabel("degrees of freedom")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend()
        fig.suptitle("Torus of revolution, trivial bundle, k = 50")
        fig.tight_layout()
        fig.savefig(out / "scaling.png", dpi=120)
        plt.close(fig)
