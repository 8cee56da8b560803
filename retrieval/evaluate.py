"""Retrieval evaluation as in the Princeton Shape Benchmark (Shilane et al. 2004) and SHREC.

Every labelled shape is a query against all other shapes (leave-one-out). With ``C`` the size of
the query's class, ``R = C - 1`` shapes are relevant and the ranked list has ``N - 1`` entries.

NN
    1 if the first result is relevant, else 0.
FT (first tier)
    Relevant shapes among the first ``R`` results, divided by ``R``.
ST (second tier)
    Relevant shapes among the first ``2R`` results, divided by ``R``.
E (E-measure)
    F-measure of the first 32 results: ``P = rel32 / 32``, ``Rc = rel32 / R``,
    ``E = 2 P Rc / (P + Rc)`` (0 when nothing relevant is among them).
DCG
    ``G_i = 1`` for a relevant result at rank ``i``; ``DCG = G_1 + sum_{i>=2} G_i / log2(i)``,
    divided by the ideal value ``1 + sum_{j=2}^{R} 1 / log2(j)``.
mAP
    Mean over queries of the average precision: the mean of precision@rank over the ranks of
    the ``R`` relevant results.

Overall figures average over queries (each shape weighs the same, PSB's "micro-average");
``per_class`` averages over the queries of one class. Shapes of single-member classes and
unlabelled shapes are not queries (nothing is relevant to them) but stay in the database.

An index that holds surfaces and solids ranks each query among the shapes of its own kind
(:mod:`retrieval.search`), so a class is a label within a kind: its classes are named
``LABEL (surface)`` and ``LABEL (solid)``, and the relevant shapes of a query are those of its
class, never shapes of the other kind.

The precision–recall curve is the mean over queries of the interpolated precision
``max_{r' >= r} P(r')`` at recall levels ``0, 0.05, …, 1``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

METRIC_NAMES = ("NN", "FT", "ST", "E", "DCG", "mAP")
RECALL_LEVELS = np.linspace(0.0, 1.0, 21)


def query_metrics(relevant: np.ndarray, n_relevant: int | None = None) -> dict:
    """The six measures of one ranked list.

    Parameters
    ----------
    relevant : (n,) bool array
        ``relevant[i]``: the result at rank ``i + 1`` is in the query's class.
    n_relevant : int, optional
        ``R`` (default: ``relevant.sum()``, i.e. the list ranks the whole database).

    Returns
    -------
    dict
        ``{"NN", "FT", "ST", "E", "DCG", "mAP"}`` (``mAP`` holds this query's average precision).
    """
    rel = np.asarray(relevant, dtype=bool).ravel()
    R = int(rel.sum()) if n_relevant is None else int(n_relevant)
    if R < 1:
        raise ValueError("a query needs at least one relevant shape")
    hits = np.cumsum(rel)
    ranks = np.arange(1, len(rel) + 1)

    def at(n: int) -> int:
        return int(hits[min(n, len(rel)) - 1]) if len(rel) else 0

    r32 = at(32)
    e = 0.0 if r32 == 0 else 2.0 / (32.0 / r32 + R / r32)
    gains = rel / np.where(ranks == 1, 1.0, np.log2(np.maximum(ranks, 2)))
    ideal = 1.0 + (1.0 / np.log2(np.arange(2, R + 1))).sum()
    ap = float((hits[rel] / ranks[rel]).sum() / R)
    return {
        "NN": float(rel[0]) if len(rel) else 0.0,
        "FT": at(R) / R,
        "ST": at(2 * R) / R,
        "E": float(e),
        "DCG": float(gains.sum() / ideal),
        "mAP": ap,
    }


def interpolated_precision(
    relevant: np.ndarray, n_relevant: int | None = None, levels: np.ndarray = RECALL_LEVELS
) -> np.ndarray:
    """Interpolated precision ``max_{r' >= r} P(r')`` of one ranked list at recall ``levels``."""
    rel = np.asarray(relevant, dtype=bool).ravel()
    R = int(rel.sum()) if n_relevant is None else int(n_relevant)
    hits = np.cumsum(rel)
    ranks = np.arange(1, len(rel) + 1)
    recall = hits[rel] / R
    precision = hits[rel] / ranks[rel]
    # running maximum from the right: the best precision at any recall >= r
    best = np.maximum.accumulate(precision[::-1])[::-1]
    out = np.zeros(len(levels))
    for j, r in enumerate(levels):
        ok = np.flatnonzero(recall >= r - 1e-12)
        out[j] = best[ok[0]] if len(ok) else 0.0
    return out


@dataclass(frozen=True)
class Evaluation:
    """Leave-one-out results."""

    shapes: int
    classes: int
    queries: int
    metrics: dict
    per_class: dict
    recall: np.ndarray = field(repr=False)
    precision: np.ndarray = field(repr=False)
    per_query: pd.DataFrame = field(repr=False)

    def as_dict(self, index: str, descriptor: dict, note: str | None = None) -> dict:
        """The JSON document of ``bundledna evaluate`` (stdout, or the file ``--json`` names)."""
        return {
            "index": index,
            "descriptor": descriptor,
            "note": note,
            "shapes": self.shapes,
            "classes": self.classes,
            "metrics": self.metrics,
            "per_class": self.per_class,
            "queries": self.queries,
            "precision_recall": {
                "recall": self.recall.tolist(),
                "precision": self.precision.tolist(),
            },
        }


def evaluate_rankings(rankings: list[np.ndarray], labels: list, query_labels: list) -> Evaluation:
    """Evaluate ranked lists given as label sequences.

    Parameters
    ----------
    rankings : list of (n,) arrays
        For each query, the labels of the ranked results (query excluded).
    labels : list
        Labels of all shapes of the database (None for unlabelled).
    query_labels : list
        Label of each query.
    """
    counts = pd.Series([x for x in labels if x is not None and not pd.isna(x)]).value_counts()
    rows, curves = [], []
    for ranked, lab in zip(rankings, query_labels, strict=True):
        R = int(counts.get(lab, 0)) - 1
        rel = np.asarray([x == lab for x in ranked], dtype=bool)
        m = query_metrics(rel, R)
        rows.append({"label": lab, **m})
        curves.append(interpolated_precision(rel, R))
    per_query = pd.DataFrame(rows, columns=["label", *METRIC_NAMES])
    if per_query.empty:
        raise ValueError("nothing to evaluate: no class has two or more labelled shapes")
    metrics = {k: float(per_query[k].mean()) for k in METRIC_NAMES}
    per_class = {
        str(lab): {k: float(g[k].mean()) for k in METRIC_NAMES} | {"queries": int(len(g))}
        for lab, g in per_query.groupby("label", sort=True)
    }
    return Evaluation(
        shapes=len(labels),
        classes=int(len(counts)),
        queries=len(per_query),
        metrics=metrics,
        per_class=per_class,
        recall=RECALL_LEVELS.copy(),
        precision=np.mean(curves, axis=0),
        per_query=per_query,
    )


def mixed_kinds_note(index) -> str | None:
    """What :func:`evaluate_index` does with an index of surfaces and solids (None: one kind)."""
    counts = index.kind_counts()
    if len(counts) < 2:
        return None
    held = " and ".join(f"{c} {k}s" for k, c in sorted(counts.items()))
    return f"the index holds {held}: each kind is ranked apart, classes are 'LABEL (kind)'"


def evaluate_index(index) -> Evaluation:
    """Leave-one-out evaluation of a loaded :class:`~retrieval.search.ShapeIndex`.

    Each labelled shape of a class with at least two members is queried with its stored
    descriptor against all other shapes of its kind, ranked by the β rule of the index; with
    surfaces and solids, a class is a label within a kind (module docstring).
    """
    shapes = index.shapes_
    if shapes is None:
        raise ValueError("evaluate_index needs an index loaded from a folder")
    kinds = [str(k) for k in index.kind_]
    mixed = len(set(kinds)) > 1
    labels = [
        None if pd.isna(x) else (f"{x} ({k})" if mixed else str(x))
        for x, k in zip(shapes["label"], kinds, strict=True)
    ]
    counts = pd.Series([x for x in labels if x is not None]).value_counts()
    rankings, qlabels = [], []
    for i, lab in enumerate(labels):
        if lab is None or counts[lab] < 2:
            continue
        x = index.descriptor_values_[i]
        nb = index.rank(x, int(shapes["beta"].iloc[i]), exclude=i, kind=kinds[i])
        rankings.append([labels[j] for j in nb.indices])
        qlabels.append(lab)
    return evaluate_rankings(rankings, labels, qlabels)


def plot_precision_recall(ev: Evaluation, path: str | os.PathLike, title: str = "") -> None:
    """Write the mean interpolated precision–recall curve as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
    ax.plot(ev.recall, ev.precision, marker="o", ms=3)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("recall")
    ax.set_ylabel("precision (interpolated, mean over queries)")
    m = ev.metrics
    ax.set_title(title or f"{ev.queries} queries, {ev.classes} classes")
    ax.text(
        0.02,
        0.03,
        f"NN {m['NN']:.2f}  FT {m['FT']:.2f}  ST {m['ST']:.2f}\n"
        f"E {m['E']:.2f}  DCG {m['DCG']:.2f}  mAP {m['mAP']:.2f}",
        transform=ax.transAxes,
        fontsize=8,
        family="monospace",
    )
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
