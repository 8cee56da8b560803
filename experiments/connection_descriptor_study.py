"""Connection Shape-DNA against classic Shape-DNA: retrieval and robustness, with intervals.

The descriptor (:mod:`descriptors.signatures.connection_dna`) adds to the trivial spectrum the
spectra of the tangent bundle TM and of the bundles L_1, L_2 of degrees 1 and 2 with constant
curvature; on β ≥ 1 it keeps the TM block only, the L blocks there having no canonical flat
part. Its variants (:mod:`experiments.connection_descriptors`) are compared with classic
Shape-DNA on

(a) retrieval: the genus-0 generated dataset (:mod:`experiments.genus0_dataset`, deformed
    spheres), the generated dataset of the retrieval study (genus 1–3,
    :mod:`experiments.datasets`) and the real-mesh classes of the retrieval study
    (:func:`experiments.datasets.write_shared_dataset`), under the retrieval study's protocol
    (β rule; every variant gets its own k and distance by 2-fold cross-validation; 95 %
    bootstrap intervals over the queries; differences paired on the same queries);
(b) the robustness benchmark (:mod:`experiments.shrec_robustness`'s dataset and protocol: the
    transformed real meshes are the queries, both ranking rules, the tolerant one the main),
    over all queries and over the queries of the genus-0 bases, and the stability of every
    block (:func:`experiments.connection_study_result.block_stability`).

The two generated datasets are also scored without their ``noise`` members
(:func:`without_variant`): the tangent block moves under mesh-scale noise as far as two
different shapes are apart, and the subsets say what the blocks give on clean geometry.

Table and figure: :mod:`experiments.figures_connection`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from experiments import genus0_dataset
from experiments.connection_descriptors import VARIANTS, candidates, spectra_of_files, variant
from experiments.connection_study_result import block_stability, retrieval_rows, verdict
from experiments.data import MESHES
from experiments.datasets import write_dataset, write_shared_dataset
from experiments.figures_connection import markdown, plot
from experiments.outputs import write_json
from experiments.retrieval_protocol import DISTANCES, K_GRID, N_BOOT, cross_validated
from experiments.shrec_dataset import FULL, QUICK, Config
from experiments.shrec_dataset import write_dataset as write_robustness_dataset
from experiments.shrec_evaluation import MAIN_RULE, evaluate, summarize
from retrieval.dataset import load_dataset

DIFFERENCES = tuple((v, "trivial") for v in VARIANTS if v != "trivial")
STABILITY_K = 10


def _solved(paths: list[str], k: int, jobs: int) -> tuple[list, list[int], list[dict]]:
    """Spectra of the files that could be solved, their positions, and the failures."""
    out = spectra_of_files(paths, k, jobs)
    ok = [i for i, s in enumerate(out) if not isinstance(s, str)]
    failures = [
        {"path": str(paths[i]), "error": s} for i, s in enumerate(out) if isinstance(s, str)
    ]
    return [out[i] for i in ok], ok, failures


def retrieval_part(
    manifest: str | os.PathLike, name: str, k_max: int, jobs: int = 1, seed: int = 0, say=None
) -> tuple[dict, pd.DataFrame]:
    """The retrieval protocol on one dataset: every variant, cross-validated, bootstrapped.

    Returns
    -------
    doc : dict
        ``name, shapes, classes, beta_counts, table, differences, selected, grid_mAP,
        failures, seconds``.
    per_query : pandas.DataFrame
        Every held-out query's measures under every variant.
    """
    say = say or (lambda msg: None)
    t0 = time.perf_counter()
    data = load_dataset(manifest, hash_files=False)
    say(f"connection study: {name}: solving {len(data)} shapes")
    spectra, ok, failures = _solved(list(data["path"]), k_max, jobs)
    data = data.iloc[ok].reset_index(drop=True)
    labels = [str(x) for x in data["label"]]
    beta = np.array([s.beta for s in spectra], dtype=np.int64)
    t_solve = time.perf_counter() - t0
    kgrid = [k for k in K_GRID if k <= k_max]
    cands = candidates(spectra, kgrid, DISTANCES)
    results = {v: cross_validated(cands[v], beta, labels, seed=seed) for v in VARIANTS}
    table, diffs = retrieval_rows(name, results, seed=seed)
    per_query = pd.concat(
        [results[v]["per_query"].assign(dataset=name, descriptor=v) for v in VARIANTS]
    )
    doc = {
        "name": name,
        "shapes": len(data),
        "classes": len(set(labels)),
        "beta_counts": {
            str(b): int(n) for b, n in zip(*np.unique(beta, return_counts=True), strict=True)
        },
        "table": table,
        "differences": diffs,
        "selected": {v: results[v]["selected"] for v in VARIANTS},
        "grid_mAP": {v: results[v]["grid"] for v in VARIANTS},
        "failures": failures,
        "seconds": {"solve": t_solve, "total": time.perf_counter() - t0},
    }
    return doc, per_query


def robustness_part(
    out: Path, config: Config, jobs: int = 1, seed: int = 0, meshes: Path = MESHES, say=None
) -> tuple[dict, pd.DataFrame]:
    """The robustness benchmark's dataset and protocol for every variant, and block stability."""
    say = say or (lambda msg: None)
    t0 = time.perf_counter()
    folder = out / "robustness_dataset"
    _, records, transform_failures = write_robustness_dataset(
        folder, config, seed=seed, meshes=meshes, progress=say
    )
    t_data = time.perf_counter() - t0
    say(f"connection study: robustness: solving {len(records)} shapes")
    paths = [str(folder / rid) for rid in records["id"]]
    spectra, ok, failures = _solved(paths, config.k_max, jobs)
    meta = records.iloc[ok].reset_index(drop=True)
    meta["beta"] = [s.beta for s in spectra]
    base_beta = meta[meta["transformation"] == "base"].set_index("label")["beta"]
    keep = meta["label"].isin(base_beta.index).to_numpy()  # a class needs its base
    spectra = [s for s, kept in zip(spectra, keep, strict=True) if kept]
    meta = meta[keep].reset_index(drop=True)
    meta["base_beta"] = meta["label"].map(base_beta).astype(np.int64)
    t_solve = time.perf_counter() - t0 - t_data
    kgrid = [k for k in K_GRID if k <= config.k_max]
    cands = candidates(spectra, kgrid, DISTANCES)
    say("connection study: robustness: cross-validating and ranking")
    per_query, selected = evaluate(meta, cands, seed=seed, descriptors=VARIANTS)
    table, diffs = summarize(per_query, seed, VARIANTS, DIFFERENCES)
    genus0 = per_query[per_query["base_beta"] == 0]
    table0, diffs0 = summarize(genus0, seed, VARIANTS, DIFFERENCES) if len(genus0) else ([], [])
    for row in diffs + diffs0:
        row["verdict"] = verdict(row["mAP_lo"], row["mAP_hi"])
    k_stab = min(STABILITY_K, config.k_max)
    doc = {
        "bases": int(meta["label"].nunique()),
        "genus0_bases": sorted(base_beta.index[base_beta == 0]),
        "shapes": int(len(meta)),
        "queries": int((meta["transformation"] != "base").sum()),
        "main_rule": MAIN_RULE,
        "transformations": [t for t in config.transforms if (meta["transformation"] == t).any()],
        "table": table,
        "differences": diffs,
        "genus0_table": table0,
        "genus0_differences": diffs0,
        "stability_k": k_stab,
        "stability": block_stability(meta, spectra, k_stab, seed=seed),
        "scale_max_rel_diff": _scale_invariance(meta, spectra, config.k_max),
        "selected": selected,
        "transform_failures": transform_failures,
        "solve_failures": failures,
        "seconds": {
            "dataset": t_data,
            "solve": t_solve,
            "total": time.perf_counter() - t0,
        },
    }
    return doc, per_query.drop(columns=["id"])


def _scale_invariance(meta: pd.DataFrame, spectra: list, k: int) -> float:
    """Largest relative difference of the full descriptor between a base and its scalings."""
    worst = 0.0
    for _, g in meta.groupby("label"):
        base = g.index[g["transformation"] == "base"][0]
        ref = variant(spectra[base], "connection-convention", k)
        for j in g.index[g["transformation"] == "scale"]:
            got = variant(spectra[j], "connection-convention", k)
            worst = max(worst, float(np.max(np.abs(got - ref) / np.abs(ref))))
    return worst


def run_study(
    out: str | os.PathLike,
    retrieval: dict[str, str | os.PathLike],
    robustness: Config | None,
    k_max: int = 30,
    jobs: int = 1,
    seed: int = 0,
    meshes: Path = MESHES,
    progress=None,
) -> dict:
    """Run both parts; write ``connection_study.{json,md,png}`` and the per-query CSVs.

    Parameters
    ----------
    out : path-like
        Output folder (created); the robustness dataset is written to
        ``out/robustness_dataset``.
    retrieval : dict
        Dataset name → manifest (or folder) of a labelled retrieval dataset.
    robustness : Config or None
        The robustness benchmark's configuration (None: no robustness part).
    k_max : int
        Largest k of the retrieval part's grid (the robustness part uses ``config.k_max``).
    jobs : int
        Worker processes of the solves (one BLAS thread each).
    seed : int
    meshes : Path
        Folder of the real meshes.

    Returns
    -------
    dict
        The document written to ``connection_study.json``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    parts, frames = [], []
    for name, manifest in retrieval.items():
        doc, pq = retrieval_part(manifest, name, k_max, jobs=jobs, seed=seed, say=say)
        parts.append(doc)
        frames.append(pq)
    doc = {"variants": list(VARIANTS), "retrieval": parts, "robustness": None}
    files = {"json": "connection_study.json", "md": "connection_study.md"}
    files["png"] = "connection_study.png"
    if frames:
        pd.concat(frames).to_csv(out / "connection_retrieval_per_query.csv", index=False)
        files["retrieval_per_query"] = "connection_retrieval_per_query.csv"
    if robustness is not None:
        doc["robustness"], pq = robustness_part(out, robustness, jobs, seed, meshes, say)
        pq.to_csv(out / "connection_robustness_per_query.csv", index=False, float_format="%.4g")
        files["robustness_per_query"] = "connection_robustness_per_query.csv"
    doc["seconds"] = time.perf_counter() - t0
    doc["files"] = files
    (out / files["md"]).write_text(markdown(doc), encoding="utf-8")
    plot(doc, out / files["png"])
    write_json(
        out / files["json"],
        doc,
        {
            "k_max": k_max,
            "k_grid": list(K_GRID),
            "distances": list(DISTANCES),
            "cv": "2-fold over the queries, class-stratified",
            "bootstrap": N_BOOT,
            "seed": seed,
            "jobs": jobs,
            "retrieval_datasets": {n: str(m) for n, m in retrieval.items()},
            "robustness_config": None if robustness is None else asdict(robustness),
            "blocks": "trivial lambda_1..k; T1, L1, L2 lambda_0..k-1; area-normalized",
        },
    )
    return doc


def without_variant(manifest: str | os.PathLike, variant_kind: str) -> Path:
    """A manifest beside ``manifest`` without its members of kind ``variant_kind``."""
    manifest = Path(manifest)
    rows = pd.read_csv(manifest)
    out = manifest.with_name(f"manifest_without_{variant_kind}.csv")
    rows[rows["variant"] != variant_kind].to_csv(out, index=False)
    return out


def main(out: str | os.PathLike, quick: bool = False, jobs: int = 1, seed: int = 0) -> dict:
    """The full study (or ``quick``: coarse genus-0 and generated sets, the quick benchmark)."""
    out = Path(out)

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    retrieval = {
        "genus 0 generated": genus0_dataset.write_dataset(
            out / "genus0_dataset", quick=quick, seed=seed
        ),
        "genus 1-3 generated": write_dataset(out / "generated_dataset", quick=quick, seed=seed),
    }
    if not quick:
        shared = write_shared_dataset(out / "shared_dataset", seed=seed)
        if shared is not None:
            retrieval["real-mesh classes"] = shared
    for name in ("genus 0 generated", "genus 1-3 generated"):
        retrieval[f"{name}, no noise"] = without_variant(retrieval[name], "noise")
    doc = run_study(
        out,
        retrieval,
        QUICK if quick else FULL,
        k_max=20 if quick else 30,
        jobs=jobs,
        seed=seed,
        progress=progress,
    )
    for part in doc["retrieval"]:
        for row in part["differences"]:
            progress(
                f"connection study: {part['name']}: {row['difference']:32s} mAP "
                f"{row['mAP']:+.3f} [{row['mAP_lo']:+.3f}, {row['mAP_hi']:+.3f}] {row['verdict']}"
            )
    progress(f"connection study: {doc['seconds']:.0f} s")
    return doc


def cli(argv: list[str] | None = None) -> int:
    """``python -m experiments.connection_descriptor_study --out DIR [--quick] [--jobs N]``."""
    ap = argparse.ArgumentParser(
        prog="python -m experiments.connection_descriptor_study",
        description="Connection Shape-DNA against classic Shape-DNA: retrieval (genus-0 and "
        "genus 1-3 generated datasets, real-mesh classes) and the robustness benchmark.",
    )
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--quick", action="store_true", help="coarse datasets, quick benchmark")
    ap.add_argument("--jobs", type=int, default=1, help="solving processes (default 1)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    main(args.out, quick=args.quick, jobs=args.jobs, seed=args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
