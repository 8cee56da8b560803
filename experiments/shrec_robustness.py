"""Robustness benchmark on the real meshes, after the SHREC 2010 robust-retrieval protocol.

Dataset (:mod:`experiments.shrec_dataset`)
------------------------------------------
Each base shape is one of the real meshes of ``data/meshes`` (:data:`FULL`: every mesh with
β ≥ 1 that is affordable, and genus-0 distractors), oriented consistently and decimated to about
``target_vertices`` vertices when larger. Every transformation of
:mod:`experiments.transforms` is applied to it at every strength, with a generator seeded by
``(seed, base, transformation, strength)``. A transformation that fails is recorded and
skipped; so is a shape the index cannot take.

Protocol
--------
The class of a shape is its base. The queries are the transformed shapes; the database is every
shape (the bases included), and a query's relevant set is its base and the other transformed
versions of it (leave-one-out, :func:`retrieval.evaluate.evaluate_rankings`).

Descriptors
-----------
``baseline`` (libigl cotangent Laplacian), ``trivial``, ``pooled``, ``ranked`` (multi-bundle,
from one index built with ``descriptor="multi"``: all 2^β bundles for β ≤ 6, the lowest-8
bundles beyond), and ``hks``: the area-averaged heat kernel signature, i.e. the heat trace
``Σ_{i=1..k} e^{-t λ_i}`` of the area-normalized trivial eigenvalues (λ_0 dropped) at
``HKS_TIMES`` log-spaced times from ``4 ln 10 / (4π k)`` to ``4 ln 10 / (4π)`` (the
Sun–Ovsjanikov–Guibas range for Weyl-law eigenvalues ``λ_i ≈ 4π i`` of a unit-area surface; fixed
times, the same for every shape). ``hks-bundle``: that heat trace followed, for β ≥ 1, by the
mean heat trace of the nontrivial bundles the index solved (first k eigenvalues each, λ_0
kept: it is positive); like the pooled form, it does not depend on the choice of generators
(all in :mod:`experiments.retrieval_descriptors`). Each descriptor gets its own k ∈ K_GRID and
distance by the studies' 2-fold cross-validation over the queries
(:func:`experiments.retrieval_protocol.cross_validated`), and 95 % bootstrap intervals over the
queries (per transformation; :mod:`experiments.shrec_evaluation`).

Ranking rules (queries whose β changed)
---------------------------------------
``beta``: the β rule of :class:`retrieval.search.ShapeIndex` (same-β shapes first). A query
whose β differs from its base's (holes, topology) then sees shapes of its new β first, none of
them of its class. ``tolerant`` (:func:`experiments.retrieval_protocol.tolerant_distances`): one
ranking of all shapes by a per-value (RMS) distance, over the full descriptors for a shape of
the query's β and over the trivial blocks otherwise. Neither rule looks at labels. Both are
evaluated on every query, and the table separates the queries whose β changed.

Table and figure: :mod:`experiments.figures_shrec`.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.data import MESHES
from experiments.figures_shrec import markdown, plot
from experiments.outputs import write_json
from experiments.retrieval_descriptors import HKS_TIMES, baseline_spectra
from experiments.retrieval_protocol import DISTANCES, K_GRID, RULES
from experiments.shrec_dataset import FULL, QUICK, Config, write_dataset
from experiments.shrec_evaluation import (
    MAIN_RULE,
    MEASURES,
    candidates,
    evaluate,
    rule_effect,
    scale_invariance,
    summarize,
)
from retrieval import IndexParams, build_index
from retrieval.store import IndexStore


def run_benchmark(
    out: str | os.PathLike,
    config: Config,
    jobs: int = 1,
    seed: int = 0,
    meshes: Path = MESHES,
    progress=None,
) -> dict:
    """Build the dataset, index it, evaluate; write ``robustness.{csv,json,md,png}``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    manifest, records, transform_failures = write_dataset(
        out / "dataset", config, seed=seed, meshes=meshes, progress=say
    )
    t_data = time.perf_counter() - t0
    params = IndexParams(
        descriptor="multi", k=config.k_max, max_beta=config.max_beta, lowest=config.lowest
    )
    t1 = time.perf_counter()
    summary = build_index(
        manifest,
        out / "index",
        params,
        jobs=jobs,
        progress=lambda d, n, r: say(f"robustness: indexed {d}/{n}") if d % 25 == 0 else None,
    )
    t_index = time.perf_counter() - t1
    shapes, spectra, _ = IndexStore(out / "index").read()
    shapes = shapes.reset_index(drop=True)
    meta = shapes[["id", "label", "beta", "form", "path", "vertices"]].merge(
        records[["id", "transformation", "strength"]], on="id", how="left"
    )
    base_beta = meta[meta["transformation"] == "base"].set_index("label")["beta"]
    keep = meta["label"].isin(base_beta.index).to_numpy()  # a class needs its base
    shapes, meta = shapes[keep].reset_index(drop=True), meta[keep].reset_index(drop=True)
    meta["base_beta"] = meta["label"].map(base_beta).astype(np.int64)
    say(f"robustness: baseline spectra of {len(shapes)} shapes")
    t2 = time.perf_counter()
    base = baseline_spectra(list(shapes["path"]), config.k_max, jobs=jobs)
    t_base = time.perf_counter() - t2
    kgrid = [k for k in K_GRID if k <= config.k_max]
    t3 = time.perf_counter()
    cands = candidates(shapes, spectra, base, kgrid)
    say("robustness: cross-validating and ranking")
    per_query, selected = evaluate(meta, cands, seed=seed)
    invariance = scale_invariance(meta, cands, kgrid[-1])
    table, diffs = summarize(per_query, seed=seed)
    effect = rule_effect(per_query, seed=seed)
    t_eval = time.perf_counter() - t3
    # the shape is named by label, transformation and strength (its file: DIR/dataset)
    per_query.drop(columns=["id"]).to_csv(out / "robustness.csv", index=False, float_format="%.4g")
    per_strength = (
        per_query.groupby(["rule", "transformation", "strength", "descriptor"], sort=False)[
            list(MEASURES)
        ]
        .mean()
        .reset_index()
        .to_dict("records")
    )
    transformations = [t for t in config.transforms if (meta["transformation"] == t).any()]
    forms = meta.groupby("label")["form"].agg(lambda s: sorted(set(s))).to_dict()
    doc = {
        "bases": int(meta["label"].nunique()),
        "shapes": int(len(meta)),
        "queries": int((meta["transformation"] != "base").sum()),
        "rules": [MAIN_RULE, *(r for r in RULES if r != MAIN_RULE)],
        "main_rule": MAIN_RULE,
        "transformations": transformations,
        "table": table,
        "differences": diffs,
        "rule_effect": effect,
        "per_strength": per_strength,
        "per_base": per_query.groupby(["rule", "label", "descriptor"], sort=False)[list(MEASURES)]
        .mean()
        .reset_index()
        .to_dict("records"),
        "scale_max_rel_diff": invariance,
        "isometry_edge_stretch": _stretch(records),
        "selected": selected,
        "base_set": [
            {
                "label": lab,
                "beta": int(base_beta[lab]),
                "vertices": int(
                    meta[(meta["label"] == lab) & (meta["transformation"] == "base")][
                        "vertices"
                    ].iloc[0]
                ),
                "forms": forms[lab],
            }
            for lab in base_beta.index
        ],
        "beta_of_queries": {
            t: {
                "changed": int(
                    ((meta["transformation"] == t) & (meta["beta"] != meta["base_beta"])).sum()
                ),
                "total": int((meta["transformation"] == t).sum()),
            }
            for t in transformations
        },
        "transform_failures": transform_failures,
        "index_failures": summary.as_dict().get("failures", []),
        "seconds": {
            "dataset": t_data,
            "index": t_index,
            "baseline": t_base,
            "evaluation": t_eval,
            "total": time.perf_counter() - t0,
        },
        "files": {
            "csv": "robustness.csv",
            "md": "robustness.md",
            "png": "robustness.png",
            "json": "robustness.json",
        },
    }
    (out / "robustness.md").write_text(markdown(doc), encoding="utf-8")
    plot(doc, out / "robustness.png")
    config_doc = asdict(config)
    write_json(
        out / "robustness.json",
        doc,
        {
            "config": config_doc,
            "k_grid": kgrid,
            "distances": list(DISTANCES),
            "hks_times": HKS_TIMES,
            "cv": "2-fold over the queries, class-stratified",
            "bootstrap": "2000 resamples of the queries",
            "seed": seed,
            "jobs": jobs,
            "index_params": params.as_dict(),
        },
    )
    return doc


def _stretch(records: pd.DataFrame) -> dict:
    """Median and largest (over bases) edge stretch of the bending at each strength."""
    if "edge_stretch" not in records:
        return {}
    g = records.dropna(subset=["edge_stretch"]).groupby("strength")["edge_stretch"]
    return {str(s): {"median": float(v.median()), "max": float(v.max())} for s, v in g}


def main(
    out: str | os.PathLike,
    quick: bool = False,
    jobs: int = 1,
    seed: int = 0,
    config: Config | None = None,
) -> dict:
    """``bundledna experiment robustness``: the full benchmark or its ``--quick`` version."""

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    config = config or (QUICK if quick else FULL)
    doc = run_benchmark(out, config, jobs=jobs, seed=seed, progress=progress)
    for row in doc["table"]:
        if row["queries"] == "all":
            progress(
                f"robustness ({row['rule']} rule): {row['descriptor']:8s} "
                f"mAP {row['mAP']:.3f} [{row['mAP_lo']:.3f}, {row['mAP_hi']:.3f}]  "
                f"NN {row['NN']:.3f}"
            )
    progress(f"robustness: {doc['seconds']['total']:.0f} s")
    return doc
