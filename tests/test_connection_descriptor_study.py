"""The connection descriptor study end to end on a tiny dataset and a tiny benchmark."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from descriptors.mesh.readers import read_mesh
from experiments import genus0_dataset
from experiments.connection_descriptor_study import run_study
from experiments.connection_descriptors import VARIANTS, shape_spectra, variant
from experiments.retrieval_descriptors import cotan_spectrum
from experiments.shrec_dataset import Config
from experiments.transforms import TRANSFORMS

TINY = Config(bases=("knot.obj", "spot.obj"), strengths=(1, 2), target_vertices=300, k_max=5)
CLASSES = ("ellipsoid", "peanut", "bump")


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    root = tmp_path_factory.mktemp("connection_study")
    manifest = genus0_dataset.write_dataset(root / "genus0", quick=True, members=3, classes=CLASSES)
    doc = run_study(root / "out", {"genus0": manifest}, TINY, k_max=10, jobs=1)
    return root, doc


def test_tiny_study_writes_every_output(tiny_study):
    root, doc = tiny_study
    out = root / "out"
    for name in doc["files"].values():
        assert (out / name).stat().st_size > 0
    saved = json.loads((out / "connection_study.json").read_text())
    assert saved["variants"] == list(VARIANTS) and saved["params"]["k_max"] == 10
    (part,) = saved["retrieval"]
    assert (part["shapes"], part["classes"], part["beta_counts"]) == (9, 3, {"0": 9})
    rob = saved["robustness"]
    assert rob["bases"] == 2 and rob["genus0_bases"] == ["spot"]
    assert rob["shapes"] == 2 * (1 + len(TRANSFORMS) * 2) - len(rob["transform_failures"])
    md = (out / "connection_study.md").read_text()
    assert "Retrieval, genus0" in md and "Block stability" in md and "| topology |" in md


def test_tiny_study_numbers_are_measures_with_intervals(tiny_study):
    _, doc = tiny_study
    rows = doc["retrieval"][0]["table"] + doc["robustness"]["table"]
    for r in rows:
        for m in ("NN", "mAP"):
            assert 0 <= r[f"{m}_lo"] <= r[m] + 1e-12 <= r[f"{m}_hi"] + 2e-12 <= 1 + 2e-12
    diffs = doc["retrieval"][0]["differences"] + doc["robustness"]["differences"]
    assert {d["difference"] for d in doc["retrieval"][0]["differences"]} == {
        f"{v}-trivial" for v in VARIANTS if v != "trivial"
    }
    for r in diffs:
        assert -1 <= r["mAP_lo"] <= r["mAP"] + 1e-12 <= r["mAP_hi"] + 2e-12 <= 1
        assert r["verdict"] == (
            "gain" if r["mAP_lo"] > 0 else "loss" if r["mAP_hi"] < 0 else "neither"
        )
    pq = pd.read_csv(tiny_study[0] / "out" / "connection_robustness_per_query.csv")
    assert len(pq) == doc["robustness"]["queries"] * len(VARIANTS) * 2  # both rules


def test_scaling_moves_no_block_and_every_block_is_measured(tiny_study):
    _, doc = tiny_study
    rob = doc["robustness"]
    assert rob["scale_max_rel_diff"] < 1e-8
    stab = pd.DataFrame(rob["stability"])
    assert set(stab["block"]) == {"trivial", "T1", "L1", "L2"}
    scale = stab[stab["transformation"] == "scale"]
    assert len(scale) == 8 and (scale["r"] < 1e-6).all()
    # remeshing really moves every block of the genus-0 base
    remesh = stab[(stab["transformation"] == "remesh") & (stab["bases"] == "genus 0")]
    assert (remesh["r"] > 1e-4).all()


def test_trivial_variant_is_classic_shape_dna_and_canonical_blocks_follow_beta(tiny_study):
    root, _ = tiny_study
    sphere_like = sorted((root / "genus0" / "ellipsoid").glob("*.off"))[0]
    knot = root / "out" / "robustness_dataset" / "knot" / "knot_base.off"
    s0, s2 = shape_spectra(str(sphere_like), 6), shape_spectra(str(knot), 6)
    assert (s0.beta, s2.beta) == (0, 2)
    # independent reference: libigl's cotangent Laplacian with the full mass matrix, eigsh
    lam, area = cotan_spectrum(*read_mesh(sphere_like), 7)
    assert np.allclose(variant(s0, "trivial", 6), lam[1:] * area, rtol=1e-7)
    assert len(variant(s0, "connection", 6)) == 24 and len(variant(s2, "connection", 6)) == 12
    assert len(variant(s2, "connection-convention", 6)) == 24
    assert len(variant(s2, "trivial+magnetic", 6)) == 6
