"""AMD against METIS by size: ordering, factorization and fifty block solves of the trivial P1
``A − σB``, in-process, one BLAS thread (set it before running).

``OPENBLAS_NUM_THREADS=1 python -m experiments.bench.ordering [--out DIR]`` writes
``DIR/ordering.json`` and prints a markdown table. The costs are the parts of a k = 50 solve
that depend on the order: one analysis, one numeric factorization, and about fifty solves with
blocks of four right-hand sides (what the block method makes at k = 50), on the matrix in the
eigensolver's bandwidth-reducing order and with CHOLMOD on the BLAS the command line gives it
(:func:`~descriptors.linalg.runtime.configure_process`). Meshes: the kitten of
``data/meshes`` (10k) and subdivided once and twice (40k, 160k), Fibonacci spheres of 10k to
100k vertices, icospheres of 10k and 164k and the 10k cup, a P2 sphere, two solid tori and the
P2 handlebody of ``data/solids``, so that the thresholds of
:class:`~descriptors.linalg.cholmod.Analysis` rest on more than one kind of mesh. The 10k
surfaces also give a complex Hermitian matrix of the same pattern (:func:`gauged`: unitarily
equivalent, so as well conditioned), whose factorization and solves cost about four times the
real ones. "chosen" is what :class:`~descriptors.linalg.cholmod.Analysis` picks by itself for
one factorization (one bundle), "chosen, 16" for an analysis serving sixteen.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

from descriptors.bundles.problem import prepare
from descriptors.bundles.solid_problem import prepare_solid
from descriptors.linalg.cholmod import Analysis, Factor
from descriptors.linalg.runtime import configure_process
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.solid_readers import read_solid
from descriptors.surfaces.solids import solid_torus
from descriptors.surfaces.sphere import fibonacci_sphere, sphere
from experiments.bench.runner import REPO
from experiments.data import MESHES

SOLIDS = REPO / "data" / "solids"
BLOCK_SOLVES = 50
REPS = 7


def ordering_matrices(rng: np.random.Generator):
    """``(mesh, matrix kind, unknowns, A − σB)`` of the comparison: P1 surfaces (real, and
    complex at 10k), a P2 surface, and solids, whose 3-D graphs AMD fills far more."""
    import igl

    kitten = read_mesh(MESHES / "kitten.off")
    surfaces = {"kitten": kitten, "kitten x1": igl.upsample(*kitten)}
    for n in (10_000, 20_000, 30_000, 40_000, 100_000):
        surfaces[f"fibonacci {n // 1000}k"] = fibonacci_sphere(n)
    surfaces["icosphere 5"] = sphere(5)
    surfaces["cup"] = read_mesh(MESHES / "cup.off")
    surfaces["kitten x2"] = igl.upsample(*kitten, 2)
    surfaces["icosphere 7"] = sphere(7)
    for name, (V, F) in surfaces.items():
        C = shifted(prepare(V, F))
        yield name, "real", C
        if len(V) < 15_000:
            yield name, "complex", gauged(C, rng)
    yield "fibonacci 3.5k, P2", "real", shifted(prepare(*fibonacci_sphere(3_500), 2))
    for slices, rings in ((40, 5), (64, 8)):
        V, T = solid_torus(1.0, 0.4, slices, rings)
        yield f"solid torus {slices} x {rings}", "real", shifted(prepare_solid(V, T))
    V, T = read_solid(SOLIDS / "eight-handlebody.msh")
    yield "handlebody, P2", "real", shifted(prepare_solid(V, T, order=2))


def shifted(problem) -> sp.csc_matrix:
    """``A − σB`` of a prepared problem's trivial bundle, σ = −0.01, in the eigensolver's
    reverse Cuthill–McKee order."""
    A, B = problem.discretization.matrices(None)
    perm = reverse_cuthill_mckee(sp.csr_matrix(A), symmetric_mode=True)
    return (A + 1e-2 * B).tocsr()[perm][:, perm].tocsc()


def gauged(C: sp.spmatrix, rng: np.random.Generator) -> sp.csc_matrix:
    """``C`` in a random gauge: entry ij times e^{i(a_i − a_j)}, unitarily equivalent."""
    Cc = C.tocoo()
    a = rng.uniform(0.0, 2.0 * np.pi, C.shape[0])
    phase = np.exp(1j * (a[Cc.row] - a[Cc.col]))
    return sp.csc_matrix((Cc.data * phase, (Cc.row, Cc.col)), shape=C.shape)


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
    for name, kind, C in ordering_matrices(rng):
        c = order_costs(C, rng)
        rows.append({"mesh": name, "kind": kind, "unknowns": C.shape[0], **c,
                     "ratio": c["amd"]["total"] / c["metis"]["total"],
                     "amd_fill": c["amd"]["lnz"] / sp.tril(C).nnz,
                     "chosen": Analysis(C).ordering,
                     "chosen_16": Analysis(C, factorizations=16).ordering})  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    (out / "ordering.json").write_text(json.dumps(rows, indent=1) + "\n")
    return rows


def ordering_markdown(rows: list[dict]) -> str:
    """The comparison as a markdown table."""
    lines = [
        "| mesh | matrix | unknowns | AMD: order + factor + solves (s) | METIS (s) "
        "| AMD fill | fill AMD / METIS | AMD / METIS | chosen | chosen, 16 |",
        "|---|---|---:|---|---|---:|---:|---:|---|---|",
    ]
    for r in rows:
        a, m = r["amd"], r["metis"]
        parts = [
            f"{a['analysis']:.3f} + {a['factorization']:.3f} + {a['solves']:.3f}",
            f"{m['analysis']:.3f} + {m['factorization']:.3f} + {m['solves']:.3f}",
        ]
        lines.append(
            f"| {r['mesh']} | {r['kind']} | {r['unknowns']} | {parts[0]} | {parts[1]} | "
            f"{r['amd_fill']:.1f} | {a['lnz'] / m['lnz']:.2f} | {r['ratio']:.2f} | "
            f"{r['chosen'].upper()} | {r.get('chosen_16', '—').upper()} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.bench.ordering", description=__doc__)
    ap.add_argument("--out", default=str(REPO / "bench"), help="output folder")
    args = ap.parse_args(argv)
    configure_process()  # CHOLMOD on the BLAS the command line gives it
    print(ordering_markdown(run_ordering(Path(args.out))), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
