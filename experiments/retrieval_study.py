"""Retrieval study: libigl cotangent baseline vs trivial-bundle vs multi-bundle Shape-DNA.

Descriptors
-----------
``baseline``
    Classic Shape-DNA computed independently of our FEM: ``-igl.cotmatrix`` and
    ``igl.massmatrix(FULL)``, ``scipy.sparse.linalg.eigsh`` in shift-invert mode; λ_1..λ_k · area.
``trivial``
    Our trivial-bundle Shape-DNA (P1), from the retrieval index.
``pooled``, ``ranked``
    The basis-invariant multi-bundle descriptors (DESIGN §4), from the same index.

The index is built once with the retrieval package (``descriptor="multi"``, all bundles, the
largest k of the grid); descriptors for smaller k are cut from its stored spectra.

Fair comparison (DESIGN §4)
---------------------------
Each descriptor gets its own k ∈ K_GRID and distance (Euclidean or log) by 2-fold
cross-validation over the queries: the queries are split in two class-stratified folds; the
(k, distance) with the best mAP on one fold ranks the queries of the other fold. The per-query
measures of both folds are pooled, and 95 % confidence intervals come from a bootstrap over the
queries (2000 resamples); the difference multi − trivial is bootstrapped paired (same queries).

Ranking: every descriptor ranks shapes with the β rule of :class:`retrieval.search.ShapeIndex`
(same-β shapes first, then the others by the trivial block), so that knowing β, which every
mesh gives for free, helps all descriptors alike and the comparison is about the spectra.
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
from retrieval.evaluate import METRIC_NAMES, RECALL_LEVELS, evaluate_rankings

log = logging.getLogger(__name__)

K_GRID = (5, 10, 20, 30)
DISTANCES = ("euclidean", "log")
DESCRIPTORS = ("baseline", "trivial", "pooled", "ranked")
N_BOOT = 2000


# ---------------------------------------------------------------------------------------------
# The baseline: libigl cotangent Laplacian, scipy eigsh
# ---------------------------------------------------------------------------------------------


def cotan_spectrum(V: np.ndarray, F: np.ndarray, k: int) -> tuple[np.ndarray, float]:
    """First ``k`` eigenvalues of ``-cotmatrix x = λ massmatrix(FULL) x`` and the surface area.

    Parameters
    ----------
    V : (n, 3) float array
    F : (m, 3) int array
        A validated mesh (libigl checks nothing).
    k : int

    Returns
    -------
    eigenvalues : (k,) array, ascending (λ_0 ≈ 0 included)
    area : float
    """
    import igl
    from scipy.sparse.linalg import eigsh

    A = -igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_FULL)
    area = float(M.sum())
    # shift-invert about a small negative shift: A is singular (constants)
    shift = -0.01 * 4 * np.pi / area
    vals = eigsh(A.tocsc(), k=k, M=M.tocsc(), sigma=shift, which="LM", return_eigenvectors=False)
    return np.sort(vals), area


def _baseline_one(path: str, k: int) -> tuple[np.ndarray, float]:
    from threadpoolctl import threadpool_limits

    from descriptors.mesh.readers import read_mesh
    from descriptors.mesh.validate import validate_mesh

    # the index already reported each mesh's validation warnings; do not repeat them here
    mesh_log = logging.getLogger("descriptors.mesh.validate")
    level = mesh_log.level
    mesh_log.setLevel(logging.ERROR)
    try:
        with threadpool_limits(1):
            V, F = read_mesh(path)
            V, F, _ = validate_mesh(V, F)
    finally:
        mesh_log.setLevel(level)
    with threadpool_limits(1):
        return cotan_spectrum(V, F, k + 1)


def baseline_spectra(paths: list[str], k: int, jobs: int = 1) -> list[tuple[np.ndarray, float]]:
    """Baseline spectra (k + 1 eigenvalues) and areas of mesh files, in parallel."""
    from joblib import Parallel, delayed

    return Parallel(n_jobs=jobs)(delayed(_baseline_one)(p, k) for p in paths)


# ---------------------------------------------------------------------------------------------
# Descriptors from the index
# ---------------------------------------------------------------------------------------------


def descriptors_from_index(shapes: pd.DataFrame, spectra: pd.DataFrame, k: int) -> dict:
    """``{"trivial", "pooled", "ranked"}`` → list of (d,) arrays, in ``shapes`` order."""
    out = {"trivial": [], "pooled": [], "ranked": []}
    groups = dict(tuple(spectra.groupby("shape", sort=False)))
    for rec in shapes.itertuples(index=False):
        g = groups[rec.id].sort_values(["chi", "i"])
        area = float(rec.area)
        lam = {c: gg["eigenvalue"].to_numpy() * area for c, gg in g.groupby("chi", sort=True)}
        triv = "0" * int(rec.beta)
        t = lam[triv][1 : k + 1]
        others = [lam[c][:k] for c in sorted(lam) if c != triv]
        out["trivial"].append(t)
        if others:
            out["pooled"].append(np.concatenate([t, np.sort(np.concatenate(others))]))
            order = sorted(range(len(others)), key=lambda i: tuple(others[i]))
            out["ranked"].append(np.concatenate([t] + [others[i] for i in order]))
        else:
            out["pooled"].append(t)
            out["ranked"].append(t)
    return out


# ---------------------------------------------------------------------------------------------
# Evaluation with cross-validated (k, distance) and bootstrap intervals
# ---------------------------------------------------------------------------------------------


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

    from retrieval.search import ShapeIndex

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
    from descriptors.signatures.shape_dna import transform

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
    from retrieval.evaluate import interpolated_precision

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


# ---------------------------------------------------------------------------------------------
# The study
# ---------------------------------------------------------------------------------------------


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
    from experiments.report import markdown_table, write_json
    from retrieval import IndexParams, build_index
    from retrieval.store import IndexStore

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
    show = df[["descriptor", *METRIC_NAMES, "selected"]].copy()
    for m in METRIC_NAMES:
        show[m] = [f"{r[m]:.3f} [{r[m + '_lo']:.3f}, {r[m + '_hi']:.3f}]" for r in table]
    (out / f"{name}_retrieval.md").write_text(markdown_table(show), encoding="utf-8")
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


def plot_study(df: pd.DataFrame, pr: dict, path: Path, name: str, n: int, c: int) -> None:
    """Bar chart of the six measures with CIs, and the precision–recall curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(
        1, 2, figsize=(12, 4.5), dpi=100, gridspec_kw={"width_ratios": [1.6, 1]}
    )
    w = 0.8 / len(df)
    x = np.arange(len(METRIC_NAMES))
    colors = {
        "baseline": "tab:gray",
        "trivial": "tab:blue",
        "pooled": "tab:red",
        "ranked": "tab:orange",
    }
    for j, row in enumerate(df.to_dict("records")):
        mean = np.array([row[m] for m in METRIC_NAMES])
        lo = np.array([row[f"{m}_lo"] for m in METRIC_NAMES])
        hi = np.array([row[f"{m}_hi"] for m in METRIC_NAMES])
        ax1.bar(
            x + (j - (len(df) - 1) / 2) * w,
            mean,
            w,
            yerr=[mean - lo, hi - mean],
            capsize=2,
            color=colors.get(row["descriptor"]),
            label=row["descriptor"],
        )
        ax2.plot(
            RECALL_LEVELS,
            pr[row["descriptor"]],
            marker=".",
            color=colors.get(row["descriptor"]),
            label=row["descriptor"],
        )
    ax1.set_xticks(x, METRIC_NAMES)
    ax1.set_ylim(0, 1.05)
    ax1.set_ylabel("score (95 % bootstrap CI)")
    ax1.legend(fontsize=8, loc="lower right")
    ax1.set_title(f"{name}: {n} shapes, {c} classes; k and distance by 2-fold CV", fontsize=9)
    ax1.grid(alpha=0.3, axis="y")
    ax2.set_xlabel("recall")
    ax2.set_ylabel("interpolated precision")
    ax2.set_ylim(0, 1.02)
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    ax2.set_title("precision–recall (held-out queries)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


SHARED_CHOICE = (
    "kitten.off",
    "torus.obj",
    "bob.obj",
    "rocker-arm2500.obj",
    "eight.off",
    "knot.obj",
    "spot.obj",
    "bunny.obj",
)


def write_shared_dataset(
    out: str | os.PathLike,
    members: int = 5,
    target_faces: int = 3000,
    seed: int = 0,
    meshes: Path = MESHES,
) -> Path | None:
    """Classes from the real meshes: each mesh (decimated to ``target_faces``) is a class.

    Members: the decimated mesh, remeshings, bends and noisy copies (kinds cycle as in
    :mod:`experiments.datasets`). Returns the manifest, or None when the folder is absent.
    """
    import csv

    import igl

    from descriptors.mesh.readers import read_mesh
    from descriptors.mesh.validate import validate_mesh
    from descriptors.surfaces.shapes import add_noise, bend, remesh, rigid_motion

    if not meshes.is_dir():
        return None
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n, fname in enumerate(SHARED_CHOICE):
        path = meshes / fname
        if not path.is_file():
            continue
        try:
            V, F = read_mesh(path)
            V, F, _ = validate_mesh(V, F)
            if len(F) > target_faces:
                U, G, _, _ = igl.decimate(
                    np.asfortranarray(V), np.asfortranarray(F, dtype=np.int32), target_faces
                )
                V, F, _ = validate_mesh(np.asarray(U, float), np.asarray(G, np.int64))
        except ValueError as exc:
            log.warning("shared mesh %s skipped: %s", fname, exc)
            continue
        cls = Path(fname).stem
        (out / cls).mkdir(exist_ok=True)
        for j in range(members):
            kind = ("original", "remesh", "bend", "noise", "remesh")[j % 5]
            s = seed * 10007 + n * 101 + j
            if kind == "remesh":
                W, G = remesh(V, F, seed=s)
            elif kind == "bend":
                W, G = bend(V, 0.5 / np.ptp(V[:, 0]), axis=0, normal=2), F
            elif kind == "noise":
                W, G = add_noise(V, F, 0.1, seed=s), F
            else:
                W, G = V, F
            W = rigid_motion(W, seed=s)
            rel = f"{cls}/{cls}_{j:02d}_{kind}.off"
            igl.write_triangle_mesh(
                str(out / rel),
                np.ascontiguousarray(W),
                np.ascontiguousarray(G, dtype=np.int64),
                igl.FileEncoding.Ascii,
            )
            rows.append({"path": rel, "label": cls, "variant": kind})
    if not rows:
        return None
    manifest = out / "manifest.csv"
    with open(manifest, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=["path", "label", "variant"])
        w.writeheader()
        w.writerows(rows)
    return manifest


def main(
    out: str | os.PathLike, quick: bool = False, jobs: int = 2, seed: int = 0, shared: bool = True
) -> dict:
    """The retrieval study on the generated dataset, and on the real meshes when present."""
    from experiments.datasets import write_dataset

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
