"""Benchmark driver: bundledna vs LaPy, solver variants, accuracy per second, growth with size.

Run ``python -m experiments.bench [--quick] [--reps N] [--out DIR]``. Every timed run is a
fresh ``python -m experiments.bench.worker`` subprocess with ``OPENBLAS_NUM_THREADS=1``
(also OMP/MKL); wall time is measured around the whole process and peak memory is that
process's own high-water mark (VmHWM, read by the worker), identically for both tools. LaPy
and bundledna runs alternate (their order swaps every repetition) and medians are reported,
with ratios only between runs of the same invocation.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from experiments.bench.meshes import SYNTHETIC, cache_mesh, synthetic
from experiments.data import MESHES

log = logging.getLogger("experiments.bench")

REPO = Path(__file__).resolve().parents[2]
K = 50


def compile_sources() -> None:
    """Byte-compile this repository's packages, once per benchmark run.

    pip byte-compiles what it installs (LaPy, numpy, scipy), but not an editable install,
    and with ``PYTHONDONTWRITEBYTECODE`` set nothing is cached either: every worker would
    then compile bundledna's modules again (65 ms of its start-up, measured). Compiled
    here, both tools start from bytecode, as they do once installed.
    """
    import compileall

    for pkg in ("descriptors", "retrieval", "experiments", "bundledna"):
        compileall.compile_dir(str(REPO / pkg), quiet=1)


def run_task(task: dict) -> dict:
    """Run one worker task in a fresh process; add whole-process wall time and peak RSS."""
    import tempfile

    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "experiments.bench.worker", json.dumps(task)]
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, env=env, cwd=REPO)
        # wait4 gives this child's own peak RSS (RUSAGE_CHILDREN would be a running maximum)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        out, err = fo.read(), fe.read()
    if p.returncode != 0:
        msg = err.decode(errors="replace").strip().splitlines()
        return {"error": msg[-1] if msg else f"exit {p.returncode}", "wall": wall}
    res = json.loads(out.decode().strip().splitlines()[-1])
    res["wall"] = wall
    # The worker's own VmHWM: the parent's ru_maxrss of a child is floored at the parent's RSS
    # at fork time on Linux (measured: every small run read exactly the driver's 440 MiB).
    res["rss_mib"] = res.get("hwm_mib") or ru.ru_maxrss / 1024.0  # ru_maxrss is in KiB
    return res


def memory_study(mesh: dict) -> dict:
    """Peak memory of LaPy trivial vs bundledna trivial vs all bundles without eigenvectors."""
    tasks = {
        "lapy": {"tool": "lapy", "mesh": mesh["path"], "k": K},
        "trivial": {"tool": "bundledna", "mesh": mesh["path"], "k": K, "bundles": "trivial"},
        "all_lean": {
            "tool": "bundledna",
            "mesh": mesh["path"],
            "k": K,
            "bundles": "all",
            "keep_eigenvectors": False,
        },
    }
    out = {"mesh": mesh["name"]}
    for name, t in tasks.items():
        r = run_task(t)
        out[f"{name}_wall"], out[f"{name}_rss"] = r.get("wall"), r.get("rss_mib")
        log.info(
            "memory %-10s %s: %s",
            name,
            mesh["name"],
            r.get("error") or f"{r['wall']:.2f} s, {r['rss_mib']:.0f} MiB",
        )
    return out


def rel_diff(a, b) -> float:
    """Max relative eigenvalue difference; a zero eigenvalue is compared on the scale of λ_max."""
    a, b = np.asarray(a), np.asarray(b)
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    scale = np.maximum(np.abs(a), 1e-8 * np.abs(a).max())
    big = np.abs(a) > 1e-8 * np.abs(a).max()
    d = np.abs(a - b)
    return float(
        max(
            np.max(d[big] / scale[big], initial=0.0), np.max(d[~big] / np.abs(a).max(), initial=0.0)
        )
    )


def median(rows: list[dict], key: str) -> float | None:
    vals = [r[key] for r in rows if r.get(key) is not None and "error" not in r]
    return float(np.median(vals)) if vals else None


def make_meshes(out: Path, sizes: list[int]) -> list[dict]:
    meshes = []
    for kind in SYNTHETIC:
        for n in sizes:
            V, F = synthetic(kind, n)
            path = cache_mesh(out / "meshes", f"{kind}_{n // 1000}k", V, F)
            meshes.append(
                {
                    "name": f"{kind} {n // 1000}k",
                    "kind": kind,
                    "size": n,
                    "path": str(path),
                    "nv": len(V),
                }
            )
    return meshes


def real_meshes(limit_vertices: int | None) -> list[dict]:
    if not MESHES.exists():
        log.info("no real meshes at %s; skipping them", MESHES)
        return []
    from descriptors.mesh.readers import read_mesh

    out = []
    for p in sorted(MESHES.iterdir()):
        if p.suffix not in (".obj", ".off"):
            continue
        V, F = read_mesh(p)
        if limit_vertices and len(V) > limit_vertices:
            continue
        out.append({"name": p.name, "kind": "real", "size": len(V), "path": str(p), "nv": len(V)})
    return out


def compare(
    mesh: dict, reps: int, all_bundles: bool, extra: dict | None = None, reps_all: int = 1
) -> dict:
    """LaPy vs bundledna trivial (and all bundles), alternating, ``reps`` times."""
    rows: dict[str, list] = {"lapy": [], "trivial": [], "all": []}
    tasks = {
        "lapy": {"tool": "lapy", "mesh": mesh["path"], "k": K},
        "trivial": {
            "tool": "bundledna",
            "mesh": mesh["path"],
            "k": K,
            "bundles": "trivial",
            **(extra or {}),
        },
    }
    if all_bundles:
        tasks["all"] = {
            "tool": "bundledna",
            "mesh": mesh["path"],
            "k": K,
            "bundles": "all",
            **(extra or {}),
        }
    for r in range(reps):
        names = list(tasks)
        if r % 2:
            names = names[::-1]
        for name in names:
            if name == "all" and r >= reps_all:
                continue
            res = run_task(tasks[name])
            rows[name].append(res)
            log.info(
                "%-18s %-8s rep %d: %s",
                mesh["name"],
                name,
                r,
                res.get("error") or f"{res['wall']:.2f} s, {res['rss_mib']:.0f} MiB",
            )
    entry = {"mesh": mesh["name"], "kind": mesh["kind"], "vertices": mesh["nv"], "runs": rows}
    for name in tasks:
        entry[f"{name}_wall"] = median(rows[name], "wall")
        entry[f"{name}_rss"] = median(rows[name], "rss_mib")
    ok = [r for r in rows["trivial"] if "error" not in r]
    okl = [r for r in rows["lapy"] if "error" not in r]
    if ok and okl:
        entry["eig_rel_diff"] = rel_diff(okl[0]["eigenvalues"][0], ok[0]["eigenvalues"][0])
        entry["max_residual"] = ok[0]["max_residual"]
        entry["beta"] = ok[0]["beta"]
        entry["solves_trivial"] = ok[0]["solves"]
    oka = [r for r in rows["all"] if "error" not in r]
    if oka:
        entry["n_bundles"] = len(oka[0]["chis"])
        entry["all_max_residual"] = oka[0]["max_residual"]
    if entry.get("lapy_wall") and entry.get("trivial_wall"):
        entry["ratio_trivial"] = entry["trivial_wall"] / entry["lapy_wall"]
    if entry.get("lapy_wall") and entry.get("all_wall"):
        entry["ratio_all"] = entry["all_wall"] / entry["lapy_wall"]
        entry["ratio_all_rss"] = entry["all_rss"] / entry["lapy_rss"]
    return entry


def variants(mesh: dict, reps: int) -> list[dict]:
    """Solver variants on one nontrivial bundle (whole process, medians)."""
    chi = "1" + "0" * 3
    base = {"tool": "bundledna", "mesh": mesh["path"], "k": K, "bundles": chi}
    cases = [
        ("ARPACK shift-invert (eigsh, ncv=2k+1)", {"method": "arpack"}),
        ("block Krylov-Schur b=8, ncv=2k+8b (default)", {"method": "block", "block": 8}),
        ("block Krylov-Schur b=8, ncv=2k+4b", {"method": "block", "block": 8, "ncv": 132}),
        ("block Krylov-Schur b=16, ncv=2k+8b", {"method": "block", "block": 16, "ncv": 228}),
    ]
    out = []
    rows = {name: [] for name, _ in cases}
    ref = None
    for r in range(reps):
        for name, opts in cases:
            res = run_task({**base, **opts})
            rows[name].append(res)
            log.info(
                "variant %-42s rep %d: %s", name, r, res.get("error") or f"{res['wall']:.2f} s"
            )
    for name, _ in cases:
        ok = [x for x in rows[name] if "error" not in x]
        e = {
            "variant": name,
            "wall": median(ok, "wall"),
            "solve": median(ok, "t_solve"),
            "rss": median(ok, "rss_mib"),
            "solves": ok[0]["solves"] if ok else None,
            "max_residual": ok[0]["max_residual"] if ok else None,
        }
        if ok and ref is None:
            ref = ok[0]["eigenvalues"][0]
        if ok:
            e["eig_rel_diff_vs_arpack"] = rel_diff(ref, ok[0]["eigenvalues"][0])
        out.append(e)
    return out


def flat_torus_study(out: Path, quick: bool) -> list[dict]:
    """Error of the first 20 trivial eigenvalues vs analytic, against whole-process time."""
    from descriptors.surfaces.shapes import flat_torus, flat_torus_eigenvalues

    a, b = 1.0, 0.8
    exact = flat_torus_eigenvalues(a, b, (0, 0), 20)
    grids = {1: [40, 80, 160, 320], 2: [10, 20, 40, 80, 160], 3: [6, 12, 24, 48, 96]}
    if quick:
        grids = {1: [40, 80], 2: [10, 20], 3: [6, 12]}
    rows = []
    for order, nxs in grids.items():
        for nx in nxs:
            ny = max(3, int(round(nx * b / a)))
            V, F, L = flat_torus(a, b, nx, ny)
            path = out / "meshes" / f"flat_{nx}x{ny}.npz"
            path.parent.mkdir(parents=True, exist_ok=True)
            np.savez(path, V=V, F=F, L=L)
            res = run_task(
                {
                    "tool": "bundledna",
                    "mesh": str(path),
                    "k": 20,
                    "order": order,
                    "bundles": "trivial",
                }
            )
            if "error" in res:
                log.warning("flat torus P%d %d: %s", order, nx, res["error"])
                continue
            lam = np.asarray(res["eigenvalues"][0])
            err = float(np.max(np.abs(lam[1:] - exact[1:]) / exact[1:]))
            rows.append(
                {
                    "order": order,
                    "nx": nx,
                    "ny": ny,
                    "n_dofs": res["n_dofs"],
                    "wall": res["wall"],
                    "t_solve": res["t_solve"],
                    "t_setup": res["t_setup"],
                    "max_rel_error": err,
                }
            )
            log.info(
                "flat torus P%d %dx%d (%d dofs): err %.2e in %.2f s",
                order,
                nx,
                ny,
                res["n_dofs"],
                err,
                res["wall"],
            )
    return rows


def scaling_study(out: Path, quick: bool) -> list[dict]:
    """Time and memory against DOFs for P1, P2, P3 (torus of revolution, trivial, k=50)."""
    dof_targets = [10_000, 25_000, 50_000, 100_000]
    if quick:
        dof_targets = [5_000, 10_000]
    per_vertex = {1: 1, 2: 4, 3: 9}  # dofs per vertex on a closed triangle mesh
    rows = []
    for order in (1, 2, 3):
        for d in dof_targets:
            nv = d // per_vertex[order]
            V, F = synthetic("torus", nv)
            path = cache_mesh(out / "meshes", f"scal_torus_{nv}", V, F)
            res = run_task(
                {
                    "tool": "bundledna",
                    "mesh": str(path),
                    "k": K,
                    "order": order,
                    "bundles": "trivial",
                }
            )
            if "error" in res:
                log.warning("scaling P%d %d: %s", order, d, res["error"])
                continue
            rows.append(
                {
                    "order": order,
                    "n_dofs": res["n_dofs"],
                    "wall": res["wall"],
                    "t_solve": res["t_solve"],
                    "t_setup": res["t_setup"],
                    "rss_mib": res["rss_mib"],
                }
            )
            log.info(
                "scaling P%d %d dofs: %.2f s %.0f MiB",
                order,
                res["n_dofs"],
                res["wall"],
                res["rss_mib"],
            )
    return rows


def fit_exponent(x, y) -> float | None:
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2:
        return None
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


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


def _f(x, fmt="{:.2f}") -> str:
    return "—" if x is None else fmt.format(x)


def markdown(doc: dict) -> str:
    L = [
        f"# bundledna vs LaPy {doc['lapy_version']} — k = {K}, consistent mass, CHOLMOD",
        "",
        f"Whole-process wall time and peak RSS, fresh subprocess per run, "
        f"OPENBLAS_NUM_THREADS=1, median of {doc['reps']} alternating repetitions "
        f"(all bundles: {doc.get('reps_all', 1)}; largest size: "
        f"{doc.get('reps_largest', 1)}; real meshes: {doc['reps_real']}, trivial only). "
        f"Machine: {os.cpu_count()} cores. "
        f"Run took {doc['duration_s'] / 60:.1f} min. Command: `{doc['command']}`.",
        "",
    ]
    if doc.get("targets"):
        from experiments.bench.targets import markdown as targets_markdown

        L += [targets_markdown(doc["targets"]), "## Sizes and real meshes", ""]
    L += [
        "| mesh | V | β | LaPy s | ours trivial s | ratio | LaPy MiB | ours MiB | "
        "max rel Δλ | all bundles s (n) | all / LaPy | all MiB / LaPy |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for e in doc["compare"]:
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.bench", description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes, 1 repetition")
    ap.add_argument("--reps", type=int, default=None, help="repetitions (default 3; quick 1)")
    ap.add_argument("--out", default=str(REPO / "bench"), help="output folder")
    ap.add_argument(
        "--no-real",
        action="store_true",
        help="skip the real meshes (data/meshes or $BUNDLEDNA_MESHES)",
    )
    ap.add_argument(
        "--reps-largest",
        type=int,
        default=1,
        help="repetitions at the largest size (default 1, time budget)",
    )
    ap.add_argument(
        "--reps-all",
        type=int,
        default=1,
        help="repetitions of the all-bundles runs (default 1: they are long)",
    )
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", stream=sys.stderr)
    t_start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    compile_sources()
    reps = args.reps or (1 if args.quick else 3)
    # the target sizes first, so that a partial run already has the headline figures
    sizes = [10_000, 5_000] if args.quick else [100_000, 200_000, 50_000, 10_000]
    big = sizes[0]
    from importlib.metadata import version

    doc: dict = {
        "lapy_version": version("lapy"),
        "reps": reps,
        "reps_real": 1,
        "command": "python -m experiments.bench" + (" --quick" if args.quick else ""),
        "k": K,
        "compare": [],
        "reps_all": args.reps_all,
        "reps_largest": args.reps_largest,
    }
    if not args.quick:
        # the eigensolver targets first, so that a partial run already has them
        from experiments.bench.targets import run_targets

        doc["targets"] = run_targets(out, reps)
        (out / "results.json").write_text(json.dumps(doc, indent=1, default=float))
    meshes = make_meshes(out, sizes)

    def save():
        doc["duration_s"] = time.perf_counter() - t_start
        (out / "results.json").write_text(json.dumps(doc, indent=1))
        (out / "results.md").write_text(markdown(doc))

    for m in sorted(meshes, key=lambda m: (sizes.index(m["size"]), SYNTHETIC.index(m["kind"]))):
        all_b = m["size"] in sizes[:2] and (
            m["kind"] == "genus2" or (m["kind"] == "torus" and m["size"] == big)
        )
        r = reps if m["size"] != max(sizes) else min(reps, args.reps_largest)
        doc["compare"].append(compare(m, r, all_b, reps_all=args.reps_all))
        save()
    g = next(m for m in meshes if m["kind"] == "genus2" and m["size"] == big)
    # parallel bundles (forked worker processes) on the target mesh
    gp = next(
        m for m in meshes if m["kind"] == "genus2" and m["size"] == sizes[-1 if args.quick else 2]
    )
    pr = [
        run_task({"tool": "bundledna", "mesh": gp["path"], "k": K, "bundles": "all", "workers": 2})
        for _ in range(args.reps_all)
    ]
    ge = next(e for e in doc["compare"] if e["mesh"] == gp["name"])
    for r in pr:
        r["worker_rss"] = max(r["worker_hwm_mib"]) if r.get("worker_hwm_mib") else None
    doc["parallel"] = {
        "mesh": gp["name"],
        "wall": median(pr, "wall"),
        "rss": median(pr, "rss_mib"),
        "worker_rss": median(pr, "worker_rss"),
    }
    if doc["parallel"]["wall"] and ge.get("lapy_wall"):
        doc["parallel"]["ratio"] = doc["parallel"]["wall"] / ge["lapy_wall"]
    save()
    gw = next(
        m for m in meshes if m["kind"] == "genus2" and m["size"] == sizes[-1 if args.quick else 2]
    )
    w = run_task(
        {"tool": "bundledna", "mesh": gw["path"], "k": K, "bundles": "0000,1000", "warm": True}
    )
    doc["warm"] = {
        "mesh": gw["name"],
        **{
            k: w.get(k)
            for k in ("t_cold", "t_warm", "warm_diff", "solves_cold", "solves_warm", "error")
        },
    }
    doc["variants_mesh"] = g["name"]
    doc["variants"] = variants(g, 1)
    save()
    doc["memory"] = memory_study(
        next(m for m in meshes if m["kind"] == "genus2" and m["size"] == max(sizes))
    )
    save()
    g200 = next(m for m in meshes if m["kind"] == "genus2" and m["size"] == max(sizes))
    doc["assembly"] = []
    for order in (1, 2, 3):
        a = run_task({"tool": "assembly", "mesh": g200["path"], "order": order})
        doc["assembly"].append(
            {
                "order": order,
                **{
                    k: a.get(k)
                    for k in ("n_dofs", "nnz", "t_topology", "t_discretize", "rss_mib", "error")
                },
            }
        )
    save()
    doc["flat_torus"] = flat_torus_study(out, args.quick)
    save()
    doc["scaling"] = scaling_study(out, args.quick)
    doc["scaling_exponents"] = {}
    for order in (1, 2, 3):
        r = [x for x in doc["scaling"] if x["order"] == order]
        if len(r) >= 2:
            n = [x["n_dofs"] for x in r]
            doc["scaling_exponents"][order] = {
                "range": f"{min(n)}–{max(n)}",
                "time": fit_exponent(n, [x["wall"] for x in r]),
                "memory": fit_exponent(n, [x["rss_mib"] for x in r]),
            }
    save()
    if not args.no_real:
        # real meshes last, one repetition, trivial bundle only (time budget)
        for m in real_meshes(None):
            doc["compare"].append(compare(m, 1, all_bundles=False))
            save()
    doc["duration_s"] = time.perf_counter() - t_start
    for e in doc["compare"]:
        for rows in e["runs"].values():
            for r in rows:
                r.pop("eigenvalues", None)
    (out / "results.json").write_text(json.dumps(doc, indent=1))
    (out / "results.md").write_text(markdown(doc))
    plots(out, doc)
    sys.stderr.write(markdown(doc))
    return 0
