"""The connection descriptor study's numbers: retrieval rows, paired differences, stability.

:func:`retrieval_rows` turns each variant's cross-validated per-query measures
(:func:`experiments.retrieval_protocol.cross_validated`) into a table row with 95 % bootstrap
intervals and the paired differences against classic Shape-DNA; :func:`block_stability`
measures how far each block moves under each transformation of the robustness benchmark,
relative to how far apart the base shapes are; :func:`verdict` says gain, loss or neither
from the sign of an interval.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from descriptors.signatures.connection_dna import ConnectionSpectra, block_values
from descriptors.signatures.shape_dna import transform
from experiments.connection_descriptors import BLOCK_LABELS
from experiments.retrieval_protocol import bootstrap_ci
from retrieval.evaluate import METRIC_NAMES

REFERENCE = "trivial"


def retrieval_rows(
    name: str, results: dict, seed: int = 0, queries: np.ndarray | None = None
) -> tuple[list[dict], list[dict]]:
    """Table rows and paired differences (variant − trivial) of one dataset.

    Parameters
    ----------
    name : str
        The dataset (or query subset), written into every row.
    results : dict
        ``variant -> cross_validated(...)`` result; the reference :data:`REFERENCE` included.
    seed : int
    queries : array of int, optional
        Only these queries (shape positions) are summarized (default: all).

    Returns
    -------
    table : list of dict
        ``dataset, descriptor, n, NN, NN_lo, NN_hi, …, mAP_hi, selected``.
    differences : list of dict
        ``dataset, difference, n, NN, NN_lo, NN_hi, mAP, mAP_lo, mAP_hi``.
    """
    per = {}
    for d, res in results.items():
        pq = res["per_query"].set_index("query").sort_index()
        per[d] = pq if queries is None else pq.loc[np.sort(queries)]
    table, diffs = [], []
    for d, pq in per.items():
        row = {"dataset": name, "descriptor": d, "n": int(len(pq))}
        for m in METRIC_NAMES:
            mean, lo, hi = bootstrap_ci(pq[m].to_numpy(), seed=seed)
            row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi})
        sel = results[d]["selected"]
        row["selected"] = "; ".join(f"k={v['k']} {v['metric']}" for v in sel.values())
        table.append(row)
    ref = per[REFERENCE]
    for d, pq in per.items():
        if d == REFERENCE:
            continue
        row = {"dataset": name, "difference": f"{d}-{REFERENCE}", "n": int(len(pq))}
        for m in ("NN", "mAP"):
            mean, lo, hi = bootstrap_ci(pq[m].to_numpy() - ref[m].to_numpy(), seed=seed)
            row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi})
        row["verdict"] = verdict(row["mAP_lo"], row["mAP_hi"])
        diffs.append(row)
    return table, diffs


def verdict(lo: float, hi: float) -> str:
    """``gain`` when the interval of a difference is above 0, ``loss`` below, else ``neither``."""
    if lo > 0:
        return "gain"
    if hi < 0:
        return "loss"
    return "neither"


def block_stability(
    meta: pd.DataFrame, spectra: list[ConnectionSpectra], k: int, seed: int = 0
) -> list[dict]:
    """How far each block of a transformed shape is from its base's, relative to the bases.

    For block b (``k`` area-normalized values, log metric) and a transformed shape q of base
    B, r = |b(q) − b(B)| / the median of |b(B') − b(B'')| over pairs of distinct bases: 0 is
    perfect stability, 1 a move as large as the typical difference between two base shapes.
    The L blocks of β ≥ 1 shapes are those of the solver's flat-part convention.

    Parameters
    ----------
    meta : pandas.DataFrame
        One row per shape of ``spectra`` (same order): ``label, transformation, base_beta``.
    spectra : list of ConnectionSpectra
    k : int
    seed : int

    Returns
    -------
    list of dict
        ``block, bases ("genus 0" or "beta >= 1"), transformation (or "all"), n, r, r_lo,
        r_hi`` (mean and 95 % bootstrap interval over the transformed shapes).
    """
    base_at = {
        lab: i
        for i, (lab, t) in enumerate(zip(meta["label"], meta["transformation"], strict=True))
        if t == "base"
    }
    bases = list(base_at.values())
    rows = []
    for block in BLOCK_LABELS:
        X = np.vstack([transform(block_values(s, block, k), "log") for s in spectra])
        B = X[bases]
        pair = np.linalg.norm(B[:, None, :] - B[None, :, :], axis=2)
        scale = float(np.median(pair[np.triu_indices(len(bases), 1)]))
        r = np.array(
            [np.linalg.norm(X[i] - X[base_at[lab]]) for i, lab in enumerate(meta["label"])]
        )
        r = r / scale
        for group, mask in (
            ("genus 0", meta["base_beta"].to_numpy() == 0),
            ("beta >= 1", meta["base_beta"].to_numpy() > 0),
        ):
            sub = mask & (meta["transformation"].to_numpy() != "base")
            for t in [*meta.loc[sub, "transformation"].unique(), "all"]:
                sel = sub if t == "all" else sub & (meta["transformation"].to_numpy() == t)
                if not sel.any():
                    continue
                mean, lo, hi = bootstrap_ci(r[sel], seed=seed)
                rows.append(
                    {
                        "block": block,
                        "bases": group,
                        "transformation": t,
                        "n": int(sel.sum()),
                        "r": mean,
                        "r_lo": lo,
                        "r_hi": hi,
                    }
                )
    return rows
