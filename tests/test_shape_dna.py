"""Multi-bundle Shape-DNA (descriptors.signatures.shape_dna)."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.signatures.shape_dna import (
    DescriptorMismatch,
    check_compatible,
    distance,
    required_k,
    shape_dna,
)
from descriptors.surfaces.genus_surface import genus_surface
from descriptors.surfaces.perturbations import rigid_motion, scale
from descriptors.surfaces.sphere import sphere

K = 20
INVARIANT = ("trivial", "pooled", "ranked")


@pytest.fixture(scope="module")
def genus2():
    # β = 4, 16 bundles; an irregular marching-cubes mesh (3452 vertices)
    return genus_surface(2, 20, 0)


def _spectra(V, F, generators="shortest", root=None):
    return solve_bundles(prepare(V, F, generators=generators, root=root), required_k(K), "all")


@pytest.fixture(scope="module")
def variants(genus2):
    V, F = genus2
    return {
        "shortest": _spectra(V, F),
        "bfs": _spectra(V, F, "bfs"),
        "bfs-root": _spectra(V, F, "bfs", root=5),
        "shortest-root": _spectra(V, F, "shortest", root=100),
    }


@pytest.mark.parametrize("form", INVARIANT)
@pytest.mark.parametrize("normalization", ["area", "weyl", "none"])
def test_invariant_forms_do_not_depend_on_generators(variants, form, normalization):
    ref = shape_dna(variants["shortest"], K, form, normalization)
    assert ref.values.shape == ((K,) if form == "trivial" else (16 * K,))
    for name, s in variants.items():
        d = shape_dna(s, K, form, normalization)
        np.testing.assert_allclose(d.values, ref.values, rtol=1e-8, err_msg=name)
        assert distance(d, ref) < 1e-8 * np.linalg.norm(ref.values)


def test_generator_variants_really_differ(variants):
    # otherwise the test above proves nothing: the generator loops differ ...
    g = [
        tuple(map(tuple, (x.edges for x in s.problem.generators.generators)))
        for s in variants.values()
    ]
    assert len({tuple(map(len, x)) for x in g} | {x for x in g}) > 1
    # ... and so does the labelled form, which is only a permutation of the same blocks
    ref = shape_dna(variants["shortest"], K, "labelled").values.reshape(-1, K)
    differs = 0
    for s in variants.values():
        lab = shape_dna(s, K, "labelled").values.reshape(-1, K)
        np.testing.assert_allclose(lab[0], ref[0], rtol=1e-8)  # trivial block first, fixed
        differs += not np.allclose(lab, ref, rtol=1e-6)
        # each block matches exactly one block of the reference: a permutation
        dist = np.abs(lab[1:, None, :] - ref[None, 1:, :]).max(axis=2) / ref[1:].max()
        match = dist < 1e-8
        assert np.all(match.sum(axis=1) == 1) and np.all(match.sum(axis=0) == 1)
    assert differs >= 2


def test_rigid_motion_and_uniform_scaling(genus2, variants):
    V, F = genus2
    ref = variants["shortest"]
    moved = _spectra(rigid_motion(V, seed=11), F)
    s = 3.0
    scaled = _spectra(scale(V, s), F)
    for b, bs in zip(ref.bundles, scaled.bundles, strict=True):
        np.testing.assert_allclose(bs.eigenvalues[1:], b.eigenvalues[1:] / s**2, rtol=1e-8)
    for form in INVARIANT:
        d0 = shape_dna(ref, K, form)
        np.testing.assert_allclose(shape_dna(moved, K, form).values, d0.values, rtol=1e-8)
        np.testing.assert_allclose(shape_dna(scaled, K, form).values, d0.values, rtol=1e-8)
        # "none" keeps the scale, so it must change by 1/s²
        np.testing.assert_allclose(
            shape_dna(scaled, K, form, "none").values,
            shape_dna(ref, K, form, "none").values / s**2,
            rtol=1e-8,
        )


def test_forms_drop_only_the_trivial_zero(variants):
    s = variants["shortest"]
    lam0 = s.bundles[0].eigenvalues
    d = shape_dna(s, K, "labelled", "none")
    blocks = d.values.reshape(-1, K)
    np.testing.assert_allclose(blocks[0], lam0[1 : K + 1])  # λ_0 = 0 dropped
    for b, blk in zip(s.bundles[1:], blocks[1:], strict=True):
        np.testing.assert_allclose(blk, b.eigenvalues[:K])  # nothing dropped
    pooled = shape_dna(s, K, "pooled", "none").values
    np.testing.assert_allclose(pooled[K:], np.sort(blocks[1:].ravel()))
    ranked = shape_dna(s, K, "ranked", "none").values.reshape(-1, K)[1:]
    assert [tuple(r) for r in ranked] == sorted(tuple(r) for r in ranked)


def test_mismatched_parameters_raise(variants):
    s = variants["shortest"]
    base = shape_dna(s, K, "pooled")
    others = [
        shape_dna(s, K - 1, "pooled"),
        shape_dna(s, K, "ranked"),
        shape_dna(s, K, "pooled", "weyl"),
        shape_dna(s, K, "pooled", reweight=True),
    ]
    for o in others:
        with pytest.raises(DescriptorMismatch):
            distance(base, o)
        with pytest.raises(DescriptorMismatch):
            check_compatible(o, base)
    # different β: multi-bundle forms never compare; the trivial form does
    Vs, Fs = sphere(2)
    sph = solve_bundles(prepare(Vs, Fs), required_k(K), "all")
    with pytest.raises(DescriptorMismatch):
        distance(shape_dna(sph, K, "pooled"), base)
    assert distance(shape_dna(sph, K), shape_dna(s, K)) > 0
    with pytest.raises(ValueError):
        shape_dna(s, K, "sorted")
    with pytest.raises(ValueError):
        shape_dna(s, K, "pooled", "max")
    with pytest.raises(ValueError):
        shape_dna(s, 10 * K, "pooled")  # more values than computed


def test_weyl_normalization_on_sphere():
    # Unit sphere: λ = l(l+1) with multiplicity 2l+1 (A/4π = 1), so for k in the cluster
    # l² <= k < (l+1)² the Weyl-normalized value is l(l+1) and |λ_k − k| <= l <= √k: Weyl's
    # law λ_k ≈ k holds to O(√k) (the cluster structure), i.e. to 1/√k relative. Allowed:
    # √k + 5 % of k (P1 error on a 2562-vertex icosphere: measured up to 3.8 % for l <= 10).
    V, F = sphere(4)
    s = solve_bundles(prepare(V, F), required_k(100), "trivial")
    d = shape_dna(s, 100, "trivial", "weyl").values
    k = np.arange(1, 101)
    assert np.all(np.abs(d - k)[49:] <= np.sqrt(k[49:]) + 0.05 * k[49:])
    ratio = d[49:] / k[49:]
    assert abs(ratio.mean() - 1) < 0.05  # measured 1.031
    ell = np.floor(np.sqrt(k))
    assert np.all(np.abs(d / (ell * (ell + 1)) - 1) < 0.05)  # the exact spectrum, P1 error
    # area normalization is weyl times 4π
    np.testing.assert_allclose(shape_dna(s, 100, "trivial", "area").values, 4 * np.pi * d)


def test_reweight_divides_by_index(variants):
    s = variants["shortest"]
    for form in ("trivial", "labelled", "ranked"):
        a = shape_dna(s, K, form).values.reshape(-1, K)
        b = shape_dna(s, K, form, reweight=True).values.reshape(-1, K)
        np.testing.assert_allclose(b, a / np.arange(1, K + 1)[None, :], rtol=1e-14)
    # pooled: two blocks, the trivial one (K values) and the merged one (15 K values)
    a = shape_dna(s, K, "pooled").values
    b = shape_dna(s, K, "pooled", reweight=True).values
    np.testing.assert_allclose(b[:K], a[:K] / np.arange(1, K + 1), rtol=1e-14)
    np.testing.assert_allclose(b[K:], a[K:] / np.arange(1, 15 * K + 1), rtol=1e-14)
