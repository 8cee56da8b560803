"""Connection Shape-DNA (descriptors.signatures.connection_dna).

References not computed with the code under test: the unit sphere's Laplace–Beltrami spectrum
l(l+1), its tangent bundle's l(l+1) − 1 and the monopole harmonics l(l+1) − (D/2)², each 2l + 1
times (closed forms), and the 1/r² law of a sphere of radius r.
"""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.bundles.connection_spectrum import BundleDegreeError
from descriptors.bundles.problem import prepare
from descriptors.signatures.connection_dna import (
    connection_descriptor,
    connection_dna,
    connection_form,
    connection_spectra,
)
from descriptors.signatures.shape_dna import DescriptorMismatch, distance
from descriptors.surfaces.flat_nonorientable import flat_klein_bottle
from descriptors.surfaces.perturbations import rigid_motion, scale
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from tests.connection_reference import rel_err, sphere_eigenvalues

K = 12


@pytest.fixture(scope="module")
def unit_sphere():
    return prepare(*sphere(4))  # 2562 vertices


@pytest.fixture(scope="module")
def egg():
    # a genus-0 shape without symmetry, so that motions have something to move
    V, F = sphere(3)
    V = V * np.array([1.0, 0.8, 0.6]) + 0.15 * np.array([0.0, 0.0, 1.0]) * V[:, :1] ** 2
    return V, F


def test_unit_sphere_blocks_are_the_closed_forms(unit_sphere):
    d = connection_descriptor(unit_sphere, K)
    assert d.params.form == "connection-t1-d1,2" and d.params.beta == 0
    blocks = d.values.reshape(4, K) / (4 * np.pi)  # λ·area / area of the unit sphere
    ref = {
        "trivial": sphere_eigenvalues(0, K + 1)[1:],  # l(l+1), λ_0 = 0 dropped
        "TM": sphere_eigenvalues(2, K),  # l(l+1) − 1, l ≥ 1
        "L1": sphere_eigenvalues(1, K),  # l(l+1) − 1/4, l = 1/2, 3/2, …
        "L2": sphere_eigenvalues(2, K),  # l(l+1) − 1, l ≥ 1
    }
    # P1 on the 2562-vertex icosphere: the eigenvalues are within 0.8 %, the area within 0.2 %
    for got, (name, want) in zip(blocks, ref.items(), strict=True):
        assert rel_err(got, want) < 1.5e-2, name
    # L_D's lowest level is the field strength 2π|D|/area, |D| + 1 times (holomorphic sections)
    assert np.allclose(d.values[2 * K : 2 * K + 2], 2 * np.pi, rtol=1e-2)
    assert np.allclose(d.values[3 * K : 3 * K + 3], 4 * np.pi, rtol=1e-2)


def test_radius_two_sphere_scales_as_one_over_r_squared():
    V, F = sphere(3)
    p = prepare(2.0 * V, F)
    raw = connection_descriptor(p, 6, normalization="none").values.reshape(4, 6)
    # (l(l+1) − 1)/r² for TM and (l(l+1) − 1/4)/r² for L_1 on the sphere of radius 2
    assert rel_err(raw[1], sphere_eigenvalues(2, 6) / 4) < 2e-2
    assert rel_err(raw[2], sphere_eigenvalues(1, 6) / 4) < 2e-2
    area = connection_descriptor(p, 6).values.reshape(4, 6)
    assert rel_err(area[1], sphere_eigenvalues(2, 6) * 4 * np.pi) < 2e-2


def test_invariant_under_scaling_motion_orientation_and_numbering(egg):
    V, F = egg
    ref = connection_descriptor(prepare(V, F), K).values
    rng = np.random.default_rng(3)
    perm = rng.permutation(len(F))
    variants = {
        "scaled": (scale(V, 3.7), F),
        "moved": (rigid_motion(V, seed=4), F),
        "flipped": (V, F[:, ::-1]),  # degree D becomes −D: the conjugate, same spectrum
        "renumbered": (V, np.roll(F[perm], 1, axis=1)),
    }
    for name, (W, G) in variants.items():
        got = connection_descriptor(prepare(W, G), K).values
        assert np.abs(got - ref).max() < 1e-7 * ref.max(), name
    assert ref[K] > 1.05 * ref[2 * K]  # not round: TM and L_2 differ (equal on the sphere)


def test_genus_one_keeps_tangent_and_leaves_the_convention_out():
    V, F = torus_of_revolution(1.0, 0.4, 40, 16)
    perm = np.random.default_rng(5).permutation(len(F))
    canonical, convention = [], []
    for G in (F, F[perm]):
        p = prepare(V, G)
        canonical.append(connection_descriptor(p, 8))
        convention.append(connection_descriptor(p, 8, flat="convention"))
    s = connection_spectra(prepare(V, F), 8)
    assert s.omitted == (1, 2) and [b.label for b in s.blocks] == ["T1"]
    assert len(canonical[0].values) == 16 and len(convention[0].values) == 32
    assert convention[0].params.form == "connection-t1-d1,2-convention"
    # the canonical blocks do not see the face order; the degree blocks of the solver's
    # flat-part convention do (the reason they are left out on β ≥ 1)
    a, b = (c.values for c in canonical)
    assert np.abs(a - b).max() < 1e-8 * a.max()
    a, b = (c.values[16:] for c in convention)
    assert np.abs(a - b).max() > 1e-3 * a.max()


def test_descriptors_made_differently_never_compare(unit_sphere, egg):
    spectra = connection_spectra(unit_sphere, 10)
    a = connection_dna(spectra, 10)
    other = prepare(*egg)
    assert distance(a, connection_descriptor(other, 10)) > 0
    for b in (
        connection_dna(spectra, 8),
        connection_descriptor(other, 10, degrees=(1,)),
        connection_descriptor(other, 10, normalization="weyl"),
        connection_descriptor(other, 10, flat="convention"),
    ):
        with pytest.raises(DescriptorMismatch):
            distance(a, b)
    # a descriptor cut at a smaller k is the prefix of every block
    cut = connection_dna(spectra, 4).values.reshape(4, 4)
    assert np.array_equal(cut, a.values.reshape(4, 10)[:, :4])
    assert connection_form((1, 2), (3,)) == "connection-t1,2-d3"


def test_non_orientable_and_bad_blocks_are_refused(unit_sphere):
    V, F, L = flat_klein_bottle(1.0, 1.0, 6, 6)
    with pytest.raises(BundleDegreeError, match="orientable"):
        connection_descriptor(prepare(V, F, lengths=L), 4)
    for kw in ({"degrees": (0,)}, {"degrees": (1, 1)}, {"tangent": ("one",)}):
        with pytest.raises(BundleDegreeError):
            connection_descriptor(unit_sphere, 4, **kw)
    with pytest.raises(ValueError, match="normalization"):
        connection_descriptor(unit_sphere, 4, normalization="unit")
    with pytest.raises(ValueError, match="flat part"):
        connection_descriptor(unit_sphere, 4, flat="harmonic")
