"""Benchmark meshes: sphere, torus and genus-2 surface at a target vertex count, cached as .npz.

The meshes are generated once per run into the output folder and every timed subprocess
(bundledna and LaPy alike) loads the same file, so mesh generation is not part of any timing.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from descriptors.mesh.errors import MeshError
from descriptors.mesh.measure import edge_lengths, face_areas_from_lengths
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import DEGENERATE_AREA, validate_mesh
from descriptors.surfaces.torus_of_revolution import torus_of_revolution

log = logging.getLogger(__name__)

SYNTHETIC = ("sphere", "torus", "genus2")


def _torus(n: int) -> tuple[np.ndarray, np.ndarray]:
    # R/r = 2.5: aspect nu/nv = 2.5 gives near-equilateral-ish quads.
    nv = max(3, int(round(np.sqrt(n / 2.5))))
    nu = max(3, int(round(n / nv)))
    return torus_of_revolution(1.0, 0.4, nu, nv)


def _unstick(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Move the vertices of zero-area faces to their neighbours' mean (marching-cubes slivers)."""
    area = face_areas_from_lengths(edge_lengths(V, F))
    # 1000× validate_mesh's threshold, so that the moved vertices clear it comfortably
    bad = np.flatnonzero(~(area > 1e3 * DEGENERATE_AREA * (np.ptp(V, axis=0) ** 2).sum()))
    if not bad.size:
        return V
    V = V.copy()
    for v in np.unique(F[bad]):
        nb = np.unique(F[np.any(F == v, axis=1)])
        V[v] = 0.5 * V[v] + 0.5 * V[nb[nb != v]].mean(axis=0)
    return V


def _genus2(n: int) -> tuple[np.ndarray, np.ndarray]:
    # here, not at the top: the timed workers import this module (load_cached), and
    # genus_surface brings scikit-image, which would add to every LaPy run's start-up
    from descriptors.surfaces.genus_surface import genus_surface

    # measured: ~4.3·2·res² vertices for genus 2
    res = int(round(np.sqrt(n / (2 * 4.35))))
    V, F = genus_surface(2, res, seed=0)
    for _ in range(3):
        try:
            validate_mesh(V, F)
            break
        except MeshError:
            V = _unstick(V, F)
    return V, F


def synthetic(kind: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A ``kind`` in :data:`SYNTHETIC` mesh with about ``n`` vertices."""
    if kind == "sphere":
        # here, not at the top, for the reason given in _genus2: descriptors.surfaces.sphere
        # brings libigl
        from descriptors.surfaces.sphere import fibonacci_sphere

        return fibonacci_sphere(n)
    if kind == "torus":
        return _torus(n)
    if kind == "genus2":
        return _genus2(n)
    raise ValueError(f"unknown synthetic mesh {kind!r}")


def cache_mesh(folder: Path, name: str, V: np.ndarray, F: np.ndarray) -> Path:
    """Write V, F to ``folder/name.npz`` (no pickle) and return the path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.npz"
    np.savez(path, V=np.ascontiguousarray(V, np.float64), F=np.ascontiguousarray(F, np.int64))
    return path


def load_cached(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """V, F from a cached .npz, or any mesh file read by descriptors.mesh.readers.read_mesh."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            return z["V"], z["F"]
    return read_mesh(path)
