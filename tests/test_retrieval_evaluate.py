"""Retrieval measures on hand-made rankings (values computed by hand in the comments)."""

import math

import numpy as np
import pytest

from retrieval.evaluate import evaluate_rankings, interpolated_precision, query_metrics

A, B = True, False


def test_ranking_relevant_first_and_third():
    # R = 2 relevant, list [A, B, A, B, B]
    # NN = 1; FT: 1 of 2 in top 2 -> 0.5; ST: 2 of 2 in top 4 -> 1.0
    # E: rel32 = 2, P = 2/32, R = 2/2 -> 2 P R / (P + R) = (1/8) / (17/16) = 2/17
    # DCG: (1 + 1/log2 3) / (1 + 1/log2 2) = 1.6309298 / 2 = 0.8154649
    # AP: (1/1 + 2/3) / 2 = 0.8333333
    m = query_metrics(np.array([A, B, A, B, B]), 2)
    assert m["NN"] == 1.0
    assert m["FT"] == 0.5
    assert m["ST"] == 1.0
    assert m["E"] == pytest.approx(2 / 17, abs=1e-12)
    assert m["DCG"] == pytest.approx((1 + 1 / math.log2(3)) / 2, abs=1e-12)
    assert m["DCG"] == pytest.approx(0.8154649, abs=1e-6)
    assert m["mAP"] == pytest.approx(5 / 6, abs=1e-12)


def test_ranking_relevant_second_and_fifth():
    # R = 2, list [B, A, B, B, A]
    # NN = 0; FT: 1/2; ST: top 4 holds 1 -> 0.5; E = 2/17 (two relevant among the first 32)
    # DCG: (1/log2 2 + 1/log2 5) / 2 = (1 + 0.4306766) / 2 = 0.7153383
    # AP: (1/2 + 2/5) / 2 = 0.45
    m = query_metrics(np.array([B, A, B, B, A]), 2)
    assert (m["NN"], m["FT"], m["ST"]) == (0.0, 0.5, 0.5)
    assert m["E"] == pytest.approx(2 / 17, abs=1e-12)
    assert m["DCG"] == pytest.approx(0.7153383, abs=1e-6)
    assert m["mAP"] == pytest.approx(0.45, abs=1e-12)


def test_single_relevant_last():
    # R = 1, list [B, B, A]: NN 0, FT 0 (top 1), ST 0 (top 2)
    # E: P = 1/32, R = 1 -> 2/(32 + 1) = 2/33; DCG: (1/log2 3) / 1 = 0.6309298; AP = 1/3
    m = query_metrics(np.array([B, B, A]), 1)
    assert (m["NN"], m["FT"], m["ST"]) == (0.0, 0.0, 0.0)
    assert m["E"] == pytest.approx(2 / 33, abs=1e-12)
    assert m["DCG"] == pytest.approx(0.6309298, abs=1e-6)
    assert m["mAP"] == pytest.approx(1 / 3, abs=1e-12)


def test_e_measure_counts_only_the_first_32():
    # R = 40; the first 32 are relevant, the other 8 relevant come after 10 irrelevant ones.
    # P = 32/32 = 1, R = 32/40 = 0.8 -> E = 2*0.8/1.8 = 0.8888889
    # FT: top 40 holds 32 + 0 (ranks 33..42 are irrelevant... ranks 33-40 are B) -> 32/40 = 0.8
    # ST: top 80 holds all 40 -> 1.0
    rel = np.array([A] * 32 + [B] * 10 + [A] * 8)
    m = query_metrics(rel, 40)
    assert m["E"] == pytest.approx(16 / 18, abs=1e-12)
    assert m["FT"] == pytest.approx(0.8)
    assert m["ST"] == 1.0
    assert m["NN"] == 1.0


def test_perfect_ranking_scores_one():
    m = query_metrics(np.array([A, A, A, B, B]), 3)
    for key in ("NN", "FT", "ST", "DCG", "mAP"):
        assert m[key] == pytest.approx(1.0)
    # E: P = 3/32, R = 1 -> 2*(3/32)/(35/32) = 6/35
    assert m["E"] == pytest.approx(6 / 35)


def test_query_without_relevant_shapes_is_refused():
    with pytest.raises(ValueError):
        query_metrics(np.array([B, B]), 0)


def test_interpolated_precision():
    # [A, B, A, B, B], R = 2: (recall 0.5, P 1), (recall 1, P 2/3)
    # interpolated: r <= 0.5 -> max(1, 2/3) = 1; 0.5 < r <= 1 -> 2/3
    p = interpolated_precision(np.array([A, B, A, B, B]), 2, levels=np.array([0, 0.5, 0.55, 1]))
    np.testing.assert_allclose(p, [1, 1, 2 / 3, 2 / 3])
    # [B, A, B, B, A]: (0.5, 1/2), (1, 2/5) -> [1/2, 1/2, 2/5, 2/5]
    p = interpolated_precision(np.array([B, A, B, B, A]), 2, levels=np.array([0, 0.5, 0.55, 1]))
    np.testing.assert_allclose(p, [0.5, 0.5, 0.4, 0.4])


def test_evaluate_rankings_averages_per_query_and_class():
    # database labels a a b b c; c is a singleton, so it is not a query but is a distractor.
    labels = ["a", "a", "b", "b", "c"]
    rankings = [
        ["a", "b", "b", "c"],  # query 0 (a): NN 1, FT 1, AP 1
        ["b", "a", "b", "c"],  # query 1 (a): NN 0, FT 0 (top 1), ST 1 (top 2), AP 1/2
        ["b", "a", "a", "c"],  # query 2 (b): NN 1, FT 1, AP 1
        ["c", "a", "a", "b"],  # query 3 (b): NN 0, FT 0, ST 0, AP 1/4
    ]
    ev = evaluate_rankings(rankings, labels, ["a", "a", "b", "b"])
    assert ev.shapes == 5 and ev.classes == 3 and ev.queries == 4
    assert ev.metrics["NN"] == pytest.approx(0.5)
    assert ev.metrics["FT"] == pytest.approx(0.5)
    assert ev.metrics["ST"] == pytest.approx((1 + 1 + 1 + 0) / 4)
    assert ev.metrics["mAP"] == pytest.approx((1 + 0.5 + 1 + 0.25) / 4)
    assert ev.per_class["a"]["mAP"] == pytest.approx(0.75)
    assert ev.per_class["b"]["mAP"] == pytest.approx(0.625)
    assert ev.per_class["b"]["queries"] == 2
    assert "c" not in ev.per_class
    # DCG of query 3: relevant at rank 4 -> (1/log2 4) / 1 = 0.5
    assert ev.per_query["DCG"].iloc[3] == pytest.approx(0.5)
