"""Complex Hermitian factorization: CHOLMOD's complex factor against the real embedding.

``python -m experiments.bench.complex_factor [VERTICES ...]`` factorizes ``A + 0.1 B`` of the
tangent bundle (TM) of a torus of revolution with about VERTICES vertices (default 20000 and
100000) three ways, in alternating rounds: complex (:class:`descriptors.linalg.cholmod.Factor`
on the complex matrix, kept supernodal), through the real embedding (2n real unknowns), and the
real trivial bundle of the same mesh for scale. It prints the numeric factorization time and
the solve time per column of blocks of 4 right-hand sides, in CPU seconds (minimum and median
of 5 rounds), so that other load on the machine distorts them less than wall time would.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from descriptors.bundles.connection_spectrum import problem_connection
from descriptors.bundles.problem import prepare
from descriptors.discretization.connection_assembly import connection_matrices
from descriptors.linalg import cholmod
from descriptors.linalg.hermitian import real_embedding
from descriptors.linalg.runtime import configure_process
from experiments.bench.meshes import synthetic

ROUNDS, SOLVES, BLOCK = 5, 10, 4


def compare(vertices: int) -> dict:
    """Factorization and solve times of the three ways for one mesh size."""
    V, F = synthetic("torus", vertices)
    problem = prepare(V, F)
    A, B = connection_matrices(problem.discretization, problem_connection(problem, 1, 0))
    C = (A + 0.1 * B).tocsc()
    Ar, Br = problem.discretization.matrices(None)
    matrices = {"complex": C, "embedding": real_embedding(C), "real": (Ar + 0.1 * Br).tocsc()}
    analyses = {name: cholmod.Analysis(M) for name, M in matrices.items()}
    rng = np.random.default_rng(0)
    n = C.shape[0]
    b = rng.standard_normal((n, BLOCK)) + 1j * rng.standard_normal((n, BLOCK))
    rhs = {"complex": b, "embedding": np.concatenate([b.real, b.imag]), "real": b.real.copy()}
    factor_s = {name: [] for name in matrices}
    solve_ms = {name: [] for name in matrices}
    for _ in range(ROUNDS):
        for name, M in matrices.items():
            t = time.process_time()
            f = cholmod.Factor(M, analyses[name])
            factor_s[name].append(time.process_time() - t)
            t = time.process_time()
            for _ in range(SOLVES):
                f.solve(rhs[name])
            solve_ms[name].append((time.process_time() - t) / (SOLVES * BLOCK) * 1e3)
    return {
        "vertices": int(len(V)),
        **{
            name: {
                "factor_s_min": min(factor_s[name]),
                "solve_ms_per_column_min": min(solve_ms[name]),
                "solve_ms_per_column_median": float(np.median(solve_ms[name])),
            }
            for name in matrices
        },
    }


def main(argv: list[str] | None = None) -> int:
    configure_process()
    sizes = [int(a) for a in (sys.argv[1:] if argv is None else argv)] or [20000, 100000]
    for vertices in sizes:
        r = compare(vertices)
        print(f"{r['vertices']} vertices")
        for name in ("complex", "embedding", "real"):
            x = r[name]
            print(
                f"  {name:9s} factorization {x['factor_s_min']:.3f} s, solves "
                f"{x['solve_ms_per_column_min']:.2f} ms per column "
                f"(median {x['solve_ms_per_column_median']:.2f})"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
