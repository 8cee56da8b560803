"""Off-screen PNG rendering (matplotlib Agg): size, content, headless."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
from matplotlib.image import imread

from experiments.render import level_set_segments, render_panels, render_scalar
from experiments.shapes import torus_of_revolution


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
