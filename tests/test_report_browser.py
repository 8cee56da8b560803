"""The demo report: every image it links exists, and a real headless browser loads them all.

The report is built by ``bundledna demo --tiny`` (seconds). The browser part runs when Debian's
``/usr/bin/chromium`` is installed (``apt-get install --no-install-recommends chromium``) and is
skipped otherwise. With ``?check=1`` the page's own script records each
image's ``naturalWidth`` in ``<body data-imgcheck>`` after the load event; ``--dump-dom`` shows it.
The page's first script keeps every uncaught error, failed resource and ``console.error`` call
in ``<body data-errors>``, and the 3-D view and the direction-field view record in ``<body
data-view3d>`` and ``<body data-fieldview>`` that they were drawn and where, so a screenshot can
be cut to a view.
"""

from __future__ import annotations

import html
import json
import os
import shutil
import subprocess
import sys
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None
)


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.tags, self.body = [], [], {}

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "img":
            self.imgs.append(dict(attrs))
        if tag == "body":
            self.body = dict(attrs)


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("demo")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.run(
        [sys.executable, "-m", "bundledna.cli", "demo", "--tiny", "--jobs", "1", "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout == ""  # results to files, progress on stderr
    assert "demo: done" in proc.stderr
    return out / "report.html"


def test_report_links_only_existing_images(report):
    p = _Collect()
    p.feed(report.read_text(encoding="utf-8"))
    assert "table" in p.tags and len(p.imgs) >= 3
    for img in p.imgs:
        src = img["src"]
        assert not Path(src).is_absolute() and "://" not in src, src  # relative paths only
        f = report.parent / src
        assert f.is_file() and f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", src
        assert img.get("alt")


def test_report_sentences_quote_the_measured_numbers(report):
    text = report.read_text(encoding="utf-8")
    doc = json.loads((report.parent / "retrieval" / "generated_retrieval.json").read_text())
    trivial = [r for r in doc["table"] if r["descriptor"] == "trivial"][0]
    assert f"{trivial['mAP']:.3f} [{trivial['mAP_lo']:.3f}, {trivial['mAP_hi']:.3f}]" in text
    deform = json.loads((report.parent / "deformation" / "genus1.json").read_text())
    v = deform["verdict"]
    assert f"χ={v['most_responsive']} (mean SNR {v['most_responsive_mean_snr']:.1f})" in (
        html.unescape(text)
    )


def _body(dom: str) -> dict:
    p = _Collect()
    p.feed(dom)
    return p.body


def _chromium(args: list[str], timeout: int = 90) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as profile:
        cmd = [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            # WebGL through SwiftShader: Chromium still falls back to it by itself, but warns
            # that the automatic fallback is deprecated and will need this flag
            "--enable-unsafe-swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            f"--user-data-dir={profile}",
            *args,
        ]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed")
def test_browser_loads_every_image(report):
    url = report.resolve().as_uri() + "?check=1"
    proc = _chromium(["--virtual-time-budget=10000", "--dump-dom", url])
    assert proc.returncode == 0, proc.stderr[-2000:]
    p = _Collect()
    p.feed(proc.stdout)
    assert "data-imgcheck" in p.body, "the page's load script did not run"
    seen = json.loads(p.body["data-imgcheck"])
    n_imgs = len(_collect_file(report).imgs)
    assert len(seen) == n_imgs >= 3
    for img in seen:
        assert img["complete"] and img["w"] > 0 and img["h"] > 0, img


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed")
def test_browser_screenshot_is_not_blank(report, tmp_path):
    import matplotlib.image as mpimg

    shot = tmp_path / "shot.png"
    proc = _chromium([f"--screenshot={shot}", "--window-size=1200,1600", report.resolve().as_uri()])
    assert shot.is_file(), proc.stderr[-2000:]
    pixels = mpimg.imread(shot)
    assert pixels.shape[0] >= 1000 and pixels.shape[1] == 1200
    assert float(np.std(pixels[..., :3])) > 0.05  # text, tables and plots, not an empty page


def _collect_file(path: Path) -> _Collect:
    p = _Collect()
    p.feed(path.read_text(encoding="utf-8"))
    return p


def test_report_is_offline(report):
    """Scripts come from files next to the report (no CDN); the plotly bundle is there."""
    text = report.read_text(encoding="utf-8")
    srcs = [m.split('"')[1] for m in text.split("<script src=")[1:]]
    assert srcs == ["plotly.min.js"]
    assert (report.parent / "plotly.min.js").stat().st_size > 1_000_000
    assert "cdn.plot.ly" not in text and "https://" not in text.split("<body")[0]


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed")
def test_browser_no_console_errors_and_view_drawn(report):
    url = report.resolve().as_uri() + "?check=1"
    proc = _chromium(
        ["--enable-logging=stderr", "--v=0", "--virtual-time-budget=15000", "--dump-dom", url]
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    body = _body(proc.stdout)
    assert "data-errors" in body, "the page's error collector did not run"
    assert json.loads(body["data-errors"]) == []
    # uncaught exceptions also reach chromium's own console log
    console = [ln for ln in proc.stderr.splitlines() if ":CONSOLE" in ln]
    assert not [ln for ln in console if "Uncaught" in ln or "Error:" in ln], console
    view = json.loads(body.get("data-view3d", "{}"))
    assert view.get("drawn") and view.get("webgl"), view
    fields = json.loads(body.get("data-fieldview", "{}"))  # the direction-field view
    assert fields.get("drawn") and fields["rect"][3] > 300, fields


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed")
def test_browser_3d_view_draws_pixels(report, tmp_path):
    """The plot area of the 3-D view holds the mesh: many non-white pixels, red and blue ones
    (the diverging eigenfunction), not a blank WebGL canvas."""
    import matplotlib.image as mpimg

    url = report.resolve().as_uri() + "?check=1"
    dom = _chromium(["--virtual-time-budget=15000", "--window-size=1200,1400", "--dump-dom", url])
    x, y, w, h = json.loads(_body(dom.stdout)["data-view3d"])["rect"]
    shot = tmp_path / "view3d.png"
    proc = _chromium(
        [
            "--virtual-time-budget=15000",
            f"--screenshot={shot}",
            "--window-size=1200,1400",
            report.resolve().as_uri(),
        ]
    )
    assert shot.is_file(), proc.stderr[-2000:]
    px = mpimg.imread(shot)[..., :3]
    assert y + h <= px.shape[0], "the 3-D view is below the screenshot"
    # the scene, without the dropdown (top) and the colour bar (right)
    area = px[int(y + 0.1 * h) : int(y + h), int(x) : int(x + 0.8 * w)]
    assert float(area.std()) > 0.1
    coloured = np.abs(area - 1.0).sum(axis=-1) > 0.3
    assert coloured.mean() > 0.05  # the mesh covers part of the area
    # a first eigenfunction keeps one sign in most faces' gauge: the other sign shows near the
    # transition set only, on a small (light blue on the kitten) part of the mesh
    red = (area[..., 0] - area[..., 2] > 0.1).mean()
    blue = (area[..., 2] - area[..., 0] > 0.1).mean()
    assert red > 0.001 and blue > 0.001, (red, blue)
