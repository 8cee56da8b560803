"""The torus of revolution as an embedded mesh, and its parallel and meridian loops.

Its exact bundle spectra are those of a one-dimensional Sturm–Liouville problem
(:mod:`descriptors.surfaces.sturm_liouville`).
"""

from __future__ import annotations

import numpy as np

from descriptors.surfaces.grid import check_grid, grid_cells

__all__ = ["torus_of_revolution", "torus_loops"]


def torus_of_revolution(R: float, r: float, nu: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Torus ``X(u, v) = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)``.

    Vertex ``(i, j)`` at ``u = 2π i/nu``, ``v = 2π j/nv`` has index ``i*nv + j``. Faces are
    oriented with outward normals (``X_u × X_v`` points out).

    Parameters
    ----------
    R, r : float
        Major and minor radius (``R > r > 0``).
    nu, nv : int
        Samples around the axis and around the tube (at least 3).

    Returns
    -------
    V : numpy.ndarray
        (nu·nv, 3) float64 positions.
    F : numpy.ndarray
        (2·nu·nv, 3) int64 faces.
    """
    if not R > r > 0:
        raise ValueError("need R > r > 0")
    check_grid(nu, nv)
    u = 2 * np.pi * np.arange(nu) / nu
    v = 2 * np.pi * np.arange(nv) / nv
    uu, vv = np.meshgrid(u, v, indexing="ij")
    rho = R + r * np.cos(vv)
    V = np.column_stack(
        [(rho * np.cos(uu)).ravel(), (rho * np.sin(uu)).ravel(), (r * np.sin(vv)).ravel()]
    )
    I, J = grid_cells(nu, nv)
    F = (I % nu) * nv + (J % nv)
    return V, F.astype(np.int64)


def torus_loops(nu: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertex loops of :func:`torus_of_revolution`: the parallel and the meridian.

    Parameters
    ----------
    nu, nv : int
        Same as for the mesh.

    Returns
    -------
    parallel : numpy.ndarray
        (nu,) vertices ``j = 0``, ``i = 0..nu-1`` (the outer equator, around the axis).
    meridian : numpy.ndarray
        (nv,) vertices ``i = 0``, ``j = 0..nv-1`` (around the tube).
    """
    return np.arange(nu, dtype=np.int64) * nv, np.arange(nv, dtype=np.int64)
