"""Genus-g implicit surfaces: topology, size, errors and seeded independent connectivity."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.surfaces.genus_surface import genus_surface, implicit_genus_function
from descriptors.surfaces.manifold import check_closed_manifold
from tests.surface_reference import signed_volume


@pytest.mark.parametrize("genus", [1, 2, 3, 4])
def test_genus_surface_topology(genus):
    V, F = genus_surface(genus, 14)
    assert V.dtype == np.float64 and F.dtype == np.int64 and F.max() + 1 == len(V)
    check_closed_manifold(F, 2 - 2 * genus)
    assert signed_volume(V, F) > 0
    assert len(np.unique(np.round(V, 9), axis=0)) == len(V)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert np.linalg.norm(n, axis=1).min() > 0


def test_genus_surface_size_and_errors():
    V, _ = genus_surface(1, 20)
    assert 1500 < len(V) < 3000
    with pytest.raises(ValueError, match="resolution"):
        genus_surface(2, 3)
    with pytest.raises(ValueError):
        genus_surface(0, 20)


def test_genus_surface_seed_determinism_and_remesh():
    V1, F1 = genus_surface(2, 16, seed=7)
    V2, F2 = genus_surface(2, 16, seed=7)
    V3, F3 = genus_surface(2, 16, seed=8)
    assert np.array_equal(V1, V2) and np.array_equal(F1, F2)
    check_closed_manifold(F3, -2)
    assert len(V1) != len(V3) or not np.allclose(V1, V3)
    # The same surface: all vertices lie near the zero set of the implicit function.
    f, _ = implicit_genus_function(2)
    assert np.abs(f(V3)).max() < 0.02
