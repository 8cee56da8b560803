"""Factor solves of the block Krylov method against the ARPACK path, mesh by mesh (k = 50).

``python -m experiments.bench.solve_counts [--cases NAME ...] [--k 50] [--json FILE]``

Solve counts are deterministic (fixed seeds), unlike wall time on a shared machine, so they
are what this compares: for each mesh the eigenproblem of one bundle, as ``bundledna
spectrum`` poses it (the shift of :func:`descriptors.bundles.solve.default_shift`, the
constants locked for the trivial bundle), solved by the block method and by the ARPACK path
on the same factorization. The block side is ``method="auto"`` (what ``bundledna spectrum``
runs: a solve again with a wider block counts). Printed per case: vertices, solves of each
method, the in-process seconds of each and the block method's dense seconds (noisy), its
attempts, the eigenvalues' largest relative difference and the block method's largest
residual. Cases:

- icosphere at 10k, 40k and 160k vertices (clusters of 2l + 1 equal eigenvalues; k = 50 cuts
  the 15-member l = 7 cluster), the Fibonacci sphere at 100k;
- the kitten subdivided once and twice (``igl.upsample``, 40k and 160k);
- a torus of revolution at 20k (multiplicity 2), a square flat torus at 10k (multiplicity 8);
- a real bundle of the genus-2 ``eight.off`` subdivided twice (89k).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path

import igl
import numpy as np

from descriptors.bundles.problem import BundleProblem, prepare
from descriptors.bundles.solve import default_shift, generator_signs
from descriptors.linalg.eigen import eigensolve
from descriptors.mesh.readers import read_mesh
from descriptors.surfaces.flat_orientable import flat_torus
from descriptors.surfaces.sphere import fibonacci_sphere, sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from descriptors.topology.classes import transition_set

MESHES = Path(__file__).resolve().parents[2] / "data" / "meshes"


def _upsampled(name: str, times: int) -> BundleProblem:
    V, F = read_mesh(MESHES / name)
    if times:
        V, F = igl.upsample(V, F, times)
    return prepare(V, F, 1)


def _flat_torus(n: int) -> BundleProblem:
    V, F, L = flat_torus(1.0, 1.0, n, n)
    return prepare(V, F, 1, lengths=L)


# name -> (problem, bundle χ or "" for the trivial bundle)
CASES: dict[str, Callable[[], tuple[BundleProblem, str]]] = {
    "icosphere 10k": lambda: (prepare(*sphere(5), 1), ""),
    "icosphere 40k": lambda: (prepare(*sphere(6), 1), ""),
    "icosphere 160k": lambda: (prepare(*sphere(7), 1), ""),
    "fibonacci 100k": lambda: (prepare(*fibonacci_sphere(100_000), 1), ""),
    "kitten x1 40k": lambda: (_upsampled("kitten.off", 1), ""),
    "kitten x2 160k": lambda: (_upsampled("kitten.off", 2), ""),
    "torus rev 20k": lambda: (prepare(*torus_of_revolution(1.0, 0.4, 224, 90), 1), ""),
    "flat torus 10k": lambda: (_flat_torus(100), ""),
    "eight x2 89k chi=1000": lambda: (_upsampled("eight.off", 2), "1000"),
}


def problem_matrices(problem: BundleProblem, chi: str):
    """``A, B, shift, exact`` of one bundle, as :func:`~descriptors.bundles.solve.solve_bundle`
    poses them."""
    if "1" in chi:
        signs = generator_signs(problem)
        gauge = np.prod([signs[i] for i, c in enumerate(chi) if c == "1"], axis=0)
        A, B = problem.discretization.matrices(transition_set(problem.generators, chi), gauge)
    else:
        A, B = problem.discretization.matrices(None)
    exact = None if "1" in chi else np.ones(A.shape[0])
    return A, B, default_shift(problem), exact


def run_case(name: str, k: int) -> dict:
    """Both methods on one case: solves, seconds, agreement."""
    problem, chi = CASES[name]()
    A, B, shift, exact = problem_matrices(problem, chi)
    out: dict = {"case": name, "vertices": int(problem.V.shape[0]), "n": int(A.shape[0])}
    results = {}
    for method in ("block", "arpack"):
        t0 = time.perf_counter()
        r = eigensolve(A, B, k, shift, method="auto" if method == "block" else method, exact=exact)
        results[method] = r
        out[f"{method}_solves"] = int(r.solves)
        out[f"{method}_seconds"] = time.perf_counter() - t0
        out[f"{method}_dense"] = float(r.seconds["dense"])
        out[f"{method}_attempts"] = int(r.attempts)
    a, b = results["arpack"].eigenvalues, results["block"].eigenvalues
    top = np.abs(a).max()
    scale = np.where(np.abs(a) > 1e-8 * top, np.abs(a), top)
    out["rel_diff"] = float(np.max(np.abs(a - b) / scale))
    out["block_method"] = results["block"].method  # "arpack" if the block method fell back
    out["max_residual"] = float(results["block"].residuals.max())
    return out


HEADER = (
    "| case | vertices | block solves | ARPACK solves | block s | ARPACK s | block dense s "
    "| block attempts | rel. diff | max residual |"
)


def row(r: dict) -> str:
    """One Markdown row of :data:`HEADER`."""
    return (
        f"| {r['case']} | {r['vertices']} | {r['block_solves']} | {r['arpack_solves']} "
        f"| {r['block_seconds']:.2f} | {r['arpack_seconds']:.2f} | {r['block_dense']:.2f} "
        f"| {r['block_attempts']} | {r['rel_diff']:.1e} | {r['max_residual']:.1e} |"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    parser.add_argument("--k", type=int, default=50)
    parser.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = parser.parse_args(argv)
    print(HEADER)
    print("|" + "---|" * HEADER.count(" | ") + "---|")
    rows = []
    for name in args.cases:
        r = run_case(name, args.k)
        rows.append(r)
        print(row(r), flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
