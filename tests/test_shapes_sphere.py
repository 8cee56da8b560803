"""The unit spheres (icosphere, Fibonacci lattice): size, closedness, radius and orientation."""

from __future__ import annotations

import numpy as np

from descriptors.surfaces.manifold import check_closed_manifold
from descriptors.surfaces.sphere import fibonacci_sphere, sphere
from tests.surface_reference import signed_volume


def test_sphere():
    V, F = sphere(3)
    assert len(V) == 642 and len(F) == 1280
    check_closed_manifold(F, 2)
    assert np.allclose(np.linalg.norm(V, axis=1), 1)
    assert signed_volume(V, F) > 0.95 * 4 / 3 * np.pi
    V2, _ = sphere(target_vertices=643)
    assert len(V2) == 2562


def test_fibonacci_sphere():
    V, F = fibonacci_sphere(1000)
    assert V.shape == (1000, 3) and F.shape == (1996, 3) and F.dtype == np.int64
    check_closed_manifold(F, 2)  # closed, oriented, genus 0
    assert np.allclose(np.linalg.norm(V, axis=1), 1)
    P = V[F]
    normals = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    assert np.all(np.einsum("ij,ij->i", normals, P.mean(axis=1)) > 0)  # every face outward
    assert signed_volume(V, F) > 0.99 * 4 / 3 * np.pi
