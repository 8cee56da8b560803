"""Robustness benchmark on the real meshes, after the SHREC 2010 robust-retrieval protocol.

Dataset
-------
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

Descriptors (those of :mod:`experiments.retrieval_study`, and one from the heat trace)
-------------------------------------------------------------------------------------------
``baseline`` (libigl cotangent Laplacian), ``trivial``, ``pooled``, ``ranked`` (multi-bundle,
from one index built with ``descriptor="multi"``: all 2^β bundles for β ≤ 6, the lowest-8
bundles beyond), and ``hks``: the area-averaged heat kernel signature, i.e. the heat trace
``Σ_{i=1..k} e^{-t λ_i}`` of the area-normalized trivial eigenvalues (λ_0 dropped) at
:data:`HKS_TIMES` log-spaced times from ``4 ln 10 / (4π k)`` to ``4 ln 10 / (4π)`` (the
Sun–Ovsjanikov–Guibas range for Weyl-law eigenvalues ``λ_i ≈ 4π i`` of a unit-area surface; fixed
times, the same for every shape). ``hks-bundle``: that heat trace followed, for β ≥ 1, by the
mean heat trace of the nontrivial bundles the index solved (first k eigenvalues each, λ_0
kept: it is positive), :func:`bundle_heat_traces`; like the pooled form, it does not depend on
the choice of generators. Each descriptor gets its own k ∈ K_GRID and distance by the
study's 2-fold cross-validation over the queries (:func:`~experiments.retrieval_study.
cross_validated`), and 95 % bootstrap intervals over the queries (per transformation).

Ranking rules (queries whose β changed)
---------------------------------------
``beta``: the β rule of :class:`retrieval.search.ShapeIndex` (same-β shapes first). A query
whose β differs from its base's (holes, topology) then sees shapes of its new β first, none of
them of its class. ``tolerant`` (:func:`experiments.retrieval_study.tolerant_distances`): one
ranking of all shapes by a per-value (RMS) distance, over the full descriptors for a shape of
the query's β and over the trivial blocks otherwise. Neither rule looks at labels. Both are
evaluated on every query, and the table separates the queries whose β changed.
"""

from __future__ import annotations

import csv
import logging
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.data import MESHES
from experiments.retrieval_study import (
    DISTANCES,
    K_GRID,
    RULES,
    baseline_spectra,
    bootstrap_ci,
    cross_validated,
    descriptors_from_index,
)
from experiments.transforms import STRENGTHS, TRANSFORMS

log = logging.getLogger(__name__)

DESCRIPTORS = ("baseline", "trivial", "pooled", "ranked", "hks", "hks-bundle")
HKS_TIMES = 16
SOG = 4.0 * np.log(10.0)
DIFFERENCES = (
    ("pooled", "trivial"),
    ("ranked", "trivial"),
    ("hks", "trivial"),
    ("hks-bundle", "hks"),
    ("trivial", "baseline"),
)
MAIN_RULE = "tolerant"
MEASURES = ("NN", "mAP")


@dataclass(frozen=True)
class Config:
    """What one run of the benchmark covers."""

    bases: tuple[str, ...]
    strengths: tuple[int, ...] = STRENGTHS
    transforms: tuple[str, ...] = TRANSFORMS
    target_vertices: int = 2500
    k_max: int = 30
    max_beta: int = 6
    lowest: int = 8
    notes: dict = field(default_factory=dict)


FULL = Config(
    bases=(
        "torus.obj",
        "knot.obj",
        "rocker-arm2500.obj",
        "kitten.off",
        "bob.obj",
        "chipped-torus.obj",
        "train-station.off",
        "eight.off",
        "eight-hole.off",
        "cup.off",
        "genus3.off",
        "lionstatue.obj",
        "fertility.obj",
        "casting.off",
        "bunny.obj",
        "spot.obj",
    ),
    notes={
        "wallplate.obj": "left out: beta 48; its base takes 49 s to index at 2454 vertices "
        "(lowest-8 search and solves, one core), 41 shapes would about triple the run",
    },
)
QUICK = Config(
    bases=("torus.obj", "knot.obj", "eight-hole.off", "spot.obj"),
    strengths=(1, 3, 5),
    target_vertices=800,
    k_max=10,
)


# ---------------------------------------------------------------------------------------------
# Dataset
# ---------------------------------------------------------------------------------------------


def base_mesh(path: str | os.PathLike, target_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """Read, validate, orient and (when larger) decimate a base mesh to ~``target_vertices``."""
    import igl

    from descriptors.mesh.readers import read_mesh
    from descriptors.mesh.validate import validate_mesh
    from experiments.transforms import oriented

    V, F = read_mesh(path)
    V, F, _ = validate_mesh(V, F)
    F = oriented(F)
    if len(V) > target_vertices:
        # decimation keeps the Euler characteristic; faces ≈ 2 × vertices
        faces = 2 * target_vertices
        U, G, _, _ = igl.decimate(np.asfortranarray(V), np.asfortranarray(F, dtype=np.int32), faces)
        V, F, _ = validate_mesh(np.asarray(U, dtype=float), np.asarray(G, dtype=np.int64))
        F = oriented(F)
    return np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int64)


def _write(path: Path, V: np.ndarray, F: np.ndarray) -> None:
    import igl

    igl.write_triangle_mesh(
        str(path),
        np.ascontiguousarray(V, dtype=np.float64),
        np.ascontiguousarray(F, dtype=np.int64),
        igl.FileEncoding.Binary if path.suffix == ".ply" else igl.FileEncoding.Ascii,
    )


def write_dataset(
    out: str | os.PathLike,
    config: Config,
    seed: int = 0,
    meshes: Path = MESHES,
    progress=None,
) -> tuple[Path, pd.DataFrame, list[dict]]:
    """Write the bases and their transformed versions, and a manifest.

    Returns
    -------
    manifest : Path
    records : pandas.DataFrame
        One row per written shape: ``id, label, transformation, strength`` (``base`` and 0 for
        a base), ``vertices, faces``.
    failures : list of dict
        Transformations that raised: ``base, transformation, strength, error``.
    """
    from experiments.transforms import apply

    say = progress or (lambda msg: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, failures = [], []
    for b, fname in enumerate(config.bases):
        path = meshes / fname
        label = Path(fname).stem
        try:
            V, F = base_mesh(path, config.target_vertices)
        except (OSError, ValueError) as exc:
            failures.append(
                {"base": label, "transformation": "base", "strength": 0, "error": str(exc)}
            )
            log.warning("base %s skipped: %s", fname, exc)
            continue
        (out / label).mkdir(exist_ok=True)
        rel = f"{label}/{label}_base.off"
        _write(out / rel, V, F)
        rows.append(_record(rel, label, "base", 0, V, F))
        for name in config.transforms:
            for s in config.strengths:
                rng = np.random.default_rng([seed, b, TRANSFORMS.index(name), s])
                try:
                    W, G = apply(name, V, F, s, rng)
                except Exception as exc:  # a failed transformation is recorded, not fatal
                    failures.append(
                        {
                            "base": label,
                            "transformation": name,
                            "strength": int(s),
                            "error": f"{type(exc).__name__}: {exc}",
                        }
                    )
                    continue
                rel = f"{label}/{label}_{name}_{s}.off"
                _write(out / rel, W, G)
                rec = _record(rel, label, name, s, W, G)
                if name == "isometry":  # how isometric the bending is: edge lengths kept
                    rec["edge_stretch"] = edge_stretch(V, F, W)
                rows.append(rec)
        say(f"robustness: dataset {label} written ({len(V)} vertices)")
    records = pd.DataFrame(rows)
    manifest = out / "manifest.csv"
    with open(manifest, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=["path", "label", "transformation", "strength"])
        w.writeheader()
        for r in rows:
            w.writerow(
                {
                    "path": r["id"],
                    "label": r["label"],
                    "transformation": r["transformation"],
                    "strength": r["strength"],
                }
            )
    return manifest, records, failures


def edge_stretch(V: np.ndarray, F: np.ndarray, W: np.ndarray) -> float:
    """Median relative change of the edge lengths when the positions ``V`` become ``W``."""
    import igl

    L0 = igl.edge_lengths(V, F)
    return float(np.median(np.abs(igl.edge_lengths(W, F) / L0 - 1)))


def scale_invariance(meta: pd.DataFrame, cands: dict, k: int) -> dict:
    """Largest relative difference of a descriptor between a base and its scaled copies."""
    out = {}
    for d in ("baseline", "trivial"):
        X = cands[d][(k, "euclidean")]
        worst = 0.0
        for _, g in meta.groupby("label"):
            base = g.index[g["transformation"] == "base"]
            for j in g.index[g["transformation"] == "scale"]:
                ref = X[base[0]]
                worst = max(worst, float(np.max(np.abs(X[j] - ref) / np.abs(ref))))
        out[d] = worst
    return out


def _record(rel, label, name, s, V, F) -> dict:
    return {
        "id": rel,
        "label": label,
        "transformation": name,
        "strength": int(s),
        "vertices": int(len(V)),
        "faces": int(len(F)),
    }


# ---------------------------------------------------------------------------------------------
# Descriptors
# ---------------------------------------------------------------------------------------------


def hks_times(k: int, n: int = HKS_TIMES) -> np.ndarray:
    """Fixed log-spaced times for area-normalized spectra truncated at k (module docstring)."""
    return np.geomspace(SOG / (4 * np.pi * k), SOG / (4 * np.pi), n)


def hks_descriptor(trivial: np.ndarray, k: int, n: int = HKS_TIMES) -> np.ndarray:
    """Heat trace of the area-normalized trivial eigenvalues λ_1..λ_k at :func:`hks_times`.

    On a unit-area surface the area-averaged HKS equals the heat trace, so this is the HKS
    averaged over the surface; scaling the shape leaves it unchanged.
    """
    from descriptors.signatures.heat import heat_trace

    return heat_trace(np.asarray(trivial, dtype=float)[:k], hks_times(k, n))


def bundle_heat_traces(
    shapes: pd.DataFrame, spectra: pd.DataFrame, k: int, n: int = HKS_TIMES
) -> list[np.ndarray | None]:
    """Mean heat trace of the nontrivial bundles (first k area-normalized eigenvalues each).

    One (n,) array per shape in ``shapes`` order, ``None`` where the shape has no nontrivial
    bundle (β = 0). The mean runs over the bundles the index solved: all 2^β − 1 nontrivial
    ones up to the cap, the lowest-8 beyond.
    """
    from descriptors.signatures.heat import heat_trace

    t = hks_times(k, n)
    groups = dict(tuple(spectra.groupby("shape", sort=False)))
    out = []
    for rec in shapes.itertuples(index=False):
        g = groups[rec.id].sort_values(["chi", "i"])
        triv = "0" * int(rec.beta)
        traces = [
            heat_trace(gg["eigenvalue"].to_numpy()[:k] * float(rec.area), t)
            for c, gg in g.groupby("chi", sort=True)
            if c != triv
        ]
        out.append(np.mean(traces, axis=0) if traces else None)
    return out


def candidates(shapes: pd.DataFrame, spectra: pd.DataFrame, base: list, kgrid: list[int]) -> dict:
    """``descriptor -> {(k, metric): list of arrays}`` for every shape of ``shapes``."""
    ours = {k: descriptors_from_index(shapes, spectra, k) for k in kgrid}
    out = {d: {} for d in DESCRIPTORS}
    for k in kgrid:
        bl = [lam[1 : k + 1] * area for lam, area in base]
        hk = [hks_descriptor(t, k) for t in ours[k]["trivial"]]
        # the trivial heat trace, then (β ≥ 1) the nontrivial bundles' mean heat trace
        nt = bundle_heat_traces(shapes, spectra, k)
        hb = [h if b is None else np.concatenate([h, b]) for h, b in zip(hk, nt, strict=True)]
        for m in DISTANCES:
            out["baseline"][(k, m)] = bl
            out["hks"][(k, m)] = hk
            out["hks-bundle"][(k, m)] = hb
            for d in ("trivial", "pooled", "ranked"):
                out[d][(k, m)] = ours[k][d]
    return out


# ---------------------------------------------------------------------------------------------
# Evaluation
# ---------------------------------------------------------------------------------------------


def evaluate(
    meta: pd.DataFrame, cands: dict, seed: int = 0, rules: tuple[str, ...] = RULES
) -> tuple[pd.DataFrame, dict]:
    """Cross-validated per-query measures of every descriptor under every rule.

    Parameters
    ----------
    meta : pandas.DataFrame
        One row per indexed shape (in the order of the candidates): ``label, beta,
        base_beta, transformation, strength, id``.
    cands : dict
        :func:`candidates`.

    Returns
    -------
    per_query : pandas.DataFrame
        ``rule, descriptor, query, id, label, transformation, strength, beta, base_beta,
        beta_changed, NN, FT, ST, E, DCG, mAP``.
    selected : dict
        ``rule -> descriptor -> {fold: {k, metric}}`` and the grid mAPs.
    """
    labels = [str(x) for x in meta["label"]]
    beta = meta["beta"].to_numpy(dtype=np.int64)
    queries = np.flatnonzero(meta["transformation"].to_numpy() != "base")
    frames, selected = [], {}
    for rule in rules:
        selected[rule] = {}
        for d in DESCRIPTORS:
            res = cross_validated(cands[d], beta, labels, seed=seed, queries=queries, rule=rule)
            pq = res["per_query"].copy()
            info = meta.iloc[pq["query"].to_numpy()].reset_index(drop=True)
            pq = pq.drop(columns=["label"]).reset_index(drop=True)
            pq = pd.concat(
                [
                    info[["id", "label", "transformation", "strength", "beta", "base_beta"]],
                    pq,
                ],
                axis=1,
            )
            pq.insert(0, "descriptor", d)
            pq.insert(0, "rule", rule)
            frames.append(pq)
            selected[rule][d] = {"selected": res["selected"], "grid_mAP": res["grid"]}
    per_query = pd.concat(frames, ignore_index=True)
    per_query["beta_changed"] = per_query["beta"] != per_query["base_beta"]
    cols = ["rule", "descriptor", "query", "id", "label", "transformation", "strength"]
    cols += ["beta", "base_beta", "beta_changed", "NN", "FT", "ST", "E", "DCG", "mAP"]
    return per_query[cols], selected


def _groups(pq: pd.DataFrame) -> list[tuple[str, pd.Series]]:
    """Query subsets of the table: every transformation, all queries, β changed / kept."""
    out = [(t, pq["transformation"] == t) for t in pq["transformation"].unique()]
    out.append(("all", pd.Series(True, index=pq.index)))
    out.append(("beta changed", pq["beta_changed"]))
    out.append(("beta kept", ~pq["beta_changed"]))
    return out


def summarize(per_query: pd.DataFrame, seed: int = 0) -> tuple[list[dict], list[dict]]:
    """Table rows (mean and 95 % bootstrap interval) and paired differences."""
    table, diffs = [], []
    for rule, pr in per_query.groupby("rule", sort=False):
        ref = pr[pr["descriptor"] == DESCRIPTORS[0]].reset_index(drop=True)
        by_d = {
            d: g.reset_index(drop=True).set_index("query").loc[ref["query"]].reset_index()
            for d, g in pr.groupby("descriptor", sort=False)
        }
        for name, mask in _groups(ref):
            idx = np.flatnonzero(mask.to_numpy())
            if len(idx) == 0:
                continue
            for d in DESCRIPTORS:
                row = {"rule": rule, "queries": name, "descriptor": d, "n": int(len(idx))}
                for m in MEASURES:
                    mean, lo, hi = bootstrap_ci(by_d[d][m].to_numpy()[idx], seed=seed)
                    row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi})
                table.append(row)
            for a, b in DIFFERENCES:
                row = {"rule": rule, "queries": name, "difference": f"{a}-{b}", "n": len(idx)}
                for m in MEASURES:
                    da = by_d[a][m].to_numpy()[idx] - by_d[b][m].to_numpy()[idx]
                    mean, lo, hi = bootstrap_ci(da, seed=seed)
                    row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi})
                diffs.append(row)
    return table, diffs


def rule_effect(per_query: pd.DataFrame, seed: int = 0) -> list[dict]:
    """Paired tolerant − beta difference per descriptor on the β-changed and kept queries."""
    if not set(RULES) <= set(per_query["rule"]):
        return []
    rows = []
    for d in DESCRIPTORS:
        g = per_query[per_query["descriptor"] == d]
        a = g[g["rule"] == "tolerant"].set_index("query").sort_index()
        b = g[g["rule"] == "beta"].set_index("query").sort_index()
        for name, mask in (("beta changed", a["beta_changed"]), ("beta kept", ~a["beta_changed"])):
            if not mask.any():
                continue
            row = {"descriptor": d, "queries": name, "n": int(mask.sum())}
            for m in MEASURES:
                mean, lo, hi = bootstrap_ci((a[m] - b[m]).to_numpy()[mask.to_numpy()], seed=seed)
                row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi})
            rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------------
# The benchmark
# ---------------------------------------------------------------------------------------------


def run_benchmark(
    out: str | os.PathLike,
    config: Config,
    jobs: int = 1,
    seed: int = 0,
    meshes: Path = MESHES,
    progress=None,
) -> dict:
    """Build the dataset, index it, evaluate; write ``robustness.{csv,json,md,png}``."""
    from experiments.report import write_json
    from retrieval import IndexParams, build_index
    from retrieval.store import IndexStore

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
    from experiments.figures_shrec import markdown, plot  # they read this module's tables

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
