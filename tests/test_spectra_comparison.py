"""Comparing two spectra sets of one surface pairs bundles by their spectra, not their labels."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from descriptors.bundles.solve import bundle_spectra
from descriptors.signatures.spectra_comparison import max_relative_difference
from descriptors.surfaces.torus_of_revolution import torus_of_revolution


@pytest.fixture(scope="module")
def torus():
    V, F = torus_of_revolution(1.0, 0.4, 16, 8)
    return V, F, bundle_spectra(V, F, k=6)


def test_bundles_are_paired_by_their_spectra(torus):
    _, _, ref = torus
    assert len({tuple(b.eigenvalues.round(8)) for b in ref.bundles}) == 4
    reordered = dataclasses.replace(ref, bundles=ref.bundles[::-1])
    assert max_relative_difference(reordered, ref) == 0.0


def test_renumbered_vertices_give_the_same_spectra(torus):
    V, F, ref = torus
    perm = np.random.default_rng(0).permutation(len(V))
    inverse = np.argsort(perm)
    assert max_relative_difference(bundle_spectra(V[perm], inverse[F], k=6), ref) < 1e-10


def test_scaling_changes_every_eigenvalue_but_the_trivial_zero(torus):
    V, F, ref = torus
    scaled = bundle_spectra(1.1 * V, F, k=6)  # λ → λ / 1.21
    assert max_relative_difference(scaled, ref) == pytest.approx(1 - 1 / 1.21, rel=1e-9)
