"""Writing a tetrahedral mesh (meshio), in a format :mod:`descriptors.mesh.solid_readers` reads.

A fill by :mod:`descriptors.mesh.tetrahedralize` differs from run to run; kept in a file, the
solid and its spectra can be reproduced.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from descriptors.common.files import atomic_write
from descriptors.mesh.errors import MeshError

# one file per mesh (TetGen's .node/.ele pair is left out)
WRITABLE_FORMATS = {".msh": "gmsh", ".mesh": "medit", ".vtk": "vtk", ".vtu": "vtu"}


def solid_format(path: str | os.PathLike) -> str:
    """meshio's name of the format a tetrahedral mesh is written in at ``path``.

    Raises
    ------
    MeshError
        For an extension outside :data:`WRITABLE_FORMATS`.
    """
    name = Path(path).name
    fmt = WRITABLE_FORMATS.get(Path(path).suffix.lower())
    if fmt is None:
        raise MeshError(
            f"cannot write a tetrahedral mesh as {name!r}: use one of {', '.join(WRITABLE_FORMATS)}"
        )
    return fmt


def write_solid(path: str | os.PathLike, V: np.ndarray, T: np.ndarray) -> Path:
    """Write the tetrahedra ``T`` on the vertices ``V`` to ``path``, whole or not at all.

    Parameters
    ----------
    path : path-like
        Its extension picks the format: ``.msh`` (Gmsh 4.1, binary), ``.mesh`` (Medit),
        ``.vtk`` or ``.vtu``.
    V : (n, 3) float array
    T : (m, 4) int array

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    MeshError
        For an extension outside :data:`WRITABLE_FORMATS`.
    """
    import meshio

    fmt = solid_format(path)
    mesh = meshio.Mesh(np.asarray(V, np.float64), [("tetra", np.asarray(T, np.int64))])
    return atomic_write(path, lambda tmp: meshio.write(os.fspath(tmp), mesh, file_format=fmt))
