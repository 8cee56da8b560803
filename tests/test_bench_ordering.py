"""The ordering benchmark measures both orders on the same matrix, real and in a random gauge:
the same fills as the analyses themselves, and a table with one row per mesh and matrix."""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as sla

from descriptors.bundles.problem import prepare
from descriptors.linalg.cholmod import Analysis
from descriptors.surfaces.sphere import sphere
from experiments.bench import ordering


def test_costs_and_table():
    V, F = sphere(3)
    rng = np.random.default_rng(0)
    C = ordering.shifted(prepare(V, F))
    Cc = ordering.gauged(C, rng)
    # the gauge is unitary: the same spectrum, a complex pattern
    assert np.abs(Cc.imag).max() > 0.1 * np.abs(Cc).max()
    lo = sla.eigsh(C, 3, sigma=0, return_eigenvectors=False)
    np.testing.assert_allclose(np.sort(sla.eigsh(Cc, 3, sigma=0, return_eigenvectors=False)),
                               np.sort(lo), rtol=1e-10)  # fmt: skip
    rows = []
    for kind, M in (("real", C), ("complex", Cc)):
        costs = ordering.order_costs(M, rng)
        for name in ("amd", "metis"):
            assert costs[name]["lnz"] == Analysis(M, ordering=name).lnz
            assert costs[name]["total"] > 0
        rows.append({"mesh": "icosphere 3", "kind": kind, "unknowns": len(V), **costs,
                     "ratio": 1.0, "amd_fill": 5.0, "chosen": Analysis(M).ordering,
                     "chosen_16": Analysis(M, factorizations=16).ordering})  # fmt: skip
    table = ordering.ordering_markdown(rows).splitlines()
    assert len(table) == 4 and table[3].startswith("| icosphere 3 | complex | 642 |")
    assert table[2].endswith("| AMD | METIS |") and table[3].endswith("| METIS | METIS |")
