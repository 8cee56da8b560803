"""Off-screen PNG rendering of scalar fields and curves on triangle meshes (matplotlib Agg).

matplotlib was chosen because it installs from PyPI wheels and renders with no display and no
system OpenGL libraries (pyvista/vtk load the system's Mesa EGL/OSMesa libraries, which a plain
``pip install`` does not provide).

Depth handling
--------------
The scene is projected orthographically into view space here, not by ``mplot3d``, so the
order of drawing is ours:

- Surfaces: painter's algorithm. Faces are sorted by the view-space depth of their centroids
  and drawn back to front as one 2-D ``PolyCollection``; a face closer to the camera always
  paints over the faces behind it. Each face is stroked in its own colour so that antialiasing
  leaves no background-coloured seams between neighbours.
- Curves and iso-lines: a z-buffer. The faces are rasterized into a depth image (one depth per
  pixel, the nearest surface), every curve segment is cut into pieces a few pixels long, and a
  piece is drawn only if its midpoint is not behind the z-buffer (with a tolerance of one
  pixel's depth range, so a curve lying on the visible surface is never dropped).

Painter's sorting by centroid can still mis-order two faces that overlap on screen with
interleaved depths (possible only where the surface folds within a face's width); curves are
exact up to the z-buffer's pixel size.

Scalar fields get a colour bar (``colorbar=True``, the default).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")  # no display: must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import colormaps  # noqa: E402
from matplotlib.cm import ScalarMappable  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
from scipy.ndimage import maximum_filter  # noqa: E402

from experiments.report.camera import up_rotation, view_frame  # noqa: E402

__all__ = [
    "render_scalar",
    "render_panels",
    "level_set_segments",
    "zbuffer",
    "visible_pieces",
]

# Fraction of a panel's width kept for the colour bar (bar, ticks and label).
_CBAR_FRACTION = 0.2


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


def _face_normals(P: np.ndarray) -> np.ndarray:
    """Unit normals of the triangles ``P`` (m, 3, 3); zero for degenerate ones."""
    fn = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    return fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)


def zbuffer(
    T: np.ndarray, depth: np.ndarray, origin: np.ndarray, pixel: float, shape: tuple[int, int]
) -> np.ndarray:
    """Depth image of projected triangles: the smallest depth covering each pixel centre.

    The rasterization is vectorized over triangles of similar size: a triangle whose bounding
    box spans at most ``s`` pixels is tested at the ``s × s`` pixel centres of its box, for
    ``s`` = 1, 2, 4, … in turn.

    Parameters
    ----------
    T : (m, 3, 2) array
        Screen coordinates of the triangle corners.
    depth : (m, 3) array
        Depth of each corner (larger is farther from the camera).
    origin : (2,) array
        Screen coordinates of the lower-left corner of pixel (0, 0).
    pixel : float
        Pixel size in screen units.
    shape : (rows, cols)
        Image size; row ``i`` spans screen y in ``origin[1] + [i, i + 1] * pixel``.

    Returns
    -------
    (rows, cols) float array, ``inf`` where no triangle covers the pixel centre.
    """
    rows, cols = shape
    z = np.full(rows * cols, np.inf)
    Q = (np.asarray(T, dtype=np.float64) - origin) / pixel - 0.5  # pixel centres at integers
    lo = np.floor(Q.min(axis=1)).astype(np.int64) + 1
    hi = np.floor(Q.max(axis=1)).astype(np.int64)
    span = np.maximum(hi - lo + 1, 0).max(axis=1)
    x0, y0 = Q[:, 0, 0], Q[:, 0, 1]
    e1, e2 = Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    ok = (np.abs(det) > 1e-12) & (span > 0)
    s = 1
    while True:
        sel = np.flatnonzero(ok & (span <= s) & (span > s // 2))
        # bounded chunks: every triangle of the chunk is tested at s*s candidate pixels
        step = max(1, 4_000_000 // (s * s))
        for c0 in range(0, len(sel), step):
            idx = sel[c0 : c0 + step]
            oy, ox = np.divmod(np.arange(s * s), s)
            px = lo[idx, 0, None] + ox[None, :]
            py = lo[idx, 1, None] + oy[None, :]
            dx, dy = px - x0[idx, None], py - y0[idx, None]
            inv = 1.0 / det[idx, None]
            b1 = (dx * e2[idx, 1, None] - dy * e2[idx, 0, None]) * inv
            b2 = (e1[idx, 0, None] * dy - e1[idx, 1, None] * dx) * inv
            b0 = 1.0 - b1 - b2
            tol = -1e-9
            inside = (b0 >= tol) & (b1 >= tol) & (b2 >= tol)
            inside &= (px >= 0) & (px < cols) & (py >= 0) & (py < rows)
            d = depth[idx]
            zz = b0 * d[:, 0, None] + b1 * d[:, 1, None] + b2 * d[:, 2, None]
            np.minimum.at(z, (py * cols + px)[inside], zz[inside])
        if not (ok & (span > s)).any():
            break
        s *= 2
    return z.reshape(rows, cols)


def visible_pieces(
    segs: np.ndarray,
    z: np.ndarray,
    origin: np.ndarray,
    pixel: float,
    tol: float,
    piece_px: float = 3.0,
    min_run: int = 0,
) -> np.ndarray:
    """Cut view-space segments into short pieces and keep those not behind the z-buffer.

    Parameters
    ----------
    segs : (s, 2, 3) array
        Segments in view coordinates (screen x, screen y, depth).
    z : (rows, cols) array
        Depth image from :func:`zbuffer`.
    origin, pixel
        Its placement, as in :func:`zbuffer`.
    tol : float
        Depth tolerance: a piece whose midpoint is at most ``tol`` behind the farthest depth of
        the 3 × 3 pixels around it is visible (the neighbourhood absorbs the depth change
        across one pixel on steep faces).
    piece_px : float
        Length of the pieces in pixels.
    min_run : int
        For consecutive segments of one polyline: hidden runs shorter than ``min_run`` pieces
        between visible ones are drawn, then visible runs shorter than ``min_run`` are
        dropped. Where a curve runs along a silhouette its visibility flickers from piece to
        piece; this draws it as a few solid runs instead of dots.

    Returns
    -------
    (p, 2, 2) array of visible pieces in screen coordinates.
    """
    if not len(segs):
        return np.zeros((0, 2, 2))
    a, b = segs[:, 0], segs[:, 1]
    n = np.clip(np.ceil(np.linalg.norm(b[:, :2] - a[:, :2], axis=1) / (piece_px * pixel)), 1, 256)
    n = n.astype(np.int64)
    which = np.repeat(np.arange(len(segs)), n)
    k = np.arange(len(which)) - np.repeat(np.cumsum(n) - n, n)
    t0 = (k / n[which])[:, None]
    t1 = ((k + 1) / n[which])[:, None]
    d = b[which] - a[which]
    p0, p1 = a[which] + t0 * d, a[which] + t1 * d
    mid = (p0 + p1) / 2
    zmax = maximum_filter(np.where(np.isfinite(z), z, -np.inf), size=3, mode="nearest")
    rows, cols = z.shape
    j = np.floor((mid[:, 0] - origin[0]) / pixel).astype(np.int64)
    i = np.floor((mid[:, 1] - origin[1]) / pixel).astype(np.int64)
    inside = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
    front = np.ones(len(mid), dtype=bool)
    zi = zmax[i[inside], j[inside]]
    front[inside] = ~np.isfinite(zi) | (mid[inside, 2] <= zi + tol)
    if min_run > 1:
        front = _drop_short_runs(~_drop_short_runs(~front, min_run, inner=True), min_run)
    return np.stack([p0[front, :2], p1[front, :2]], axis=1)


def _drop_short_runs(mask: np.ndarray, n: int, inner: bool = False) -> np.ndarray:
    """``mask`` with its runs of ``True`` shorter than ``n`` set to ``False`` (with ``inner``,
    only runs that have a ``False`` neighbour on both sides)."""
    m = np.asarray(mask, dtype=bool).copy()
    if not m.any():
        return m
    edges = np.diff(np.r_[0, m.astype(np.int8), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    short = ends - starts < n
    if inner:
        short &= (starts > 0) & (ends < len(m))
    for a, b in zip(starts[short], ends[short], strict=True):
        m[a:b] = False
    return m


def _color_range(fv, diverging, vmin, vmax) -> tuple[float, float]:
    finite = np.isfinite(fv)
    if not finite.any():
        lo, hi = 0.0, 1.0
    elif diverging:
        amax = float(np.max(np.abs(fv[finite])))
        lo, hi = -amax, amax
    else:
        lo, hi = float(fv[finite].min()), float(fv[finite].max())
    lo = lo if vmin is None else vmin
    hi = hi if vmax is None else vmax
    if hi <= lo:
        hi = lo + 1.0
    return lo, hi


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
    cax=None,
    hide_back: bool = True,
    shading: float = 0.6,
    up: str = "z",
    colorbar: bool = True,
    colorbar_label: str | None = None,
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
        Polylines drawn over the surface; the parts hidden behind the surface are left out.
    curve_colors : colour or sequence of colours, optional
        One colour for all curves or one per curve (default: a qualitative cycle).
    view : (elev, azim)
        Camera angles in degrees (matplotlib's ``view_init`` convention), orthographic.
    title : str, optional
    size_px : (width, height)
        Image size in pixels (with ``dpi``).
    ax : matplotlib Axes, optional
        A 2-D axes to draw into (for panels) instead of a new figure.
    cax : matplotlib Axes, optional
        Axes for the colour bar when ``ax`` is given (default: a strip right of ``ax``).
    hide_back : bool
        Leave out the parts of curves and iso-lines hidden behind the surface (z-buffer test).
    shading : float
        Strength of the normal-based light shading in [0, 1].
    up : {"z", "y", "x"}
        Which model axis is drawn vertical (by a rotation of the scene; curves follow).
    colorbar : bool
        Draw a colour bar when ``values`` is given.
    colorbar_label : str, optional
        Label of the colour bar.

    Returns
    -------
    matplotlib Axes
    """
    R = view_frame(view) @ up_rotation(up)
    # view coordinates: screen x, screen y, depth (larger = farther from the camera)
    W = np.asarray(V, dtype=np.float64) @ R.T
    W[:, 2] *= -1.0
    F = np.asarray(F, dtype=np.int64)
    n, m = len(W), len(F)
    own = ax is None
    want_bar = colorbar and values is not None
    if own:
        fig = plt.figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
        top = 1.0 if title is None else 1 - 30 / size_px[1]
        right = 1 - _CBAR_FRACTION if want_bar else 1.0
        ax = fig.add_axes((0, 0, right, top))
        if want_bar:
            cax = fig.add_axes((right + 0.015, 0.15 * top, 0.025, 0.7 * top))
    fig = ax.figure
    cv = _corner_values(values, n, m, F)
    P = W[F]
    fn = _face_normals(P)
    norm = cm = None
    if cv is None:
        rgba = np.tile(np.array([0.78, 0.78, 0.8, 1.0]), (m, 1))
    else:
        fv = cv.mean(axis=1)
        norm = Normalize(*_color_range(fv, diverging, vmin, vmax))
        cm = colormaps[cmap or ("RdBu_r" if diverging else "viridis")]
        rgba = cm(norm(fv))
    # two-sided headlight tilted to the upper left of the screen (in view coordinates the
    # camera looks along +depth)
    light = np.array([-0.3, 0.4, -1.0])
    light /= np.linalg.norm(light)
    lum = np.abs(fn @ light)
    lum = lum / max(float(lum.max()), 1e-12)
    rgba = rgba.copy()
    rgba[:, :3] *= (1 - shading) + shading * lum[:, None]

    order = np.argsort(-P[:, :, 2].mean(axis=1), kind="stable")  # back to front
    poly = PolyCollection(
        P[order, :, :2],
        facecolors=rgba[order],
        edgecolors=rgba[order],
        linewidths=0.3,
        zorder=1,
    )
    ax.add_collection(poly)

    lo_b, hi_b = W.min(axis=0), W.max(axis=0)
    diag = float(np.linalg.norm(hi_b - lo_b))
    center = (lo_b + hi_b) / 2
    # a 4 % margin around the projected bounding box (per screen axis, so a tall shape drawn
    # next to its colour bar is not pushed away from it by empty space)
    half = 0.52 * np.maximum(hi_b - lo_b, 1e-12 * diag)[:2]

    line_sets = []
    if contours is not None and cv is not None:
        a = np.abs(cv)
        amax = float(a.max())
        levels = (
            np.linspace(0, amax, int(contours) + 2)[1:-1]
            if np.isscalar(contours)
            else np.asarray(contours, dtype=float)
        )
        segs = [level_set_segments(W, F, a, lv) for lv in levels]
        segs = np.concatenate(segs) if segs else np.zeros((0, 2, 3))
        line_sets.append((segs, contour_color, 0.7, 2, 0))  # unordered: no run cleaning
    if curves:
        if curve_colors is None:
            palette = plt.get_cmap("tab10").colors
            colors = [palette[i % 10] for i in range(len(curves))]
        elif isinstance(curve_colors, str):
            colors = [curve_colors] * len(curves)
        else:
            colors = list(curve_colors)
        for c, col in zip(curves, colors, strict=False):
            c = np.asarray(c, dtype=np.float64) @ R.T
            c[:, 2] *= -1.0
            if len(c) < 2:
                continue
            line_sets.append((np.stack([c[:-1], c[1:]], axis=1), col, curve_width, 3, 3))
    if line_sets:
        # z-buffer at about the panel's pixel resolution (bounded for large figures)
        bb = ax.get_position()
        w_px = fig.get_size_inches() * fig.dpi * np.array([bb.width, bb.height])
        res = int(np.clip(max(w_px), 200, 1200))
        pixel = 2 * float(half.max()) / res
        origin = center[:2] - half
        shape = tuple(int(np.ceil(2 * h / pixel)) + 1 for h in half[::-1])
        z = zbuffer(P[:, :, :2], P[:, :, 2], origin, pixel, shape)
        tol = max(1e-3 * diag, 1.5 * pixel)
        for segs, col, lw, zo, run in line_sets:
            if hide_back:
                pieces = visible_pieces(segs, z, origin, pixel, tol, min_run=run)
            else:
                pieces = segs[:, :, :2]
            ax.add_collection(
                LineCollection(pieces, colors=[col], linewidths=lw, capstyle="round", zorder=zo)
            )

    ax.set_xlim(center[0] - half[0], center[0] + half[0])
    ax.set_ylim(center[1] - half[1], center[1] + half[1])
    ax.set_aspect("equal", adjustable="box")
    if want_bar:
        ax.set_anchor("E")  # next to the colour bar
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=10)
    if want_bar:
        if cax is None:
            cax = ax.inset_axes((1.02, 0.15, 0.035, 0.7))
        cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cm), cax=cax)
        cb.locator = MaxNLocator(nbins=5)
        cb.update_ticks()
        cb.ax.tick_params(labelsize=7)
        if colorbar_label:
            # above the bar, where it cannot collide with tick labels of any width
            cb.ax.set_title(colorbar_label, fontsize=8, loc="left")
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
        Keyword arguments of :func:`render_scalar` per panel (``V``, ``F`` required; ``path``,
        ``ax`` and ``cax`` are set here). A panel with ``values`` gets its colour bar at its
        right edge.
    path : path-like
        PNG to write.
    ncols : int
        Panels per row.
    panel_px : (width, height)
        Size of one panel in pixels.
    suptitle : str, optional
        Title of the whole figure.
    """
    if not panels:
        raise ValueError("render_panels needs at least one panel")
    ncols = max(1, min(ncols, len(panels)))
    nrows = -(-len(panels) // ncols)
    W_px, H_px = ncols * panel_px[0], nrows * panel_px[1]
    head = 40 if suptitle else 0
    fig = plt.figure(figsize=(W_px / dpi, (H_px + head) / dpi), dpi=dpi)
    total_h = H_px + head
    for i, kw in enumerate(panels):
        kw = dict(kw)
        kw.pop("path", None)
        r, c = divmod(i, ncols)
        # panel cell in figure fractions, 30 px kept for the panel title
        x0 = c * panel_px[0] / W_px
        w = panel_px[0] / W_px
        y0 = (H_px - (r + 1) * panel_px[1]) / total_h
        h = (panel_px[1] - 30) / total_h
        bar = kw.get("colorbar", True) and kw.get("values") is not None
        right = w * (1 - _CBAR_FRACTION) if bar else w
        ax = fig.add_axes((x0, y0, right, h))
        cax = (
            fig.add_axes((x0 + right + 0.01 * w, y0 + 0.15 * h, 0.035 * w, 0.7 * h))
            if bar
            else None
        )
        render_scalar(kw.pop("V"), kw.pop("F"), kw.pop("values", None), ax=ax, cax=cax, **kw)
    if suptitle:
        fig.suptitle(suptitle, fontsize=12, y=1 - 8 / total_h, va="top")
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
