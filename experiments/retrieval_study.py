"""Retrieval study: libigl cotangent baseline vs trivial-bundle vs multi-bundle Shape-DNA.

Descriptors (:mod:`experiments.retrieval_descriptors`)
------------------------------------------------------
``baseline``
    Classic Shape-DNA computed independently of our FEM: ``-igl.cotmatrix`` and
    ``igl.massmatrix(FULL)``, ``scipy.sparse.linalg.eigsh`` in shift-invert mode; λ_1..λ_k · area.
``trivial``
    Our trivial-bundle Shape-DNA (P1), from the retrieval index.
``pooled``, ``ranked``
    The basis-invariant multi-bundle descriptors, from the same index.

The index is built once with the retrieval package (``descriptor="multi"``, all bundles, the
largest k of the grid); descriptors for smaller k are cut from its stored spectra.

Fair comparison (:mod:`experiments.retrieval_protocol`)
-------------------------------------------------------
Each descriptor gets its own k ∈ K_GRID and distance (Euclidean or log) by 2-fold
cross-validation over the queries: the queries are split in two class-stratified folds; the
(k, distance) with the best mAP on one fold ranks the queries of the other fold. The per-query
measures of both folds are pooled, and 95 % confidence intervals come from a bootstrap over the
queries (2000 resamples); the difference multi − trivial is bootstrapped paired (same queries).

Ranking: every descriptor ranks shapes with the β rule of :class:`retrieval.search.ShapeIndex`
(same-β shapes first, then the others by the trivial block), so that knowing β, which every
mesh gives for free, helps all descriptors alike and the comparison is about the spectra.

Table and figure: :mod:`experiments.figures_retrieval`.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.data import MESHES
from experiments.datasets import write_dataset, write_shared_dataset
from experiments.figures_retrieval import markdown, plot_study
from experiments.outputs import write_json
from experiments.retrieval_descriptors import baseline_spectra, descriptors_from_index
from experiments.retrieval_protocol import (
    DISTANCES,
    K_GRID,
    N_BOOT,
    bootstrap_ci,
    cross_validated,
)
from retrieval import IndexParams, build_index
from retrieval.evaluate import METRIC_NAMES, RECALL_LEVELS
from retrieval.store import IndexStore

log = logging.getLogger(__name__)

DESCRIPTORS = ("baseline", "trivial", "pooled", "ranked")


def run_study(
    manifest: str | os.PathLike,
    out: str | os.PathLike,
    k_max: int = 30,
    jobs: int = 2,
    seed: int = 0,
    name: str = "generated",
    max_beta: int = 6,
    progress=None,
) -> dict:
    """Index a dataset, compute the baseline, evaluate the four descriptors; write the outputs.

    Returns
    -------
    dict
        The summary document (also written as ``<name>_retrieval.json``).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda msg: None)
    kgrid = [k for k in K_GRID if k <= k_max]
    params = IndexParams(descriptor="multi", k=k_max, max_beta=max_beta)
    t0 = time.perf_counter()
    summary = build_index(
        manifest,
        out / f"{name}_index",
        params,
        jobs=jobs,
        progress=lambda d, n, r: say(f"retrieval {name}: indexed {d}/{n}"),
    )
    t_index = time.perf_counter() - t0
    if summary.failed:
        log.warning("%d shapes failed to index: %s", summary.failed, summary.failures[:3])
    shapes, spectra, _ = IndexStore(out / f"{name}_index").read()
    shapes = shapes[shapes["form"] == "pooled"].reset_index(drop=True)
    labels = [str(x) for x in shapes["label"]]
    beta = shapes["beta"].to_numpy(dtype=np.int64)
    say(f"retrieval {name}: baseline spectra of {len(shapes)} shapes")
    t1 = time.perf_counter()
    base = baseline_spectra(list(shapes["path"]), k_max, jobs=jobs)
    t_base = time.perf_counter() - t1
    ours = {k: descriptors_from_index(shapes, spectra, k) for k in kgrid}
    candidates = {d: {} for d in DESCRIPTORS}
    for k in kgrid:
        for m in DISTANCES:
            candidates["baseline"][(k, m)] = [lam[1 : k + 1] * area for lam, area in base]
            for d in ("trivial", "pooled", "ranked"):
                candidates[d][(k, m)] = ours[k][d]
    results = {}
    for d in DESCRIPTORS:
        say(f"retrieval {name}: cross-validating {d}")
        results[d] = cross_validated(candidates[d], beta, labels, seed=seed)
    table, pr = [], {}
    for d in DESCRIPTORS:
        pq = results[d]["per_query"]
        row = {"descriptor": d}
        for m in METRIC_NAMES:
            mean, lo, hi = bootstrap_ci(pq[m].to_numpy(), seed=seed)
            row[m] = mean
            row[f"{m}_lo"] = lo
            row[f"{m}_hi"] = hi
        sel = results[d]["selected"]
        row["selected"] = "; ".join(f"k={v['k']} {v['metric']}" for v in sel.values())
        table.append(row)
        pr[d] = results[d]["curves"].mean(axis=0)
    diffs = {}
    for a, b in (("pooled", "trivial"), ("ranked", "trivial"), ("trivial", "baseline")):
        da = results[a]["per_query"]["mAP"].to_numpy() - results[b]["per_query"]["mAP"].to_numpy()
        mean, lo, hi = bootstrap_ci(da, seed=seed)
        diffs[f"{a}-{b}"] = {"mAP_diff": mean, "lo": lo, "hi": hi}
    # baseline vs ours on the same meshes: they discretize the same operator
    rel = []
    for (lam, area), t in zip(base, ours[kgrid[-1]]["trivial"], strict=False):
        rel.append(float(np.max(np.abs(lam[1 : kgrid[-1] + 1] * area - t) / np.abs(t))))
    df = pd.DataFrame(table)
    df.to_csv(out / f"{name}_retrieval.csv", index=False)
    (out / f"{name}_retrieval.md").write_text(markdown(table), encoding="utf-8")
    per_query = pd.concat([results[d]["per_query"].assign(descriptor=d) for d in DESCRIPTORS])
    per_query.to_csv(out / f"{name}_per_query.csv", index=False)
    per_class = {
        d: {
            str(k): float(v)
            for k, v in results[d]["per_query"].groupby("label")["mAP"].mean().items()
        }
        for d in DESCRIPTORS
    }
    plot_study(df, pr, out / f"{name}_retrieval.png", name, len(shapes), len(set(labels)))
    doc = {
        "dataset": str(manifest),
        "name": name,
        "shapes": len(shapes),
        "classes": len(set(labels)),
        "queries": int(len(results["trivial"]["per_query"])),
        "table": table,
        "differences": diffs,
        "per_class_mAP": per_class,
        "grid_mAP": {d: results[d]["grid"] for d in DESCRIPTORS},
        "selected": {d: results[d]["selected"] for d in DESCRIPTORS},
        "precision_recall": {
            "recall": RECALL_LEVELS.tolist(),
            **{d: pr[d].tolist() for d in DESCRIPTORS},
        },
        "baseline_vs_trivial_max_rel_diff": float(np.max(rel)),
        "seconds": {"index": t_index, "baseline": t_base, "total": time.perf_counter() - t0},
        "index": summary.as_dict(),
        "files": {
            "png": f"{name}_retrieval.png",
            "csv": f"{name}_retrieval.csv",
            "md": f"{name}_retrieval.md",
            "per_query": f"{name}_per_query.csv",
        },
    }
    write_json(
        out / f"{name}_retrieval.json",
        doc,
        {
            "k_grid": kgrid,
            "distances": list(DISTANCES),
            "cv": "2-fold, class-stratified",
            "bootstrap": N_BOOT,
            "seed": seed,
            "jobs": jobs,
            "ranking": "beta rule",
            "index_params": params.as_dict(),
        },
    )
    return doc


def main(
    out: str | os.PathLike, quick: bool = False, jobs: int = 2, seed: int = 0, shared: bool = True
) -> dict:
    """The retrieval study on the generated dataset, and on the real meshes when present."""
    out = Path(out)

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    manifest = write_dataset(out / "dataset", quick=quick, seed=seed)
    docs = {
        "generated": run_study(
            manifest,
            out,
            k_max=20 if quick else 30,
            jobs=jobs,
            seed=seed,
            name="generated",
            progress=progress,
        )
    }
    if shared and not quick and MESHES.is_dir():
        m2 = write_shared_dataset(out / "shared_dataset", seed=seed)
        if m2 is not None:
            docs["shared"] = run_study(
                m2, out, k_max=30, jobs=jobs, seed=seed, name="shared", progress=progress
            )
    for name, doc in docs.items():
        for row in doc["table"]:
            progress(
                f"retrieval {name}: {row['descriptor']:8s} mAP {row['mAP']:.3f} "
                f"[{row['mAP_lo']:.3f}, {row['mAP_hi']:.3f}]  NN {row['NN']:.3f}  "
                f"({row['selected']})"
            )
    return docs
