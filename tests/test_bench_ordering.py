"""The ordering benchmark measures both orders on the same matrix: the same fills as the
analyses themselves, and a table with one row per mesh."""

from __future__ import annotations

import numpy as np

from descriptors.bundles.problem import prepare
from descriptors.linalg.cholmod import Analysis
from descriptors.surfaces.sphere import sphere
from experiments.bench import ordering


def test_costs_and_table():
    V, F = sphere(3)
    costs = ordering.order_costs(V, F, np.random.default_rng(0))
    A, B = prepare(V, F).discretization.matrices(None)
    C = (A + 1e-2 * B).tocsc()
    for name in ("amd", "metis"):
        assert costs[name]["lnz"] == Analysis(C, ordering=name).lnz
        parts = costs[name]["analysis"] + costs[name]["factorization"] + costs[name]["solves"]
        assert 0 < costs[name]["total"] <= 1.5 * parts
    row = {"mesh": "icosphere 3", "vertices": len(V), **costs, "ratio": 1.0}
    table = ordering.ordering_markdown([row]).splitlines()
    assert len(table) == 3 and table[2].startswith("| icosphere 3 | 642 |")
