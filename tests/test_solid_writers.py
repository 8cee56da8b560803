"""Writing tetrahedral meshes: every writable format reads back bit for bit, and an unknown
extension is refused without leaving a file."""

from __future__ import annotations

import numpy as np
import pytest

from descriptors.mesh.errors import MeshError
from descriptors.mesh.solid_readers import read_solid
from descriptors.mesh.solid_writers import WRITABLE_FORMATS, write_solid


@pytest.mark.parametrize("ext", sorted(WRITABLE_FORMATS))
def test_round_trip(tmp_path, ext):
    rng = np.random.default_rng(3)
    V = rng.standard_normal((5, 3))
    T = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])
    path = write_solid(tmp_path / f"two{ext}", V, T)
    V2, T2 = read_solid(path)
    np.testing.assert_array_equal(V2, V)
    np.testing.assert_array_equal(T2, T)
    assert [p.name for p in tmp_path.iterdir()] == [f"two{ext}"]  # no temporary left


def test_unknown_extension(tmp_path):
    with pytest.raises(MeshError, match="cannot write a tetrahedral mesh as 'x.ele'"):
        write_solid(tmp_path / "x.ele", np.zeros((4, 3)), np.array([[0, 1, 2, 3]]))
    assert not list(tmp_path.iterdir())
