"""The size sweep's bookkeeping: fitted exponents, the table and the figure, on made-up rows."""

from __future__ import annotations

import numpy as np

from experiments.bench.figures import sweep_markdown
from experiments.bench.sweep import exponents, plot_sweep
from experiments.bench.targets import PHASE_NAMES


def _rows() -> list[dict]:
    rows = []
    for kind, power in (("a", 1.0), ("b", 1.5)):
        for n in (10_000, 40_000, 160_000):
            r = {"kind": kind, "vertices": n, "wall": 2e-5 * n**power, "lapy_wall": 4e-5 * n}
            r.update({p: 1e-6 * (i + 1) * n**power for i, p in enumerate(PHASE_NAMES)})
            r.update({"rss_mib": n / 100, "solve_count": 200, "ratio": 0.5, "rss_ratio": 1.1})
            rows.append(r)
    rows.append({"kind": "b", "mesh": "broken.off", "error": "MeshError: empty"})
    return rows


def test_exponents_recover_the_power_laws():
    ex = exponents(_rows())
    assert np.isclose(ex["a"]["wall"], 1.0) and np.isclose(ex["b"]["wall"], 1.5)
    assert all(np.isclose(ex["b"][p], 1.5) for p in PHASE_NAMES)
    assert np.isclose(ex["b"]["lapy_wall"], 1.0)


def test_table_and_figure(tmp_path):
    doc = {"k": 50, "phases": list(PHASE_NAMES), "rows": _rows()}
    doc["exponents"] = exponents(doc["rows"])
    md = sweep_markdown(doc)
    assert "| a | 160000 |" in md and "error: MeshError: empty" in md and "| b | 1.50 |" in md
    plot_sweep(doc, tmp_path / "sweep.png")
    assert (tmp_path / "sweep.png").stat().st_size > 10_000
