"""Scale benchmark of the retrieval index (not a test): ``python -m experiments.bench_retrieval``.

Writes a synthetic index of 100 000 shapes (Weyl-like Shape-DNA descriptors with noise; the
multi-bundle case mixes β = 0, 1, 2 so the β rule is exercised), then measures the time to load
it from disk (:meth:`retrieval.search.ShapeIndex.load`) and the latency of single queries. BLAS
is pinned to one thread. Results: ``bench/retrieval.json``. Timings are reported, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# OpenMP threads of scikit-learn's distance kernels: spinning threads on busy cores cost 10x
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from retrieval.search import ShapeIndex  # noqa: E402
from retrieval.store import IndexParams, IndexStore, empty_table  # noqa: E402


def synthetic_index(folder: Path, n: int, k: int, multi: bool, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    beta = rng.choice([0, 1, 2], size=n, p=[0.5, 0.2, 0.3]) if multi else np.zeros(n, int)
    weyl = 4 * np.pi * np.arange(1, k + 1)
    trivial = weyl * (1 + 0.05 * rng.standard_normal((n, 1))) + rng.normal(0, 2, (n, k))
    desc = []
    for i in range(n):
        extra = np.sort(weyl[None, :] * (1 + 0.1 * rng.random(((2 ** beta[i]) - 1, 1))), axis=None)
        desc.append(np.concatenate([trivial[i], extra]) if multi else trivial[i])
    shapes = pd.DataFrame(
        {
            "id": [f"s{i:06d}" for i in range(n)],
            "path": [f"/data/s{i:06d}.obj" for i in range(n)],
            "sha256": ["0" * 64] * n,
            "label": [f"c{i % 1000}" for i in range(n)],
            "beta": beta.astype(np.int32),
            "genus": (beta // 2).astype(np.int32),
            "boundary_loops": 0,
            "area": 1.0,
            "vertices": 1000,
            "faces": 1996,
            "bundles": (2**beta if multi else np.ones(n, int)).astype(np.int32),
            "form": "pooled" if multi else "trivial",
            "note": None,
            "descriptor": desc,
            "descriptor_trivial": list(trivial),
            "descriptor_ranked": desc if multi else None,
            "seconds": 0.0,
        }
    )
    store = IndexStore(folder)
    params = IndexParams(descriptor="multi" if multi else "trivial", k=k)
    store.write(shapes, empty_table("spectra"), empty_table("failures"))
    store.write_manifest(params, None, {"shapes": n, "failures": 0})


def measure(folder: Path, queries: int, top: int, seed: int = 1) -> dict:
    t0 = time.perf_counter()
    index = ShapeIndex.load(folder)
    load_s = time.perf_counter() - t0
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, index.n_samples_, queries)
    lat = []
    for i in picks:
        x = index.descriptor_values_[i] * (1 + 1e-3 * rng.standard_normal())
        t = time.perf_counter()
        index.query_descriptor(x, int(index.beta_[i]), top)
        lat.append(time.perf_counter() - t)
    lat = np.array(lat) * 1e3
    return {
        "load_seconds": load_s,
        "query_ms_median": float(np.median(lat)),
        "query_ms_p95": float(np.percentile(lat, 95)),
        "query_ms_max": float(lat.max()),
        "queries": queries,
        "top": top,
        "groups": len(index.groups_),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shapes", type=int, default=100_000)
    ap.add_argument("--k", type=int, default=50)
    ap.add_argument("--queries", type=int, default=200)
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--out", default="bench/retrieval.json")
    args = ap.parse_args(argv)
    results = {
        "shapes": args.shapes,
        "k": args.k,
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "omp_threads": os.environ.get("OMP_NUM_THREADS"),
        "load_average_before": os.getloadavg(),
        "cases": {},
    }
    with tempfile.TemporaryDirectory() as tmp:
        for multi in (False, True):
            name = "multi" if multi else "trivial"
            folder = Path(tmp) / name
            t = time.perf_counter()
            synthetic_index(folder, args.shapes, args.k, multi)
            build = time.perf_counter() - t
            size = sum(p.stat().st_size for p in folder.iterdir())
            res = measure(folder, args.queries, args.top)
            res.update(write_seconds=build, bytes_on_disk=size)
            results["cases"][name] = res
            print(
                f"{name}: {args.shapes} shapes, {size / 1e6:.1f} MB; load "
                f"{res['load_seconds']:.2f} s; query median {res['query_ms_median']:.2f} ms, "
                f"p95 {res['query_ms_p95']:.2f} ms",
                file=sys.stderr,
            )
    results["load_average_after"] = os.getloadavg()  # other jobs on the machine inflate timings
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
