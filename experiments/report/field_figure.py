"""A picture of an N-direction field: hatches on the surface and the singularities marked.

The surface is drawn by :func:`experiments.report.render.render_scalar` (painter's algorithm);
the hatches and the singularity markers are tested against its z-buffer
(:func:`~experiments.report.render.zbuffer`, :func:`~experiments.report.render.visible_pieces`),
so that what lies behind the surface is left out.
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")  # no display: must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from scipy.ndimage import maximum_filter  # noqa: E402

from experiments.report.camera import up_rotation, view_frame  # noqa: E402
from experiments.report.render import render_scalar, visible_pieces, zbuffer  # noqa: E402

__all__ = ["render_field"]


def _hatches(V: np.ndarray, F: np.ndarray, vectors: np.ndarray, max_hatches: int) -> np.ndarray:
    """Segments (s, 2, 3) along the directions at a spread-out subset of the vertices."""
    n, N, _ = vectors.shape
    ell = 0.45 * float(np.linalg.norm(V[F[:, 1]] - V[F[:, 0]], axis=1).mean())
    step = max(1, int(np.ceil(n / max_hatches)))
    at = np.arange(0, n, step)
    x, d = V[at][:, None, :], vectors[at]
    if N % 2 == 0:  # directions come in opposite pairs: one segment through the vertex each
        d = d[:, : N // 2]
        segs = np.stack([x - ell * d, x + ell * d], axis=2)
    else:
        segs = np.stack([np.broadcast_to(x, d.shape), x + 2 * ell * d], axis=2)
    return segs.reshape(-1, 2, 3)


def render_field(
    V: np.ndarray,
    F: np.ndarray,
    vectors: np.ndarray,
    positions: np.ndarray,
    indices: np.ndarray,
    path: str | os.PathLike,
    *,
    view: tuple[float, float] = (20.0, -60.0),
    up: str = "z",
    size_px: tuple[int, int] = (900, 900),
    dpi: int = 100,
    max_hatches: int = 4000,
    title: str | None = None,
) -> None:
    """Draw a direction field on its mesh to a PNG, singularities in red (+) and blue (−).

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
    vectors : (n, N, 3) array
        The N unit directions at every vertex.
    positions : (s, 3) array
        Singularities (e.g. the singular faces' centroids).
    indices : (s,) array
        Their indices: the marker's colour is the sign, its size grows with ``|index|``.
    path : path-like
        PNG to write.
    view : (elev, azim)
        Camera angles in degrees, as in :func:`~experiments.report.render.render_scalar`.
    up : {"z", "y", "x"}
    size_px : (width, height)
    dpi : int
    max_hatches : int
        At most this many vertices carry hatches (every k-th vertex).
    title : str, optional
    """
    fig = plt.figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    top = 1.0 if title is None else 1 - 30 / size_px[1]
    ax = fig.add_axes((0, 0, 1, top))
    render_scalar(V, F, None, ax=ax, view=view, up=up, colorbar=False, title=title)
    R = view_frame(view) @ up_rotation(up)

    def to_view(X: np.ndarray) -> np.ndarray:
        W = np.asarray(X, dtype=np.float64) @ R.T
        W[..., 2] *= -1.0
        return W

    W = to_view(V)
    P = W[np.asarray(F)]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    res = 1200
    pixel = max(x1 - x0, y1 - y0) / res
    origin = np.array([x0, y0])
    shape = (int(np.ceil((y1 - y0) / pixel)) + 1, int(np.ceil((x1 - x0) / pixel)) + 1)
    z = zbuffer(P[:, :, :2], P[:, :, 2], origin, pixel, shape)
    diag = float(np.linalg.norm(W.max(axis=0) - W.min(axis=0)))
    tol = max(2e-3 * diag, 1.5 * pixel)
    pieces = visible_pieces(to_view(_hatches(V, F, vectors, max_hatches)), z, origin, pixel, tol)
    ax.add_collection(LineCollection(pieces, colors="0.1", linewidths=0.7, zorder=3))
    if len(positions):
        S = to_view(positions)
        zmax = maximum_filter(np.where(np.isfinite(z), z, -np.inf), size=3, mode="nearest")
        j = np.clip(np.floor((S[:, 0] - origin[0]) / pixel).astype(np.int64), 0, shape[1] - 1)
        i = np.clip(np.floor((S[:, 1] - origin[1]) / pixel).astype(np.int64), 0, shape[0] - 1)
        keep = S[:, 2] <= zmax[i, j] + tol  # not behind the surface
        idx = np.asarray(indices, dtype=np.float64)[keep]
        colors = np.where(idx > 0, "#d62728", "#1f77b4")
        ax.scatter(
            S[keep, 0], S[keep, 1], s=30 + 60 * np.abs(idx), c=colors, zorder=4, edgecolors="white"
        )
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
