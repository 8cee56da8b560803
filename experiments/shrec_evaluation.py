"""The robustness benchmark's evaluation: its descriptors, cross-validated and bootstrapped.

:func:`candidates` gives every descriptor of :data:`DESCRIPTORS` at every (k, distance) of the
grid; :func:`evaluate` cross-validates them under both ranking rules
(:func:`experiments.retrieval_protocol.cross_validated`); :func:`summarize` and
:func:`rule_effect` reduce the per-query measures to means with 95 % bootstrap intervals, per
transformation and for the queries whose β changed.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from experiments.retrieval_descriptors import (
    bundle_heat_traces,
    descriptors_from_index,
    hks_descriptor,
)
from experiments.retrieval_protocol import DISTANCES, RULES, bootstrap_ci, cross_validated

DESCRIPTORS = ("baseline", "trivial", "pooled", "ranked", "hks", "hks-bundle")
DIFFERENCES = (
    ("pooled", "trivial"),
    ("ranked", "trivial"),
    ("hks", "trivial"),
    ("hks-bundle", "hks"),
    ("trivial", "baseline"),
)
MAIN_RULE = "tolerant"
MEASURES = ("NN", "mAP")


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


def evaluate(
    meta: pd.DataFrame,
    cands: dict,
    seed: int = 0,
    rules: tuple[str, ...] = RULES,
    descriptors: tuple[str, ...] = DESCRIPTORS,
) -> tuple[pd.DataFrame, dict]:
    """Cross-validated per-query measures of every descriptor under every rule.

    Parameters
    ----------
    meta : pandas.DataFrame
        One row per indexed shape (in the order of the candidates): ``label, beta,
        base_beta, transformation, strength, id``.
    cands : dict
        :func:`candidates` (or any ``descriptor -> {(k, metric): list of arrays}``).
    descriptors : tuple of str
        The keys of ``cands`` to evaluate (default :data:`DESCRIPTORS`).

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
        for d in descriptors:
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


def summarize(
    per_query: pd.DataFrame,
    seed: int = 0,
    descriptors: tuple[str, ...] = DESCRIPTORS,
    differences: tuple[tuple[str, str], ...] = DIFFERENCES,
) -> tuple[list[dict], list[dict]]:
    """Table rows (mean and 95 % bootstrap interval) and paired differences ``a − b``."""
    table, diffs = [], []
    for rule, pr in per_query.groupby("rule", sort=False):
        ref = pr[pr["descriptor"] == descriptors[0]].reset_index(drop=True)
        by_d = {
            d: g.reset_index(drop=True).set_index("query").loc[ref["query"]].reset_index()
            for d, g in pr.groupby("descriptor", sort=False)
        }
        for name, mask in _groups(ref):
            idx = np.flatnonzero(mask.to_numpy())
            if len(idx) == 0:
                continue
            for d in descriptors:
                row = {"rule": rule, "queries": name, "descriptor": d, "n": int(len(idx))}
                for m in MEASURES:
                    mean, lo, hi = bootstrap_ci(by_d[d][m].to_numpy()[idx], seed=seed)
                    row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi})
                table.append(row)
            for a, b in differences:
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
