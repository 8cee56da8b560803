"""The unit icosphere: size per level, closedness, radius and orientation."""

from __future__ import annotations

import numpy as np

from descriptors.surfaces.manifold import check_closed_manifold
from descriptors.surfaces.sphere import sphere
from tests.surface_reference import signed_volume


def test_sphere():
    V, F = sphere(3)
    assert len(V) == 642 and len(F) == 1280
    check_closed_manifold(F, 2)
    assert np.allclose(np.linalg.norm(V, axis=1), 1)
    assert signed_volume(V, F) > 0.95 * 4 / 3 * np.pi
    V2, _ = sphere(target_vertices=643)
    assert len(V2) == 2562
