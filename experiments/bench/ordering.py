"""AMD against METIS by size: ordering, factorization and fifty block solves of the trivial P1
``A − σB``, in-process, one BLAS thread (set it before running).

``OPENBLAS_NUM_THREADS=1 python -m experiments.bench.ordering [--out DIR]`` writes
``DIR/ordering.json`` and prints a markdown table. The costs are the parts of a k = 50 solve
that depend on the order: one analysis, one numeric factorization, and about fifty solves with
blocks of four right-hand sides (what the block method makes at k = 50). Meshes: the kitten of
``data/meshes`` (10k) and once subdivided (40k), Fibonacci spheres of 10k to 40k vertices, an
icosphere of 10k and the 10k cup, so that the threshold
:data:`~descriptors.linalg.cholmod.AMD_BELOW` rests on more than one kind of mesh. The 10k
meshes also give a complex Hermitian matrix of the same pattern (``A − σB`` in a random gauge,
``e^{i(a_i − a_j)}`` on entry ij: unitarily equivalent, so as well conditioned), whose
factorization and solves cost about four times the real ones.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from descriptors.bundles.problem import prepare
from descriptors.linalg.cholmod import Analysis, Factor
from descriptors.mesh.readers import read_mesh
from descriptors.surfaces.sphere import fibonacci_sphere, sphere
from experiments.bench.runner import REPO
from experiments.data import MESHES

BLOCK_SOLVES = 50
REPS = 7


def ordering_meshes() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The meshes of the comparison, by name."""
    import igl

    kitten = read_mesh(MESHES / "kitten.off")
    meshes = {"kitten": kitten, "kitten x1": igl.upsample(*kitten)}
    for n in (10_000, 20_000, 30_000, 40_000):
        meshes[f"fibonacci {n // 1000}k"] = fibonacci_sphere(n)
    meshes["icosphere 5"] = sphere(5)
    meshes["cup"] = read_mesh(MESHES / "cup.off")
    return meshes


def shifted_matrices(V: np.ndarray, F: np.ndarray, complex_too: bool, rng) -> dict:
    """``A − σB`` of the trivial P1 bundle (σ = −0.01), and its random gauge when asked."""
    A, B = prepare(V, F).discretization.matrices(None)
    C = (A + 1e-2 * B).tocsc()
    out = {"real": C}
    if complex_too:
        Cc = C.tocoo()
        a = rng.uniform(0.0, 2.0 * np.pi, C.shape[0])
        phase = np.exp(1j * (a[Cc.row] - a[Cc.col]))
        out["complex"] = sp.csc_matrix((Cc.data * phase, (Cc.row, Cc.col)), shape=C.shape)
    return out


def order_costs(C: sp.spmatrix, rng: np.random.Generator) -> dict[str, dict]:
    """Per ordering, the median seconds of analysis, factorization and the block solves, and
    the factor's size; the two orderings alternate, so that a slow spell hits both."""
    R = rng.standard_normal((C.shape[0], 4)).astype(C.dtype)
    runs: dict[str, list] = {"amd": [], "metis": []}
    for _ in range(REPS):
        for ordering, rows in runs.items():
            t0 = time.perf_counter()
            an = Analysis(C, ordering=ordering)
            t1 = time.perf_counter()
            f = Factor(C, an)
            t2 = time.perf_counter()
            for _ in range(BLOCK_SOLVES):
                f.solve(R)
            t3 = time.perf_counter()
            rows.append((t1 - t0, t2 - t1, t3 - t2, an.lnz))
    out = {}
    for ordering, rows in runs.items():
        med = np.median(np.array(rows), axis=0)
        keys = ("analysis", "factorization", "solves", "lnz")
        out[ordering] = dict(zip(keys, map(float, med), strict=True))
        out[ordering]["total"] = float(np.median([sum(r[:3]) for r in rows]))
    return out


def run_ordering(out: Path) -> list[dict]:
    """One row per mesh and kind of matrix: both orderings' costs and the ratio of their
    totals."""
    rng = np.random.default_rng(0)
    rows = []
    for name, (V, F) in ordering_meshes().items():
        for kind, C in shifted_matrices(V, F, len(V) < 15_000, rng).items():
            c = order_costs(C, rng)
            rows.append({"mesh": name, "kind": kind, "vertices": len(V), **c,
                         "ratio": c["amd"]["total"] / c["metis"]["total"]})  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    (out / "ordering.json").write_text(json.dumps(rows, indent=1) + "\n")
    return rows


def ordering_markdown(rows: list[dict]) -> str:
    """The comparison as a markdown table."""
    lines = [
        "| mesh | matrix | vertices | AMD: order + factor + solves (s) | METIS (s) "
        "| fill AMD / METIS | AMD / METIS |",
        "|---|---|---:|---|---|---:|---:|",
    ]
    for r in rows:
        a, m = r["amd"], r["metis"]
        parts = [
            f"{a['analysis']:.3f} + {a['factorization']:.3f} + {a['solves']:.3f}",
            f"{m['analysis']:.3f} + {m['factorization']:.3f} + {m['solves']:.3f}",
        ]
        lines.append(
            f"| {r['mesh']} | {r['kind']} | {r['vertices']} | {parts[0]} | {parts[1]} | "
            f"{a['lnz'] / m['lnz']:.2f} | {r['ratio']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.bench.ordering", description=__doc__)
    ap.add_argument("--out", default=str(REPO / "bench"), help="output folder")
    args = ap.parse_args(argv)
    print(ordering_markdown(run_ordering(Path(args.out))), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
