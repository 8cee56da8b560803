"""Off-screen PNG rendering of scalar fields and curves on triangle meshes (matplotlib Agg).

matplotlib was chosen because it installs from PyPI wheels and renders with no display and no
system OpenGL libraries (pyvista/vtk need Mesa EGL from the system, FACTS.md). Faces are drawn
as one ``Poly3DCollection`` sorted back to front by matplotlib (painter's algorithm), coloured
per face and shaded by the face normal so the shape reads. Measured: about 0.2 s for 20k faces.

Limitations: there is no depth buffer. Curves and contour lines are drawn on top of the surface;
segments on faces turned away from the viewer are dropped (``hide_back``), but a segment on a
front-facing part hidden behind another part of the surface is still drawn. Painter's sorting
of faces can mis-order a few faces where the surface folds tightly.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")  # no display: must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import colormaps  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

__all__ = ["render_scalar", "render_panels", "level_set_segments", "view_direction"]


def view_direction(view: tuple[float, float]) -> np.ndarray:
    """Unit vector from the scene towards the camera for matplotlib's ``(elev, azim)``."""
    e, a = np.radians(view[0]), np.radians(view[1])
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _up_rotation(up: str) -> np.ndarray:
    """Rotation taking model axis ``up`` to the vertical (z) axis."""
    rots = {
        "z": np.eye(3),
        "y": np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]),
        "x": np.array([[0, 1.0, 0], [0, 0, 1.0], [1.0, 0, 0]]),
    }
    if up not in rots:
        raise ValueError(f"up must be 'x', 'y' or 'z', got {up!r}")
    return rots[up]


def _corner_values(values: np.ndarray | None, n: int, m: int, F: np.ndarray) -> np.ndarray | None:
    """Per-corner (m, 3) values from per-vertex (n,), per-face (m,) or per-corner (m, 3)."""
    if values is None:
        return None
    v = np.asarray(values, dtype=np.float64)
    if v.shape == (m, 3):
        return v
    if v.shape == (n,):
        return v[F]
    if v.shape == (m,):
        return np.repeat(v[:, None], 3, axis=1)
    raise ValueError(
        f"values must have shape ({n},) per vertex, ({m},) per face or ({m}, 3) per corner; "
        f"got {v.shape}"
    )


def level_set_segments(
    V: np.ndarray, F: np.ndarray, corner_values: np.ndarray, level: float
) -> np.ndarray:
    """Segments of the piecewise-linear level set ``f = level`` (vectorized over faces).

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
    corner_values : (m, 3) array
        Value of each face corner (per-corner so sections in a gauge are handled).
    level : float

    Returns
    -------
    (s, 2, 3) array of segment end points.
    """
    c = corner_values - level
    c = np.where(c == 0.0, 1e-300, c)  # an exact hit counts as above the level
    P = V[F]
    pts = []
    crossed = []
    for i, j in ((1, 2), (2, 0), (0, 1)):
        cr = (c[:, i] > 0) != (c[:, j] > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(cr, c[:, i] / (c[:, i] - c[:, j]), 0.0)
        pts.append(P[:, i] + t[:, None] * (P[:, j] - P[:, i]))
        crossed.append(cr)
    crossed = np.stack(crossed, axis=1)
    pts = np.stack(pts, axis=1)  # (m, 3, 3)
    faces = np.flatnonzero(crossed.sum(axis=1) == 2)
    if not faces.size:
        return np.zeros((0, 2, 3))
    which = np.argsort(~crossed[faces], axis=1, kind="stable")[:, :2]
    return np.take_along_axis(pts[faces], which[:, :, None], axis=1)


def _normals(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals and area-weighted vertex normals, flipped outward if the mesh is
    consistently oriented inward (negative signed volume)."""
    P = V[F]
    fn = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    if np.einsum("ij,ij->", P[:, 0], fn) < 0:  # 6 × signed volume
        fn = -fn
    vn = np.zeros_like(V)
    for c in range(3):
        np.add.at(vn, F[:, c], fn)
    unit = fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
    vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-300)
    return unit, vn


def _visible_segments(
    segs: np.ndarray, tree: cKDTree, vn: np.ndarray, eye: np.ndarray, offset: float
) -> np.ndarray:
    """Lift segments off the surface along the nearest vertex normal; drop back-facing ones."""
    if not len(segs):
        return segs
    mids = segs.mean(axis=1)
    _, idx = tree.query(mids)
    n = vn[idx]
    keep = n @ eye > -0.05
    return (segs + offset * n[:, None, :])[keep]


def render_scalar(
    V: np.ndarray,
    F: np.ndarray,
    values: np.ndarray | None = None,
    path: str | os.PathLike | None = None,
    *,
    cmap: str | None = None,
    diverging: bool = False,
    vmin: float | None = None,
    vmax: float | None = None,
    contours: int | Sequence[float] | None = None,
    contour_color: str = "0.15",
    curves: Sequence[np.ndarray] | None = None,
    curve_colors: str | Sequence | None = None,
    curve_width: float = 2.5,
    view: tuple[float, float] = (20.0, -60.0),
    title: str | None = None,
    size_px: tuple[int, int] = (800, 800),
    dpi: int = 100,
    ax=None,
    hide_back: bool = True,
    shading: float = 0.6,
    up: str = "z",
):
    """Render a scalar field (and optional iso-lines and curves) on a mesh to a PNG.

    Parameters
    ----------
    V : (n, 3) float array
    F : (m, 3) int array
    values : (n,) per vertex, (m,) per face, (m, 3) per corner, or None (grey surface)
        Face colour = mean of its corner values. Per-corner values draw a section of a
        nontrivial bundle in its gauge (the colour then jumps only across the transition set).
    path : path-like, optional
        PNG to write (ignored when ``ax`` is given).
    cmap : str, optional
        Colormap (default ``"RdBu_r"`` if ``diverging`` else ``"viridis"``).
    diverging : bool
        Symmetric colour range ``[-max|v|, max|v|]``.
    vmin, vmax : float, optional
        Colour range (overrides the defaults).
    contours : int or sequence of float, optional
        Iso-lines of ``|values|``: an int gives that many evenly spaced levels strictly between
        0 and ``max|values|``; a sequence gives explicit levels of ``|values|``.
    curves : sequence of (k, 3) arrays, optional
        Polylines drawn over the surface (lifted slightly along the normals).
    curve_colors : colour or sequence of colours, optional
        One colour for all curves or one per curve (default: a qualitative cycle).
    view : (elev, azim)
        Camera angles in degrees (matplotlib convention).
    title : str, optional
    size_px : (width, height)
        Image size in pixels (with ``dpi``).
    ax : mpl_toolkits.mplot3d.Axes3D, optional
        Draw into this axes (for panels) instead of a new figure.
    hide_back : bool
        Drop curve/contour segments on faces turned away from the camera (approximate hidden
        line removal; no true occlusion test).
    shading : float
        Strength of the normal-based light shading in [0, 1].
    up : {"z", "y", "x"}
        Which model axis is drawn vertical (by a rotation of the scene; curves follow).

    Returns
    -------
    matplotlib Axes3D
    """
    R = _up_rotation(up)
    V = np.asarray(V, dtype=np.float64) @ R.T
    if curves:
        curves = [np.asarray(c, dtype=np.float64) @ R.T for c in curves]
    F = np.asarray(F, dtype=np.int64)
    n, m = len(V), len(F)
    own = ax is None
    if own:
        fig = plt.figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
        ax = fig.add_axes((0, 0, 1, 1 if title is None else 0.94), projection="3d")
    ax.computed_zorder = False  # our zorders: surface first, lines on top
    cv = _corner_values(values, n, m, F)
    fn, vn = _normals(V, F)
    eye = view_direction(view)
    if cv is None:
        rgba = np.tile(np.array([0.78, 0.78, 0.8, 1.0]), (m, 1))
    else:
        fv = cv.mean(axis=1)
        finite = np.isfinite(fv)
        amax = float(np.max(np.abs(fv[finite]))) if finite.any() else 1.0
        if diverging:
            lo, hi = -amax, amax
        else:
            lo, hi = (float(fv[finite].min()), float(fv[finite].max())) if finite.any() else (0, 1)
        lo = lo if vmin is None else vmin
        hi = hi if vmax is None else vmax
        if hi <= lo:
            hi = lo + 1.0
        cm = colormaps[cmap or ("RdBu_r" if diverging else "viridis")]
        rgba = cm(Normalize(lo, hi)(fv))
    light = np.abs(fn @ (eye + np.array([0.3, 0.3, 0.6]) / 2))
    light = light / max(float(light.max()), 1e-12)
    rgba = rgba.copy()
    rgba[:, :3] *= (1 - shading) + shading * light[:, None]
    poly = Poly3DCollection(V[F], facecolors=rgba, edgecolors="none", linewidths=0, zorder=1)
    ax.add_collection3d(poly)

    lo_b, hi_b = V.min(axis=0), V.max(axis=0)
    diag = float(np.linalg.norm(hi_b - lo_b))
    offset = 4e-3 * diag
    tree = cKDTree(V) if (curves or contours is not None) else None

    if contours is not None and cv is not None:
        a = np.abs(cv)
        amax = float(a.max())
        levels = (
            np.linspace(0, amax, int(contours) + 2)[1:-1]
            if np.isscalar(contours)
            else np.asarray(contours, dtype=float)
        )
        segs = [level_set_segments(V, F, a, lv) for lv in levels]
        segs = np.concatenate(segs) if segs else np.zeros((0, 2, 3))
        if hide_back:
            segs = _visible_segments(segs, tree, vn, eye, offset * 0.5)
        ax.add_collection3d(Line3DCollection(segs, colors=contour_color, linewidths=0.7, zorder=2))

    if curves:
        if curve_colors is None:
            palette = plt.get_cmap("tab10").colors
            colors = [palette[i % 10] for i in range(len(curves))]
        elif isinstance(curve_colors, str):
            colors = [curve_colors] * len(curves)
        else:
            colors = list(curve_colors)
        for c, col in zip(curves, colors, strict=False):
            c = np.asarray(c, dtype=np.float64)
            if len(c) < 2:
                continue
            segs = np.stack([c[:-1], c[1:]], axis=1)
            if hide_back:
                segs = _visible_segments(segs, tree, vn, eye, offset)
            ax.add_collection3d(
                Line3DCollection(segs, colors=[col], linewidths=curve_width, zorder=3)
            )

    center = (lo_b + hi_b) / 2
    half = float((hi_b - lo_b).max()) / 2
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=view[0], azim=view[1])
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=10)
    if own:
        if path is not None:
            fig.savefig(path, dpi=dpi)
        plt.close(fig)
    return ax


def render_panels(
    panels: Sequence[dict],
    path: str | os.PathLike,
    ncols: int = 3,
    *,
    panel_px: tuple[int, int] = (400, 400),
    dpi: int = 100,
    suptitle: str | None = None,
) -> None:
    """Several :func:`render_scalar` views in one PNG.

    Parameters
    ----------
    panels : sequence of dict
        Keyword arguments of :func:`render_scalar` per panel (``V``, ``F`` required; ``path``
        and ``ax`` are set here).
    path : path-like
        PNG to write.
    ncols : int
        Panels per row.
    panel_px : (width, height)
        Size of one panel in pixels.
    """
    if not panels:
        raise ValueError("render_panels needs at least one panel")
    ncols = max(1, min(ncols, len(panels)))
    nrows = -(-len(panels) // ncols)
    fig = plt.figure(figsize=(ncols * panel_px[0] / dpi, nrows * panel_px[1] / dpi), dpi=dpi)
    for i, kw in enumerate(panels):
        kw = dict(kw)
        kw.pop("path", None)
        ax = fig.add_subplot(nrows, ncols, i + 1, projection="3d")
        render_scalar(kw.pop("V"), kw.pop("F"), kw.pop("values", None), ax=ax, **kw)
    # keep room above the panels for the figure title (~35 px) and the panel titles (~35 px)
    top = 1 - (70 if suptitle else 35) / (nrows * panel_px[1])
    fig.subplots_adjust(left=0, right=1, bottom=0, top=top, wspace=0.02, hspace=0.08)
    if suptitle:
        fig.suptitle(suptitle, fontsize=12, y=1 - 8 / (nrows * panel_px[1]), va="top")
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
