"""The robustness benchmark end to end on a tiny configuration, through the command line."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bundledna.cli import main as cli_main
from experiments import shrec_robustness as S
from experiments.retrieval_descriptors import HKS_TIMES, SOG, hks_descriptor, hks_times
from experiments.shrec_evaluation import DESCRIPTORS
from experiments.transforms import TRANSFORMS

TINY = S.Config(bases=("knot.obj", "spot.obj"), strengths=(1, 2), target_vertices=300, k_max=5)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("robustness")
    mp = pytest.MonkeyPatch()
    mp.setattr(S, "QUICK", TINY)
    try:
        code = cli_main(["experiment", "robustness", "--out", str(out), "--quick", "--jobs", "1"])
    finally:
        mp.undo()
    assert code == 0
    return out


def test_tiny_run_writes_every_output(tiny_run):
    for name in ("robustness.csv", "robustness.json", "robustness.md", "robustness.png"):
        assert (tiny_run / name).stat().st_size > 0
    doc = json.loads((tiny_run / "robustness.json").read_text())
    assert doc["bases"] == 2
    assert doc["shapes"] == 2 * (1 + len(TRANSFORMS) * 2) - len(doc["transform_failures"])
    assert doc["queries"] == doc["shapes"] - 2
    assert set(doc["rules"]) == {"beta", "tolerant"}
    assert "| topology |" in (tiny_run / "robustness.md").read_text()


def test_tiny_run_numbers_are_measures(tiny_run):
    doc = json.loads((tiny_run / "robustness.json").read_text())
    for r in doc["table"]:
        for m in ("NN", "mAP"):
            assert 0 <= r[f"{m}_lo"] <= r[m] + 1e-12 <= r[f"{m}_hi"] + 2e-12 <= 1 + 2e-12
    for r in doc["differences"]:
        assert -1 <= r["mAP_lo"] <= r["mAP"] + 1e-12 <= r["mAP_hi"] + 2e-12 <= 1 + 2e-12
    pq = pd.read_csv(tiny_run / "robustness.csv")
    assert set(pq["descriptor"]) == set(DESCRIPTORS)
    assert pq[["NN", "FT", "ST", "E", "DCG", "mAP"]].stack().between(0, 1).all()
    # every query under every rule and descriptor
    assert len(pq) == doc["queries"] * len(DESCRIPTORS) * 2


def test_topology_queries_changed_beta_and_scaling_did_not(tiny_run):
    pq = pd.read_csv(tiny_run / "robustness.csv")
    topo = pq[pq["transformation"] == "topology"]
    assert len(topo) and topo["beta_changed"].all()
    assert set(topo[topo["label"] == "spot"]["beta"]) == {2}  # a tunnel opened
    assert set(topo[topo["label"] == "knot"]["beta"]) == {0}  # a handle closed
    assert not pq[pq["transformation"].isin(["scale", "noise", "remesh"])]["beta_changed"].any()


def test_tiny_run_measures_scale_invariance_and_bending_stretch(tiny_run):
    doc = json.loads((tiny_run / "robustness.json").read_text())
    assert doc["scale_max_rel_diff"]["trivial"] < 1e-8
    assert doc["scale_max_rel_diff"]["baseline"] < 1e-6
    stretch = doc["isometry_edge_stretch"]
    assert set(stretch) == {"1", "2"} and all(v["max"] < 0.05 for v in stretch.values())


def test_heat_trace_descriptor_is_positive_decreasing_and_scale_free():
    lam = 4 * np.pi * np.arange(1, 11, dtype=float)
    h = hks_descriptor(lam, 10)
    assert h.shape == (HKS_TIMES,) and np.all(h > 0) and np.all(np.diff(h) < 0)
    t = hks_times(10)
    assert t[0] == pytest.approx(SOG / (40 * np.pi))
    assert t[-1] == pytest.approx(SOG / (4 * np.pi))
