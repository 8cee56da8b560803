"""Benchmark driver: bundledna vs LaPy, solver variants, accuracy per second, growth with size.

Run ``python -m experiments.bench [--quick] [--reps N] [--out DIR] [--only PART]``; with
``--only scorecard``, ``--only targets``, ``--only solid`` or ``--only sweep`` that part alone
runs and replaces its section of an existing results file. Every timed run is a fresh
``python -m experiments.bench.worker`` subprocess with ``OPENBLAS_NUM_THREADS=1``
(also OMP/MKL); wall time is measured around the whole process and peak memory is that
process's own high-water mark (VmHWM, read by the worker), identically for both tools. LaPy
and bundledna runs alternate (their order swaps every repetition) and medians are reported,
with ratios only between runs of the same invocation.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from importlib.metadata import version
from pathlib import Path

from experiments.bench.figures import markdown, plots
from experiments.bench.meshes import SYNTHETIC
from experiments.bench.runner import REPO, K, compile_sources, median, run_task
from experiments.bench.scorecard import run_scorecard
from experiments.bench.solid import run_solid
from experiments.bench.studies import (
    compare,
    fit_exponent,
    flat_torus_study,
    make_meshes,
    memory_study,
    real_meshes,
    scaling_study,
    variants,
)
from experiments.bench.sweep import plot_sweep, run_sweep
from experiments.bench.targets import run_targets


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
    ap.add_argument(
        "--only",
        choices=("scorecard", "targets", "solid", "sweep"),
        default=None,
        help="run this part alone (the speed targets' scorecard, the eigensolver targets, the "
        "solid row or the size sweep)",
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
    if args.only:
        return _only(args.only, out, reps, doc, t_start)
    if not args.quick:
        # the speed targets first, so that a partial run already has them
        doc["scorecard"] = run_scorecard(out, reps)
        (out / "results.json").write_text(json.dumps(doc, indent=1, default=float))
        doc["targets"] = run_targets(out, reps)
        (out / "results.json").write_text(json.dumps(doc, indent=1, default=float))
        doc["solid"] = run_solid(out, reps)
        (out / "results.json").write_text(json.dumps(doc, indent=1, default=float))
        doc["sweep"] = run_sweep(out)
        plot_sweep(doc["sweep"], out / "sweep.png")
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


def _only(part: str, out: Path, reps: int, doc: dict, t_start: float) -> int:
    """Run one part and put it into the results file, keeping what an earlier run wrote."""
    path = out / "results.json"
    if path.exists():
        doc = json.loads(path.read_text())
    if part == "scorecard":
        doc[part] = run_scorecard(out, reps)
    elif part == "targets":
        doc[part] = run_targets(out, reps)
    elif part == "solid":
        doc[part] = run_solid(out, reps)
    else:
        doc[part] = run_sweep(out)
        plot_sweep(doc[part], out / "sweep.png")
    doc.setdefault("duration_s", time.perf_counter() - t_start)
    path.write_text(json.dumps(doc, indent=1, default=float))
    (out / "results.md").write_text(markdown(doc))
    sys.stderr.write(markdown(doc))
    return 0
