"""The HTML report of the demo, and the provenance helpers every experiment uses.

Provenance: :func:`write_json` adds package versions, parameters and a timestamp to every
raw-number file written next to a figure, so a figure can be regenerated and a number traced.
Report: :func:`build_report` writes one HTML page from the JSON outputs of the experiments.
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

from descriptors.common.files import json_text, plain, write_text_atomic
from descriptors.common.provenance import package_versions


def write_json(path: str | os.PathLike, doc: dict, params: dict | None = None) -> Path:
    """Write ``doc`` with ``params``, package versions and a UTC timestamp as JSON.

    Parameters
    ----------
    path : path-like
        Output file (parent folders are created).
    doc : dict
        The numbers.
    params : dict, optional
        Parameters of the run.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    full = {
        "params": plain(params or {}),
        "versions": package_versions(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        **plain(doc),
    }
    return write_text_atomic(path, json_text(full))


def markdown_table(df) -> str:
    """A pandas DataFrame as a GitHub-flavoured Markdown table (no extra dependency)."""
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for row in df.itertuples(index=False):
        cells = []
        for v in row:
            if isinstance(v, float):
                cells.append(f"{v:.3g}" if abs(v) < 1e-2 or abs(v) >= 1e4 else f"{v:.4f}")
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# The HTML report
# ---------------------------------------------------------------------------------------------

# With ?check=1 the page records, after loading, every image's natural size in
# <body data-imgcheck="...">, so a headless browser's --dump-dom shows whether each resolved.
_CHECK_SCRIPT = """<script>
window.addEventListener('load', function () {
  if (!/[?&]check=1/.test(window.location.search)) return;
  var out = [];
  document.querySelectorAll('img').forEach(function (im) {
    out.push({src: im.getAttribute('src'), w: im.naturalWidth, h: im.naturalHeight,
              complete: im.complete});
  });
  document.body.setAttribute('data-imgcheck', JSON.stringify(out));
});
</script>"""

# First script of the page: every uncaught error, failed resource, unhandled promise rejection
# and console.error call is kept in <body data-errors="[...]">, so a DOM dump shows them.
_ERROR_SCRIPT = """<script>
(function () {
  var errs = [];
  function show() {
    if (document.body) document.body.setAttribute('data-errors', JSON.stringify(errs));
  }
  function record(msg) { errs.push(String(msg)); show(); }
  window.addEventListener('error', function (e) {
    var t = e.target;
    if (t && t !== window && (t.src || t.href)) record('failed to load ' + (t.src || t.href));
    else record(e.message || e);
  }, true);
  window.addEventListener('unhandledrejection', function (e) {
    record('unhandled rejection: ' + (e.reason && e.reason.stack || e.reason));
  });
  var original = console.error;
  console.error = function () {
    record(Array.prototype.map.call(arguments, String).join(' '));
    return original.apply(console, arguments);
  };
  document.addEventListener('DOMContentLoaded', show);
})();
</script>"""

_STYLE = """<style>
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 3px 7px; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }
p.note { color: #555; font-size: 0.9em; }
</style>"""


def _esc(text) -> str:
    import html

    return html.escape(str(text))


def _table(rows: list[dict], columns: list[str], fmt=None) -> str:
    fmt = fmt or {}
    head = "".join(f"<th>{_esc(c)}</th>" for c in columns)
    body = []
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c)
            if c in fmt:
                v = fmt[c](r)
            elif isinstance(v, float):
                v = f"{v:.3f}"
            cells.append(f"<td>{_esc('' if v is None else v)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _img(root: Path, path: Path, alt: str) -> str:
    rel = os.path.relpath(path, root)
    return f'<img src="{_esc(rel)}" alt="{_esc(alt)}">'


def _ci(r: dict, m: str) -> str:
    return f"{r[m]:.3f} [{r[m + '_lo']:.3f}, {r[m + '_hi']:.3f}]"


def retrieval_section(root: Path, folder: Path, doc: dict) -> str:
    """HTML of one retrieval study, with sentences generated from its numbers."""
    from retrieval.evaluate import METRIC_NAMES

    rows = {r["descriptor"]: r for r in doc["table"]}
    best = max(rows.values(), key=lambda r: r["mAP"])
    t, p, b = rows["trivial"], rows["pooled"], rows["baseline"]
    d = doc["differences"]["pooled-trivial"]
    rk = doc["differences"]["ranked-trivial"]
    if d["lo"] > 0:
        verdict = "the multi-bundle descriptor retrieves better, and the interval excludes 0"
    elif d["hi"] < 0:
        verdict = "the multi-bundle descriptor retrieves worse, and the interval excludes 0"
    else:
        verdict = (
            "the interval includes 0, so this dataset does not show a difference between the two"
        )
    text = (
        f"<p>{doc['shapes']} shapes in {doc['classes']} classes, every shape queried against all "
        f"others ({doc['queries']} queries). The best mAP is {best['mAP']:.3f} "
        f"({_esc(best['descriptor'])}). Trivial-bundle Shape-DNA reaches mAP {_ci(t, 'mAP')}, "
        f"the pooled multi-bundle descriptor {_ci(p, 'mAP')} and the libigl cotangent baseline "
        f"{_ci(b, 'mAP')} (95 % bootstrap intervals over queries). The paired difference "
        f"pooled − trivial in mAP is {d['mAP_diff']:+.3f} [{d['lo']:+.3f}, {d['hi']:+.3f}]: "
        f"{verdict}. For the ranked multi-bundle descriptor the difference is "
        f"{rk['mAP_diff']:+.3f} "
        f"[{rk['lo']:+.3f}, {rk['hi']:+.3f}]. The baseline and our trivial P1 spectra "
        "discretize the same operator; on "
        f"these meshes they differ by at most {doc['baseline_vs_trivial_max_rel_diff']:.1e} "
        "(relative), so their scores coincide up to ties."
        + (
            " E is the same for every descriptor: its first 32 results already hold the query's "
            "whole class (same-β shapes rank first), so E does not discriminate here."
            if len({r["E"] for r in rows.values()}) == 1
            else ""
        )
        + (
            " Every descriptor is perfect on this dataset (mAP 1): it is too easy to rank them."
            if min(r["mAP"] for r in rows.values()) == 1.0
            else ""
        )
        + "</p>"
        "<p class='note'>Each descriptor's k and distance were chosen by 2-fold class-stratified "
        "cross-validation (selected per fold in the last column); every descriptor ranks "
        "same-β shapes first. Indexing took "
        f"{doc['seconds']['index']:.0f} s, the baseline {doc['seconds']['baseline']:.0f} s.</p>"
    )
    table = _table(
        doc["table"],
        ["descriptor", *METRIC_NAMES, "selected"],
        {m: (lambda r, m=m: _ci(r, m)) for m in METRIC_NAMES},
    )
    pc = doc.get("per_class_mAP")
    if pc:
        labels = sorted(pc["trivial"])
        gain = {lab: pc["ranked"][lab] - pc["trivial"][lab] for lab in labels}
        up = [lab for lab in labels if gain[lab] > 0.005]
        down = [lab for lab in labels if gain[lab] < -0.005]
        text += (
            "<p>Per class (mAP of the held-out queries), the ranked multi-bundle descriptor "
            "gains over the trivial one on "
            + (", ".join(f"{_esc(lab)} ({gain[lab]:+.3f})" for lab in up) or "no class")
            + " and loses on "
            + (", ".join(f"{_esc(lab)} ({gain[lab]:+.3f})" for lab in down) or "no class")
            + ". Classes have few members, so per-class values are noisy.</p>"
        )
        table += _table(
            [{"class": lab, **{d: pc[d][lab] for d in pc}} for lab in labels], ["class", *pc]
        )
    return f"<h3>{_esc(doc['name'])} dataset</h3>{text}{table}" + _img(
        root, folder / doc["files"]["png"], f"retrieval {doc['name']}"
    )


def deformation_section(root: Path, folder: Path, doc: dict) -> str:
    """HTML of one deformation case, with sentences generated from its numbers."""
    v = doc["verdict"]
    rows = doc["summary"]
    flips = "flip" if v["most_responsive_flips_tube"] else "do not flip"
    along = "flip" if doc["hol_along"][v["most_responsive"]] < 0 else "do not flip"
    det = [r for r in rows if r["descriptor"] != "pooled"]
    first = [r["detect_noise"] for r in det if r["detect_noise"] is not None]
    text = (
        f"<p>{_esc(doc['description'])}; {doc['frames']} frames. Measured against the spread "
        f"of the distance over noise draws of frame 1, the most responsive bundle is "
        f"χ={_esc(v['most_responsive'])} (mean SNR {v['most_responsive_mean_snr']:.1f}); its "
        f"sections {flips} sign around the thickened tube (the paper's 'sign flips across the "
        f"tunnel loop'), and {along} sign along the handle (the other reading of that "
        f"sentence). Bundles that flip around "
        f"the tube average SNR "
        f"{v['mean_snr_tube_flip']:.1f}, the others {v['mean_snr_no_tube_flip']:.1f}; the "
        f"trivial bundle (classic Shape-DNA) {v['trivial_mean_snr']:.1f} and the pooled "
        f"multi-bundle descriptor {v['pooled_mean_snr']:.1f}. The first eigenvalue moves most "
        f"for χ={_esc(v['largest_first_eigenvalue_change'])} "
        f"({100 * v['largest_first_eigenvalue_change_value']:.1f} % over the sequence); on "
        f"average {100 * v['mean_first_change_tube_flip']:.1f} % for tube-flipping bundles vs "
        f"{100 * v['mean_first_change_no_tube_flip']:.1f} % for the others. "
        + (
            f"Every bundle passes SNR 3 between frames {min(first)} and {max(first)}. "
            if len(first) == len(det)
            else f"{len(det) - len(first)} bundles never pass SNR 3. "
        )
        + f"{doc['remeshes_used']} of {doc['remeshes_total']} remeshings could be labelled by "
        "holonomy and give the second spread.</p>"
    )
    table = _table(
        rows,
        [
            "descriptor",
            "hol_tube",
            "hol_along",
            "k",
            "metric",
            "snr_noise_mean",
            "snr_noise_last",
            "detect_noise",
            "snr_remesh_last",
            "detect_remesh",
            "rel_change_first",
        ],
    )
    frames = (
        _img(root, folder / doc["files"]["frames"], f"{doc['case']} frames")
        if "frames" in doc["files"]
        else ""
    )
    return (
        f"<h3>{_esc(doc['case'])}</h3>{text}{frames}{table}"
        + _img(root, folder / doc["files"]["curves"], f"{doc['case']} spectral curves")
        + _img(root, folder / doc["files"]["snr"], f"{doc['case']} sensitivity")
    )


def validation_section(root: Path, folder: Path, doc: dict) -> str:
    """HTML of the validation table."""
    import pandas as pd

    df = pd.DataFrame(doc["rows"])
    rates = {}
    for order in (1, 2, 3):
        flat = df[(df["order"] == order) & ~df["shape"].str.contains("revolution")]
        rates[order] = float(flat["rate"].dropna().median()) if len(flat) else float("nan")
    tor = df[df["shape"].str.contains("revolution")]["rate"].dropna()
    ok = sum(c["ok"] for c in doc["checks"])
    text = (
        f"<p>Median observed convergence rates of the eigenvalue error on the flat shapes "
        f"(exact geometry): P1 {rates[1]:.2f}, P2 {rates[2]:.2f}, P3 {rates[3]:.2f} "
        "(theory 2, 4, 6). On the torus of revolution the polyhedral geometry limits every "
        f"order to about h²: median rate {tor.median():.2f}. {ok} of {len(doc['checks'])} "
        "finest-resolution errors are below the stated bounds.</p>"
    )
    table = _table(
        doc["rows"],
        ["shape", "order", "resolution", "h", "dofs", "max_rel_error", "rate"],
        {"max_rel_error": lambda r: f"{r['max_rel_error']:.2e}"},
    )
    return text + table + _img(root, folder / doc["files"]["png"], "validation")


def figures_section(root: Path, fig_dir: Path) -> str:
    """Figs. 7, 9 (with sentences from their JSON), then any other figure PNGs found."""
    parts, shown = [], set()
    f7 = fig_dir / "fig7_spectra.json"
    if f7.is_file():
        d = json.loads(f7.read_text())
        first = d["first_eigenvalue_times_area"]
        nontriv = {c: v for c, v in first.items() if set(c) != {"0"}}
        lo = min(nontriv, key=nontriv.get)
        hi = max(nontriv, key=nontriv.get)
        parts.append(
            f"<h3>Fig. 7: all {len(first)} spectra of a genus-2 surface</h3><p>{d['vertices']} "
            f"vertices, P{d['order']}, first {d['k']} eigenvalues per bundle "
            f"({d['seconds']:.1f} s for all bundles). "
            + (
                f"All {len(first)} spectra are distinct (compared to 6 decimals). "
                if d["distinct_spectra"] == len(first)
                else f"{d['distinct_spectra']} of {len(first)} spectra are distinct (to 6 "
                "decimals; the shape's symmetries make the others coincide). "
            )
            + "The first eigenvalue·area of the nontrivial bundles ranges from "
            f"{nontriv[lo]:.2f} (χ={_esc(lo)}) to {nontriv[hi]:.2f} (χ={_esc(hi)}); only the "
            "trivial bundle has λ_0 = 0.</p>"
        )
        for key in ("png", "shape"):
            parts.append(_img(root, fig_dir / d["files"][key], f"fig7 {key}"))
            shown.add(d["files"][key])
    f9 = fig_dir / "fig9_boundary.json"
    if f9.is_file():
        d = json.loads(f9.read_text())
        fn, fd = (
            d["first_eigenvalue_times_area"]["neumann"],
            d["first_eigenvalue_times_area"]["dirichlet"],
        )
        rise = {c: fd[c] - fn[c] for c in fn}
        parts.append(
            f"<h3>Fig. 9: Dirichlet vs Neumann</h3><p>{_esc(d['mesh'])}: β = {d['beta']}, "
            f"{d['boundary_loops']} boundary loop(s), {d['vertices']} vertices. Dirichlet "
            f"conditions {'raise' if d['dirichlet_above_neumann'] else 'do not always raise'} "
            f"the first eigenvalue of every bundle; the rise in λ_0·area ranges from "
            f"{min(rise.values()):.2f} to {max(rise.values()):.2f} (largest for "
            f"χ={_esc(max(rise, key=rise.get))}). The trivial bundle's λ_0 is 0 only under "
            f"Neumann ({fn['0' * d['beta']]:.1e}).</p>"
        )
        for key in ("png", "eigenfunctions"):
            parts.append(_img(root, fig_dir / d["files"][key], f"fig9 {key}"))
            shown.add(d["files"][key])
    rest = [
        p
        for p in sorted(fig_dir.rglob("*.png"))
        if p.name not in shown and p.name != "validation.png"
    ]
    if rest:
        parts.append("<h3>Other figures (Fig. 8 heat kernel signatures, Fig. 5 cycles)</h3>")
        parts += [
            f"<p class='note'>{_esc(p.relative_to(fig_dir))}</p>" + _img(root, p, p.stem)
            for p in rest
        ]
    return "\n".join(parts)


def view3d_section(root: Path, folder: Path, doc: dict) -> tuple[str, str]:
    """HTML of the interactive 3-D view, and the ``<script>`` tags that draw it.

    Writes ``plotly.min.js`` (the plotly.js bundle of the installed plotly wheel) next to the
    report, so the page needs no network.

    Returns
    -------
    (str, str)
        The section's HTML, and the scripts to place after it (the bundle, then the figure).
    """
    import plotly
    import plotly.offline

    from experiments.view3d import figure_script

    bundle = root / "plotly.min.js"
    js = plotly.offline.get_plotlyjs()
    if not bundle.is_file() or bundle.stat().st_size != len(js.encode("utf-8")):
        bundle.write_text(js, encoding="utf-8")
    found = re.search(r"plotly\.js v(\d+\.\d+\.\d+)", js[:2000])
    js_version = found.group(1) if found else "(unknown version)"
    ev = ", ".join(f"{x:.2f}" for x in doc["eigenvalues_times_area"])
    z = doc["zero_sets"][doc["chi"]]
    r = doc["hks_ratio"][doc["chi"]]
    flips = doc["face_sign_changes"]
    text = (
        f"<p>{_esc(doc['mesh'])} ({doc['vertices']} vertices, β = {doc['beta']}). Shown first: "
        f"eigenfunctions of bundle χ={_esc(doc['chi'])} (λ·area = {ev}), one colour per face "
        "in that face's gauge. Across the dashed transition set S "
        f"({doc['transition_edges']} edges) the colour jumps between red and blue with no "
        "white band: the section's local sign flips there by definition, while at its zero "
        "set it passes through white. The face value of the first eigenfunction changes sign "
        f"across {100 * flips['across_S']:.0f} % of the edges of S and across "
        f"{100 * flips['elsewhere']:.1f} % of the other edges (those its zero set crosses). "
        "The black line is the zero set of the first "
        f"eigenfunction (length {z['length']:.3g}, homology class {_esc(z['class'])}); the "
        "legend adds the zero sets of the other bundles. The dropdown switches to the heat "
        f"kernel signature at t = {doc['hks_time']:.3g} (from {doc['k']} eigenpairs per "
        f"bundle): HKS_χ / HKS_trivial of χ={_esc(doc['chi'])} ranges from {r['min']:.3g} "
        f"to {r['max']:.3g}. Drag to rotate, scroll to zoom.</p>"
        f"<p class='note'>Drawn with plotly.js {_esc(js_version)} (from the plotly "
        f"{_esc(plotly.__version__)} wheel), loaded from plotly.min.js next to this page: no "
        "network access is needed.</p>"
    )
    fig_json = (folder / doc["files"]["figure"]).read_text(encoding="utf-8")
    html_text = (
        "<h2>Interactive 3-D view</h2>" + text + "<div id='view3d' style='height:680px'></div>"
    )
    scripts = '<script src="plotly.min.js"></script>' + figure_script(fig_json, "view3d")
    return html_text, scripts


def build_report(
    root: str | os.PathLike, title: str = "bundledna demo", seconds: float | None = None
) -> Path:
    """Write ``root/report.html`` from the experiment outputs found below ``root``.

    Looks for ``view3d/view3d.json`` (the interactive view, :mod:`experiments.view3d`),
    ``retrieval/*_retrieval.json``, ``deformation/*.json`` (the case documents),
    ``real/real_meshes.json``, ``figures/validation.json`` and ``figures/fig*.png``. Images are
    linked by relative paths; the plotly.js bundle is written next to the report.
    """
    root = Path(root)
    parts = [
        f"<h1>{_esc(title)}</h1>",
        f"<p class='note'>Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
        + (f" in {seconds:.0f} s" if seconds is not None else "")
        + f"; versions: {_esc(json.dumps(package_versions()))}. Raw numbers (CSV/JSON) "
        "sit next to every figure.</p>",
    ]
    scripts = ""
    v3 = root / "view3d" / "view3d.json"
    if v3.is_file():
        section, scripts = view3d_section(root, v3.parent, json.loads(v3.read_text()))
        parts.append(section)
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
        from experiments.real_meshes import real_meshes_section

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
    html_text = (
        "<!DOCTYPE html><html><head><meta charset='utf-8'>"
        f"<title>{_esc(title)}</title>{_ERROR_SCRIPT}{_STYLE}</head><body>"
        + "\n".join(parts)
        + scripts
        + _CHECK_SCRIPT
        + "</body></html>\n"
    )
    out = root / "report.html"
    out.write_text(html_text, encoding="utf-8")
    return out
