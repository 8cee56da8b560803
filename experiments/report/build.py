"""The demo report: one HTML page built from the output folders of the studies.

:func:`build_report` looks for each study's JSON document below the output root and adds its
section (:mod:`experiments.report.sections`) when it is there, in a fixed order: the 3-D view,
the direction fields, retrieval, deformation, real meshes, validation, the paper's figures.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from descriptors.common.provenance import package_versions
from experiments.report.html import esc, page
from experiments.report.sections import (
    deformation_section,
    field_view_section,
    figures_section,
    real_meshes_section,
    retrieval_section,
    validation_section,
    view3d_section,
)


def build_report(
    root: str | os.PathLike, title: str = "bundledna demo", seconds: float | None = None
) -> Path:
    """Write ``root/report.html`` from the experiment outputs found below ``root``.

    Looks for ``view3d/view3d.json`` (the interactive view, :mod:`experiments.report.view3d`),
    ``fields/field_view.json`` (the direction fields, :mod:`experiments.report.field_view`),
    ``retrieval/*_retrieval.json``, ``deformation/*.json`` (the case documents),
    ``real/real_meshes.json``, ``figures/validation.json`` and ``figures/fig*.png``. Images are
    linked by relative paths; the plotly.js bundle is written next to the report.
    """
    root = Path(root)
    parts = [
        f"<h1>{esc(title)}</h1>",
        f"<p class='note'>Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
        + (f" in {seconds:.0f} s" if seconds is not None else "")
        + f"; versions: {esc(json.dumps(package_versions()))}. Raw numbers (CSV/JSON) "
        "sit next to every figure.</p>",
    ]
    scripts = ""
    v3 = root / "view3d" / "view3d.json"
    if v3.is_file():
        section, scripts = view3d_section(root, v3.parent, json.loads(v3.read_text()))
        parts.append(section)
    fv = root / "fields" / "field_view.json"
    if fv.is_file():
        section, field_scripts = field_view_section(
            root, fv.parent, json.loads(fv.read_text()), load_plotly=not scripts
        )
        parts.append(section)
        scripts += field_scripts
    ret = sorted((root / "retrieval").glob("*_retrieval.json"))
    if ret:
        parts.append("<h2>Retrieval: baseline vs trivial vs multi-bundle Shape-DNA</h2>")
        for p in ret:
            parts.append(retrieval_section(root, p.parent, json.loads(p.read_text())))
    dfm = sorted(p for p in (root / "deformation").glob("*.json"))
    if dfm:
        parts.append(
            "<h2>Deformation sensitivity (one handle thickens)</h2>"
            "<p class='note'>SNR = distance of frame t to frame 1 divided by the "
            "standard deviation of the same distance over perturbed copies of frame 1; "
            "hol_tube/hol_along = holonomy of the bundle around the thickened tube and "
            "along the handle; k and distance chosen on one half of the noise draws, "
            "SNR computed with the other half.</p>"
        )
        for p in dfm:
            parts.append(deformation_section(root, p.parent, json.loads(p.read_text())))
    real = root / "real" / "real_meshes.json"
    if real.is_file():
        parts.append("<h2>Real meshes: every bundle's spectrum, and welding</h2>")
        parts.append(real_meshes_section(root, real.parent, json.loads(real.read_text())))
    val = root / "figures" / "validation.json"
    if val.is_file():
        parts.append("<h2>Validation against analytic and 1-D reference spectra</h2>")
        parts.append(validation_section(root, val.parent, json.loads(val.read_text())))
    fig_dir = root / "figures"
    if fig_dir.is_dir() and any(fig_dir.glob("fig*")):
        parts.append("<h2>Paper figures</h2>")
        parts.append(figures_section(root, fig_dir))
    html_text = page(title, parts, scripts)
    out = root / "report.html"
    out.write_text(html_text, encoding="utf-8")
    return out
