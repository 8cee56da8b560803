"""How the retrieval studies compare descriptors: cross-validated k and distance, bootstrap CIs.

A comparison at one shared k favours whichever band of eigenvalues happens to be less noisy, so
each descriptor gets its own k ∈ :data:`K_GRID` and distance (Euclidean or log) by 2-fold
cross-validation over the queries (:func:`cross_validated`): the queries are split in two
class-stratified folds; the (k, distance) with the best mAP on one fold ranks the queries of
the other fold. The per-query measures of both folds are pooled, and 95 % confidence intervals
come from a bootstrap over the queries (:func:`bootstrap_ci`, 2000 resamples).

Ranking (:func:`rankings`): the β rule of :class:`retrieval.search.ShapeIndex` (same-β shapes
first, then the others by the trivial block), so that knowing β, which every mesh gives for
free, helps all descriptors alike; or the β-tolerant rule (:func:`tolerant_distances`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from descriptors.signatures.shape_dna import transform
from retrieval.evaluate import evaluate_rankings, interpolated_precision
from retrieval.search import ShapeIndex

K_GRID = (5, 10, 20, 30)
DISTANCES = ("euclidean", "log")
N_BOOT = 2000
RULES = ("beta", "tolerant")


def rankings(
    X: list[np.ndarray],
    beta: np.ndarray,
    labels: list,
    metric: str,
    queries: np.ndarray,
    rule: str = "beta",
) -> list[list]:
    """Leave-one-out ranked label lists of ``queries``.

    Parameters
    ----------
    X : list of (d,) arrays
        Descriptors; every one starts with the trivial block (the shortest length).
    beta : (n,) int array
    labels : list
    metric : {"euclidean", "log"}
    queries : (q,) int array
    rule : {"beta", "tolerant"}
        ``beta``: the β rule of :class:`retrieval.search.ShapeIndex` (same-β shapes first,
        by the full descriptor; then the others by the trivial block). ``tolerant``: one
        ranking of all shapes (:func:`tolerant_distances`), so that a query whose β differs
        from its class's can still find it first.
    """
    from threadpoolctl import threadpool_limits

    if rule not in RULES:
        raise ValueError(f"unknown ranking rule {rule!r}; choose from {', '.join(RULES)}")
    labels = list(labels)
    out = []
    if rule == "tolerant":
        D = tolerant_distances(X, beta, metric, queries)
        for i, d in zip(queries, D, strict=True):
            d[int(i)] = np.inf
            order = np.argsort(d, kind="stable")[:-1]
            out.append([labels[j] for j in order])
        return out
    # sklearn's OpenMP distance reduction costs ~50 ms per tiny query on busy cores otherwise
    with threadpool_limits(1):
        index = ShapeIndex(metric=metric, group_by_beta=True).fit(X, beta)
        for i in queries:
            nb = index.rank(X[i], int(beta[i]), exclude=int(i))
            out.append([labels[j] for j in nb.indices])
    return out


def tolerant_distances(
    X: list[np.ndarray], beta: np.ndarray, metric: str, queries: np.ndarray
) -> np.ndarray:
    """Distances of the β-tolerant rule: every query against every shape, in one scale.

    To a shape of the query's β the distance is the RMS distance of the full descriptors
    (Euclidean distance of the ``metric``-transformed values divided by the square root of
    their number); to a shape of another β, where the bundle blocks do not correspond, the RMS
    distance of the trivial blocks (the common prefix, as in the β rule). Per-value distances
    put both on the same scale, so a same-β shape is neither favoured nor penalized for having
    more values. The rule looks at β only, never at a label; for descriptors of one length
    (trivial, baseline, heat trace) it is the plain ranking over all shapes.

    Returns
    -------
    (q, n) array
    """
    beta = np.asarray(beta, dtype=np.int64)
    full = [transform(np.asarray(x, dtype=np.float64).ravel(), metric) for x in X]
    k = min(len(f) for f in full)
    common = np.vstack([f[:k] for f in full]) / np.sqrt(k)
    groups = {}
    for b in np.unique(beta):
        idx = np.flatnonzero(beta == b)
        lengths = {len(full[j]) for j in idx}
        if len(lengths) > 1:
            raise ValueError(f"descriptors of beta {b} have different lengths")
        groups[int(b)] = (idx, np.vstack([full[j] for j in idx]) / np.sqrt(lengths.pop()))
    out = np.empty((len(queries), len(full)))
    for row, i in enumerate(np.asarray(queries, dtype=np.int64)):
        d = np.linalg.norm(common - common[i], axis=1)
        idx, G = groups[int(beta[i])]
        d[idx] = np.linalg.norm(G - full[i] / np.sqrt(G.shape[1]), axis=1)
        out[row] = d
    return out


def folds(labels: list, seed: int = 0) -> np.ndarray:
    """Class-stratified 2-fold assignment (0/1) of the shapes."""
    rng = np.random.default_rng(seed)
    f = np.zeros(len(labels), dtype=int)
    for lab in sorted(set(labels)):
        idx = np.flatnonzero(np.asarray(labels, dtype=object) == lab)
        idx = rng.permutation(idx)
        f[idx[1::2]] = 1
    return f


def cross_validated(
    candidates: dict,
    beta: np.ndarray,
    labels: list,
    seed: int = 0,
    queries: np.ndarray | None = None,
    rule: str = "beta",
) -> dict:
    """2-fold cross-validation of (k, distance) for one descriptor.

    Parameters
    ----------
    candidates : dict
        ``(k, metric) -> list of (d,) descriptors``.
    beta : (n,) int array
    labels : list of str
    seed : int
    queries : (q,) int array, optional
        The shapes that are queries (default: all); the others are only searched. The folds
        split the queries, class-stratified.
    rule : {"beta", "tolerant"}
        Ranking rule (:func:`rankings`).

    Returns
    -------
    dict
        ``per_query`` (DataFrame of the pooled held-out per-query measures, column ``query``
        the shape's position), ``curves`` ((q, 21) interpolated precision), ``selected`` (per
        fold), ``grid`` (mAP of every candidate on all queries, for the record).
    """
    labels = list(labels)
    qall = np.arange(len(labels)) if queries is None else np.asarray(queries, dtype=np.int64)
    f = folds([labels[i] for i in qall], seed)
    grid = {}
    per_fold_scores = {0: {}, 1: {}}
    for key, X in candidates.items():
        k, metric = key
        ranked = rankings(X, beta, labels, metric, qall, rule)
        ev = evaluate_rankings(ranked, labels, [labels[i] for i in qall])
        ap = ev.per_query["mAP"].to_numpy()
        grid[f"k={k},{metric}"] = float(ap.mean())
        for fold in (0, 1):
            per_fold_scores[fold][key] = float(ap[f == fold].mean())
    rows, curves, selected = [], [], {}
    counts = pd.Series(labels).value_counts()
    for held in (0, 1):
        train = 1 - held
        best = max(per_fold_scores[train], key=per_fold_scores[train].get)
        selected[f"fold{held}"] = {"k": best[0], "metric": best[1]}
        q = qall[f == held]
        ranked = rankings(candidates[best], beta, labels, best[1], q, rule)
        for i, r in zip(q, ranked, strict=False):
            rel = np.asarray([x == labels[i] for x in r], dtype=bool)
            curves.append(interpolated_precision(rel, int(counts[labels[i]]) - 1))
        ev = evaluate_rankings(ranked, labels, [labels[i] for i in q])
        pq = ev.per_query.copy()
        pq["query"] = q
        rows.append(pq)
    per_query = pd.concat(rows, ignore_index=True).sort_values("query").reset_index(drop=True)
    order = np.argsort(np.concatenate([qall[f == 0], qall[f == 1]]), kind="stable")
    return {
        "per_query": per_query,
        "curves": np.asarray(curves)[order],
        "selected": selected,
        "grid": grid,
    }


def bootstrap_ci(
    values: np.ndarray, n_boot: int = N_BOOT, seed: int = 0, level: float = 0.95
) -> tuple[float, float, float]:
    """Mean and percentile bootstrap interval of the mean. ``values``: (q,) or (q, m)."""
    values = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(values), size=(n_boot, len(values)))
    means = values[idx].mean(axis=1)
    a = (1 - level) / 2
    lo, hi = np.quantile(means, [a, 1 - a], axis=0)
    return float(values.mean(axis=0)), float(lo), float(hi)
