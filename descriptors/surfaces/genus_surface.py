"""Closed orientable surfaces of genus 1 to 6: marching cubes of a row of smoothly joined tori."""

from __future__ import annotations

from collections.abc import Callable

import igl
import numpy as np

from descriptors.common.extras import require
from descriptors.surfaces.manifold import check_closed_manifold
from descriptors.surfaces.perturbations import random_rotation

__all__ = ["genus_surface", "implicit_genus_function"]

# Geometry of the genus-g implicit surface: g tori of major radius 1 and tube radius 0.35 in a
# row along x. Neighbouring core circles are 1.8 apart, so they cross in two nearby points and
# the thin lens between them is filled by the tubes: the handles join without a new one.
_TORUS_MAJOR = 1.0
_TORUS_MINOR = 0.35
_TORUS_SPACING = 1.8
_BLEND = 0.1


def implicit_genus_function(genus: int) -> tuple[Callable[[np.ndarray], np.ndarray], np.ndarray]:
    """Signed-distance-like function of a row of ``genus`` smoothly joined tori.

    Parameters
    ----------
    genus : int
        Number of handles, 1 to 6.

    Returns
    -------
    f : callable
        ``f(P)`` for points (..., 3): negative inside, positive outside, |∇f| ≈ 1 near the surface.
    box : numpy.ndarray
        (2, 3) lower and upper corners of an axis-aligned box containing the surface.
    """
    if not 1 <= genus <= 6:
        raise ValueError(f"genus must be between 1 and 6, got {genus}")
    centers = (np.arange(genus) - (genus - 1) / 2) * _TORUS_SPACING

    def f(P: np.ndarray) -> np.ndarray:
        P = np.asarray(P, dtype=float)
        x, y, z = P[..., 0], P[..., 1], P[..., 2]
        out = None
        for c in centers:  # a loop over the few handles, not over points
            d = np.sqrt((np.sqrt((x - c) ** 2 + y**2) - _TORUS_MAJOR) ** 2 + z**2) - _TORUS_MINOR
            if out is None:
                out = d
            else:
                # Polynomial smooth minimum: rounds the joint so the surface stays smooth.
                hh = np.clip(0.5 + 0.5 * (d - out) / _BLEND, 0.0, 1.0)
                out = d * (1 - hh) + out * hh - _BLEND * hh * (1 - hh)
        return out

    ext = np.array(
        [centers[-1] + _TORUS_MAJOR + _TORUS_MINOR, _TORUS_MAJOR + _TORUS_MINOR, _TORUS_MINOR]
    )
    return f, np.stack([-ext, ext])


def genus_surface(
    genus: int, resolution: int = 60, seed: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Closed orientable surface of the given genus: marching cubes of a row of joined tori.

    Parameters
    ----------
    genus : int
        Number of handles (1 to 6).
    resolution : int, optional
        Grid cells across the diameter 2 of one core circle (grid spacing ``2 / resolution``).
        Vertices ≈ 4.5 · genus · resolution² (measured: genus 1 gives 1.8k at 20, 12k at 50;
        genus 2 gives 21k at 50; genus 1 gives 200k near 200). When the grid is too coarse for
        the tubes (diameter 0.35 · resolution cells) a ``ValueError`` is raised.
    seed : int, optional
        If given, the sampling grid is shifted by a random sub-cell offset and rotated by a
        random small rotation, which gives an independent connectivity of the same surface
        (the shape itself stays in place).

    Returns
    -------
    V : numpy.ndarray
        (n, 3) float64 positions.
    F : numpy.ndarray
        (m, 3) int64 faces, outward oriented, Euler characteristic ``2 − 2·genus``.

    Raises
    ------
    ValueError
        If the resolution is too coarse to resolve the topology.
    """
    f, box = implicit_genus_function(genus)
    spacing = 2.0 / resolution
    if seed is None:
        Q = np.eye(3)
        offset = np.zeros(3)
    else:
        rng = np.random.default_rng(seed)
        Q = random_rotation(rng, max_angle=0.6)
        offset = rng.uniform(0.0, spacing, size=3)
    # Grid frame: world = Q @ g. Bound the box of the rotated shape, with two cells of margin.
    corners = np.stack(np.meshgrid(*box.T, indexing="ij"), axis=-1).reshape(-1, 3)
    g_corners = corners @ Q  # rows are Q^T p
    lo = g_corners.min(axis=0) - 2 * spacing - offset
    shape = np.ceil((g_corners.max(axis=0) + 2 * spacing - lo) / spacing).astype(int) + 1
    axes = [lo[d] + spacing * np.arange(shape[d]) for d in range(3)]
    values = np.empty(tuple(shape), dtype=np.float32)
    # Evaluate slab by slab so fine grids do not need 3 float64 coordinate arrays at once.
    gy, gz = np.meshgrid(axes[1], axes[2], indexing="ij")
    for start in range(0, shape[0], 16):
        gx = axes[0][start : start + 16]
        G = np.stack(np.broadcast_arrays(gx[:, None, None], gy[None], gz[None]), axis=-1)
        values[start : start + 16] = f(G @ Q.T)
    if not values.min() < 0 < values.max():
        raise ValueError(
            f"genus_surface(genus={genus}, resolution={resolution}): no grid point inside "
            "the surface; the resolution is too coarse, increase it"
        )
    measure = require("skimage.measure", "experiments", "genus_surface (marching cubes)")
    verts, faces, _, _ = measure.marching_cubes(values, level=0.0, spacing=(spacing,) * 3)
    V = (verts.astype(float) + lo) @ Q.T
    V, F = _clean_mesh(V, faces.astype(np.int64), spacing)
    try:
        check_closed_manifold(F, 2 - 2 * genus)
    except ValueError as err:
        raise ValueError(
            f"genus_surface(genus={genus}, resolution={resolution}): {err}; "
            "the resolution is too coarse, increase it"
        ) from err
    return V, F


def _clean_mesh(V: np.ndarray, F: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge duplicate vertices, drop degenerate faces, keep the largest component, orient out."""
    V, _, _, F = igl.remove_duplicate_vertices(V, F, 1e-9 * length)
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])]
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    F = F[np.linalg.norm(n, axis=1) > 1e-12 * length**2]
    _, comp = igl.facet_components(F)
    F = F[comp == np.argmax(np.bincount(comp))]
    V, F, _, _ = igl.remove_unreferenced(V, F)
    # Signed volume by the divergence theorem decides the global orientation.
    P = V[F]
    if np.einsum("ij,ij->", P[:, 0], np.cross(P[:, 1], P[:, 2])) < 0:
        F = F[:, ::-1]
    return np.ascontiguousarray(V, dtype=float), np.ascontiguousarray(F, dtype=np.int64)
