"""The report's sections: each turns one study's output files into HTML, sentences from its numbers.

Every builder reads the JSON document a study wrote (and links the figures named in it); none
runs a computation, so the report can be rebuilt from a finished output folder.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd

from descriptors.common.extras import require
from experiments.report.html import esc, figure_script, img, table
from retrieval.evaluate import METRIC_NAMES


def _ci(r: dict, m: str) -> str:
    return f"{r[m]:.3f} [{r[m + '_lo']:.3f}, {r[m + '_hi']:.3f}]"


def retrieval_section(root: Path, folder: Path, doc: dict) -> str:
    """HTML of one retrieval study, with sentences generated from its numbers."""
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
        f"({esc(best['descriptor'])}). Trivial-bundle Shape-DNA reaches mAP {_ci(t, 'mAP')}, "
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
    rows_html = table(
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
            + (", ".join(f"{esc(lab)} ({gain[lab]:+.3f})" for lab in up) or "no class")
            + " and loses on "
            + (", ".join(f"{esc(lab)} ({gain[lab]:+.3f})" for lab in down) or "no class")
            + ". Classes have few members, so per-class values are noisy.</p>"
        )
        rows_html += table(
            [{"class": lab, **{d: pc[d][lab] for d in pc}} for lab in labels], ["class", *pc]
        )
    return f"<h3>{esc(doc['name'])} dataset</h3>{text}{rows_html}" + img(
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
        f"<p>{esc(doc['description'])}; {doc['frames']} frames. Measured against the spread "
        f"of the distance over noise draws of frame 1, the most responsive bundle is "
        f"χ={esc(v['most_responsive'])} (mean SNR {v['most_responsive_mean_snr']:.1f}); its "
        f"sections {flips} sign around the thickened tube (the paper's 'sign flips across the "
        f"tunnel loop'), and {along} sign along the handle (the other reading of that "
        f"sentence). Bundles that flip around "
        f"the tube average SNR "
        f"{v['mean_snr_tube_flip']:.1f}, the others {v['mean_snr_no_tube_flip']:.1f}; the "
        f"trivial bundle (classic Shape-DNA) {v['trivial_mean_snr']:.1f} and the pooled "
        f"multi-bundle descriptor {v['pooled_mean_snr']:.1f}. The first eigenvalue moves most "
        f"for χ={esc(v['largest_first_eigenvalue_change'])} "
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
    rows_html = table(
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
        img(root, folder / doc["files"]["frames"], f"{doc['case']} frames")
        if "frames" in doc["files"]
        else ""
    )
    return (
        f"<h3>{esc(doc['case'])}</h3>{text}{frames}{rows_html}"
        + img(root, folder / doc["files"]["curves"], f"{doc['case']} spectral curves")
        + img(root, folder / doc["files"]["snr"], f"{doc['case']} sensitivity")
    )


def validation_section(root: Path, folder: Path, doc: dict) -> str:
    """HTML of the validation table."""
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
    rows_html = table(
        doc["rows"],
        ["shape", "order", "resolution", "h", "dofs", "max_rel_error", "rate"],
        {"max_rel_error": lambda r: f"{r['max_rel_error']:.2e}"},
    )
    return text + rows_html + img(root, folder / doc["files"]["png"], "validation")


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
            f"{nontriv[lo]:.2f} (χ={esc(lo)}) to {nontriv[hi]:.2f} (χ={esc(hi)}); only the "
            "trivial bundle has λ_0 = 0.</p>"
        )
        for key in ("png", "shape"):
            parts.append(img(root, fig_dir / d["files"][key], f"fig7 {key}"))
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
            f"<h3>Fig. 9: Dirichlet vs Neumann</h3><p>{esc(d['mesh'])}: β = {d['beta']}, "
            f"{d['boundary_loops']} boundary loop(s), {d['vertices']} vertices. Dirichlet "
            f"conditions {'raise' if d['dirichlet_above_neumann'] else 'do not always raise'} "
            f"the first eigenvalue of every bundle; the rise in λ_0·area ranges from "
            f"{min(rise.values()):.2f} to {max(rise.values()):.2f} (largest for "
            f"χ={esc(max(rise, key=rise.get))}). The trivial bundle's λ_0 is 0 only under "
            f"Neumann ({fn['0' * d['beta']]:.1e}).</p>"
        )
        for key in ("png", "eigenfunctions"):
            parts.append(img(root, fig_dir / d["files"][key], f"fig9 {key}"))
            shown.add(d["files"][key])
    rest = [
        p
        for p in sorted(fig_dir.rglob("*.png"))
        if p.name not in shown and p.name != "validation.png"
    ]
    if rest:
        parts.append("<h3>Other figures (Fig. 8 heat kernel signatures, Fig. 5 cycles)</h3>")
        parts += [
            f"<p class='note'>{esc(p.relative_to(fig_dir))}</p>" + img(root, p, p.stem)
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
    plotly = require("plotly", "experiments", "the report's interactive 3-D view")
    offline = require("plotly.offline", "experiments", "the report's interactive 3-D view")

    bundle = root / "plotly.min.js"
    js = offline.get_plotlyjs()
    if not bundle.is_file() or bundle.stat().st_size != len(js.encode("utf-8")):
        bundle.write_text(js, encoding="utf-8")
    found = re.search(r"plotly\.js v(\d+\.\d+\.\d+)", js[:2000])
    js_version = found.group(1) if found else "(unknown version)"
    ev = ", ".join(f"{x:.2f}" for x in doc["eigenvalues_times_area"])
    z = doc["zero_sets"][doc["chi"]]
    r = doc["hks_ratio"][doc["chi"]]
    flips = doc["face_sign_changes"]
    text = (
        f"<p>{esc(doc['mesh'])} ({doc['vertices']} vertices, β = {doc['beta']}). Shown first: "
        f"eigenfunctions of bundle χ={esc(doc['chi'])} (λ·area = {ev}), one colour per face "
        "in that face's gauge. Across the dashed transition set S "
        f"({doc['transition_edges']} edges) the colour jumps between red and blue with no "
        "white band: the section's local sign flips there by definition, while at its zero "
        "set it passes through white. The face value of the first eigenfunction changes sign "
        f"across {100 * flips['across_S']:.0f} % of the edges of S and across "
        f"{100 * flips['elsewhere']:.1f} % of the other edges (those its zero set crosses). "
        "The black line is the zero set of the first "
        f"eigenfunction (length {z['length']:.3g}, homology class {esc(z['class'])}); the "
        "legend adds the zero sets of the other bundles. The dropdown switches to the heat "
        f"kernel signature at t = {doc['hks_time']:.3g} (from {doc['k']} eigenpairs per "
        f"bundle): HKS_χ / HKS_trivial of χ={esc(doc['chi'])} ranges from {r['min']:.3g} "
        f"to {r['max']:.3g}. Drag to rotate, scroll to zoom.</p>"
        f"<p class='note'>Drawn with plotly.js {esc(js_version)} (from the plotly "
        f"{esc(plotly.__version__)} wheel), loaded from plotly.min.js next to this page: no "
        "network access is needed.</p>"
    )
    fig_json = (folder / doc["files"]["figure"]).read_text(encoding="utf-8")
    html_text = (
        "<h2>Interactive 3-D view</h2>" + text + "<div id='view3d' style='height:680px'></div>"
    )
    scripts = '<script src="plotly.min.js"></script>' + figure_script(fig_json, "view3d")
    return html_text, scripts


def field_view_section(
    root: Path, folder: Path, doc: dict, load_plotly: bool = True
) -> tuple[str, str]:
    """HTML of the interactive direction-field view, and the ``<script>`` tags that draw it.

    With ``load_plotly`` the scripts begin by loading the plotly.js bundle next to the report
    (written when missing); without, an earlier section of the page has loaded it.
    """
    offline = require("plotly.offline", "experiments", "the report's interactive field view")

    scripts = ""
    if load_plotly:
        bundle = root / "plotly.min.js"
        js = offline.get_plotlyjs()
        if not bundle.is_file() or bundle.stat().st_size != len(js.encode("utf-8")):
            bundle.write_text(js, encoding="utf-8")
        scripts = '<script src="plotly.min.js"></script>'
    rows = [
        {
            "N": n,
            "λ·area": f"{f['eigenvalue_times_area']:.3f}",
            "singularities": f["singularities"],
            "indices": ", ".join(f"{i:+g}" for i in f["indices"]),
            "index sum": f"{f['index_sum']:g}",
        }
        for n, f in doc["fields"].items()
    ]
    chi = doc["euler_characteristic"]
    sums_ok = all(abs(f["index_sum"] - chi) < 1e-9 for f in doc["fields"].values())
    text = (
        f"<p>{esc(doc['mesh'])} ({doc['vertices']} vertices, χ = {chi}): the globally "
        "smoothest N-direction fields, the lowest eigenvectors of the connection Laplacian of "
        "the N-th power of the tangent bundle (N = 1 vector field, 2 line field, 4 cross "
        "field). Singularities are marked red (positive index) and blue (negative); their "
        "indices add up to χ "
        + ("for every N, as Poincaré–Hopf requires" if sums_ok else "<b>not</b> for every N")
        + ". Drawn at "
        + ("every vertex" if doc["drawn_every"] == 1 else f"every {doc['drawn_every']}th vertex")
        + "; the dropdown switches N, the legend the layers. Drag to rotate, scroll to zoom.</p>"
    )
    fig_json = (folder / doc["files"]["figure"]).read_text(encoding="utf-8")
    html_text = (
        "<h2>Smoothest direction fields</h2>"
        + text
        + table(rows, ["N", "λ·area", "singularities", "indices", "index sum"])
        + "<div id='fieldview' style='height:620px'></div>"
    )
    return html_text, scripts + figure_script(fig_json, "fieldview")


def real_meshes_section(root: Path, folder: Path, doc: dict) -> str:
    """HTML of the real-mesh section of the demo report, sentences from the numbers."""
    rows = doc["meshes"]
    k = doc["params"]["k"]
    total = sum(r["bundles"] for r in rows)
    capped = [r["mesh"] for r in rows if not r["all_bundles"]]
    with_nt = [r for r in rows if r["nontrivial_first_min"] is not None]
    below = sum(r["nontrivial_first_min"] < r["trivial_first"] for r in with_nt)
    text = (
        f"<p>{len(rows)} meshes of <code>data/meshes</code> (sources and licences in "
        f"<code>data/meshes/SOURCES.md</code>), β from {min(r['beta'] for r in rows)} to "
        f"{max(r['beta'] for r in rows)}: the first {k} eigenvalues of {total} bundles in "
        f"{sum(r['seconds'] for r in rows):.0f} s, largest relative residual "
        f"{max(r['max_residual'] for r in rows):.1e}. "
        + (
            f"Above β = {doc['params']['max_beta']} only the trivial bundle was solved "
            f"({esc(', '.join(capped))}). "
            if capped
            else ""
        )
        + f"On {below} of the {len(with_nt)} meshes with nontrivial bundles, some nontrivial "
        "bundle's first eigenvalue lies below the trivial bundle's first nonzero one (a section "
        "that changes sign once around a thin handle costs little energy).</p>"
    )
    shown = [
        {
            "mesh": r["mesh"],
            "vertices": r["vertices"],
            "genus": r["genus"],
            "boundary loops": r["boundary_loops"],
            "β": r["beta"],
            "bundles solved": r["bundles"],
            "trivial λ₁·A": r["trivial_first"],
            "min nontrivial λ₀·A": r["nontrivial_first_min"],
            "max nontrivial λ₀·A": r["nontrivial_first_max"],
            "seconds": f"{r['seconds']:.1f}",
        }
        for r in rows
    ]
    rows_html = table(shown, list(shown[0]))
    welds = doc["weld"]
    wtext = "".join(
        f"<p>Welding, {esc(w['kind'])} of {esc(w['mesh'])}: {w['vertices_before']} vertices, "
        + (
            "refused without <code>--weld</code> ("
            + esc(w["refusal_without_weld"].split(",")[0].split(";")[0])
            + "); "
            if w["refusal_without_weld"]
            else "accepted without welding; "
        )
        + f"welding merged {w['merged']} vertices ({w['collapsed']} collapsed faces), leaving "
        f"{w['vertices_after']}, β = {w['beta']} (original {w['beta_original']}); the largest "
        f"relative eigenvalue difference to the original's spectra is "
        f"{w['max_relative_difference']:.1e}.</p>"
        for w in welds
    )
    return text + rows_html + img(root, folder / doc["files"]["png"], "real meshes") + wtext
