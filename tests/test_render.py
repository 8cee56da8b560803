"""Off-screen PNG rendering (matplotlib Agg): size, content, headless."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
from matplotlib.image import imread

from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments.report.camera import view_frame
from experiments.report.render import (
    _drop_short_runs,
    level_set_segments,
    render_panels,
    render_scalar,
    visible_pieces,
    zbuffer,
)


@pytest.fixture(scope="module")
def torus():
    return torus_of_revolution(1.0, 0.4, 48, 20)


def _img(path):
    img = imread(path)
    return img[..., :3] if img.ndim == 3 else img


def test_scalar_png_size_and_content(torus, tmp_path):
    V, F = torus
    f = np.cos(np.arctan2(V[:, 1], V[:, 0]))
    curve = np.column_stack(
        [
            1.4 * np.cos(np.linspace(0, 2 * np.pi, 50)),
            1.4 * np.sin(np.linspace(0, 2 * np.pi, 50)),
            np.zeros(50),
        ]
    )
    out = tmp_path / "t.png"
    render_scalar(
        V, F, f, out, diverging=True, contours=5, curves=[curve], title="t", size_px=(320, 240)
    )
    assert matplotlib.get_backend().lower() == "agg"  # runs with no display
    img = _img(out)
    assert img.shape[:2] == (240, 320)
    assert img.std() > 0.05  # not blank
    # the diverging map uses both red and blue
    assert (img[..., 0] - img[..., 2] > 0.3).any() and (img[..., 2] - img[..., 0] > 0.3).any()


def test_blank_versus_surface(torus, tmp_path):
    """A grey surface differs from the white background; per-corner values are accepted."""
    V, F = torus
    render_scalar(V, F, None, tmp_path / "g.png", size_px=(200, 200))
    assert _img(tmp_path / "g.png").std() > 0.02
    render_scalar(V, F, np.ones((len(F), 3)), tmp_path / "c.png", size_px=(200, 200))
    with pytest.raises(ValueError):
        render_scalar(V, F, np.ones(7), tmp_path / "bad.png")


def test_panels(torus, tmp_path):
    V, F = torus
    panels = [dict(V=V, F=F, values=V[:, 2], title=f"p{i}", view=(30, 30 * i)) for i in range(3)]
    render_panels(panels, tmp_path / "p.png", ncols=2, panel_px=(150, 100))
    assert _img(tmp_path / "p.png").shape[:2] == (200, 300)


def test_level_set_segments_on_a_plane():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    F = np.array([[0, 1, 2]])
    segs = level_set_segments(V, F, V[F][..., 0], 0.5)  # x = 0.5
    assert segs.shape == (1, 2, 3)
    np.testing.assert_allclose(segs[0, :, 0], 0.5)


def _green(img):
    return (img[..., 1] > 0.6) & (img[..., 0] < 0.35) & (img[..., 2] < 0.35)


def test_curve_behind_the_surface_is_hidden(torus, tmp_path):
    """Seen from above, a circle on the torus's underside is hidden, one on top is drawn."""
    V, F = torus
    th = np.linspace(0, 2 * np.pi, 120)
    ring = np.column_stack([np.cos(th), np.sin(th), np.zeros_like(th)])
    top, bottom = ring + [0, 0, 0.4], ring - [0, 0, 0.4]
    kw = dict(curve_colors="#00ff00", view=(90.0, 0.0), size_px=(240, 240), colorbar=False)
    render_scalar(V, F, None, tmp_path / "bottom.png", curves=[bottom], **kw)
    render_scalar(V, F, None, tmp_path / "top.png", curves=[top], **kw)
    assert _green(_img(tmp_path / "top.png")).sum() > 300
    assert _green(_img(tmp_path / "bottom.png")).sum() == 0
    # without the depth test the hidden circle shows through
    render_scalar(V, F, None, tmp_path / "x.png", curves=[bottom], hide_back=False, **kw)
    assert _green(_img(tmp_path / "x.png")).sum() > 300


def _ray_cast_hidden(P, pts, eps):
    """Exact: a point is hidden if a triangle covers it on screen at a smaller depth."""
    hidden = []
    e1, e2 = P[:, 1, :2] - P[:, 0, :2], P[:, 2, :2] - P[:, 0, :2]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    good = np.abs(det) > 1e-14
    for p in pts:
        d = p[:2] - P[:, 0, :2]
        with np.errstate(all="ignore"):
            b1 = (d[:, 0] * e2[:, 1] - d[:, 1] * e2[:, 0]) / det
            b2 = (e1[:, 0] * d[:, 1] - e1[:, 1] * d[:, 0]) / det
        inside = good & (b1 >= 0) & (b2 >= 0) & (b1 + b2 <= 1)
        z = (1 - b1 - b2) * P[:, 0, 2] + b1 * P[:, 1, 2] + b2 * P[:, 2, 2]
        hidden.append(bool((z[inside] < p[2] - eps).any()))
    return np.array(hidden)


def test_zbuffer_visibility_matches_ray_casting(torus):
    V, F = torus
    R = view_frame((35.0, -60.0))
    W = V @ R.T
    W[:, 2] *= -1  # depth grows away from the camera
    P = W[F]
    lo, hi = W.min(axis=0), W.max(axis=0)
    pixel = float((hi - lo)[:2].max()) / 400
    origin = lo[:2] - 2 * pixel
    shape = tuple(int(np.ceil((hi - lo)[i] / pixel)) + 5 for i in (1, 0))
    z = zbuffer(P[:, :, :2], P[:, :, 2], origin, pixel, shape)
    # z-buffer depth at pixel centres lies on the nearest face: never in front of the surface
    assert np.isfinite(z).sum() > 0.3 * z.size
    rng = np.random.default_rng(0)
    f = rng.choice(len(F), 400, replace=False)
    b = rng.dirichlet(np.ones(3), 400)
    pts = np.einsum("ij,ijk->ik", b, P[f])  # random points on the surface
    segs = np.stack([pts, pts + [1e-9, 0, 0]], axis=1)
    tol = 1e-3 * float(np.linalg.norm(hi - lo))
    seen = np.array(
        [len(visible_pieces(s[None], z, origin, pixel, tol, piece_px=1e9)) == 1 for s in segs]
    )
    truth = ~_ray_cast_hidden(P, pts, tol)
    assert 0.2 < truth.mean() < 0.8  # both kinds are sampled
    assert (seen == truth).mean() > 0.97  # disagreements only within a pixel of a silhouette


def test_colour_bar_only_with_a_scalar_field(torus, tmp_path):
    V, F = torus
    ax = render_scalar(V, F, V[:, 2], tmp_path / "a.png", colorbar_label="z", size_px=(300, 200))
    assert len(ax.figure.axes) == 2  # surface and colour bar
    assert ax.figure.axes[1].get_title(loc="left") == "z"
    ax = render_scalar(V, F, None, tmp_path / "b.png", size_px=(300, 200))
    assert len(ax.figure.axes) == 1
    # the bar shows the whole viridis range in the right strip of the image
    strip = _img(tmp_path / "a.png")[:, -60:]
    yellow = (strip[..., 0] > 0.8) & (strip[..., 1] > 0.8) & (strip[..., 2] < 0.3)
    purple = (strip[..., 0] > 0.2) & (strip[..., 1] < 0.1) & (strip[..., 2] > 0.3)
    assert yellow.any() and purple.any()


def test_drop_short_runs():
    m = np.array([1, 1, 1, 0, 1, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 1], bool)
    np.testing.assert_array_equal(
        _drop_short_runs(m, 3), [1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 0]
    )
    np.testing.assert_array_equal(
        _drop_short_runs(~m, 3, inner=True), ~np.r_[[True] * 11, [False] * 4, [True]]
    )
