"""Figures of bundle eigenfunctions and zero-set cycles (the paper's Figs. 3–5), as PNG + JSON.

Each ``fig_*`` function writes PNGs into ``out_dir`` and returns a dict of the raw numbers
(eigenvalues, cycle lengths, classes), which :func:`main` also writes as ``cycles_figures.json``.
The real meshes of ``data/meshes`` are used (see :mod:`experiments.data`); where one is
missing, a generated surface stands in (a torus of revolution, and
``descriptors.surfaces.genus_surface.genus_surface`` for genus 2–4).

Usage: ``python -m experiments.figures_cycles OUT_DIR``.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.signatures.geometry_aware import geometry_aware_generators
from descriptors.signatures.zero_sets import bundle_zero_set
from descriptors.surfaces.genus_surface import genus_surface
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments.data import MESHES
from experiments.report.render import render_panels

log = logging.getLogger(__name__)


# camera per real mesh: (view (elev, azim), up axis)
VIEWS = {
    "kitten.off": ((10.0, 150.0), "y"),  # from behind: the tail is the handle
    "eight.off": ((10.0, -80.0), "z"),
    "genus3.off": ((65.0, -70.0), "z"),
    "fertility.obj": ((70.0, -90.0), "z"),
    "torus": ((45.0, -60.0), "z"),
}


def _mesh(name: str, genus_fallback: int | None = None):
    """(label, V, F, view, up) of a real mesh, or a generated stand-in."""
    path = MESHES / name
    if path.is_file():
        V, F = load_mesh(path)
        view, up = VIEWS.get(name, ((20.0, -60.0), "z"))
        return name, V, F, view, up

    if genus_fallback in (None, 1):
        V, F = torus_of_revolution(1.0, 0.4, 80, 32)
        return "torus(R=1,r=0.4)", V, F, *VIEWS["torus"]
    V, F = genus_surface(genus_fallback, resolution=40)
    return f"genus_surface({genus_fallback})", V, F, (60.0, -70.0), "z"


def fig_eigenfunction(out_dir: Path) -> dict:
    """The paper's Fig. 3: first eigenfunction of a nontrivial bundle, diverging colours, |f|
    iso-lines, zero set in black. Values are drawn per corner in the gauge, so the colour jumps
    (red ↔ blue) only across the transition set, where the section changes sign by definition."""
    label, V, F, view, up = _mesh("kitten.off", 1)
    problem = prepare(V, F)
    spectra = solve_bundles(problem, 1, "all")
    b = min(spectra.bundles[1:], key=lambda b: b.eigenvalues[0])
    x = b.eigenvectors[:, 0]
    g = problem.discretization.node_signs(b.transition) * x[problem.discretization.dofs]
    z = bundle_zero_set(problem, b)
    panels = [
        dict(
            V=V,
            F=F,
            values=g,
            diverging=True,
            colorbar_label="f (face gauge)",
            contours=10,
            curves=z.polylines(),
            curve_colors="k",
            view=(view[0], view[1] + d),
            up=up,
            title=f"{label} chi={b.chi} lambda0={b.eigenvalues[0]:.4g} ({d:+.0f} deg)",
        )
        for d in (0.0, 60.0)
    ]
    path = out_dir / "eigenfunction_nontrivial.png"
    render_panels(panels, path, ncols=2, panel_px=(600, 600))
    return {
        "file": path.name,
        "mesh": label,
        "chi": b.chi,
        "eigenvalue": float(b.eigenvalues[0]),
        "zero_set_length": z.length,
        "zero_set_class": z.class_chi,
    }


def fig_cycles(out_dir: Path, names=("kitten.off", "eight.off"), max_panels: int = 6) -> dict:
    """The paper's Figs. 4–5: zero sets of first eigenfunctions of several bundles, one panel each
    (the ``max_panels`` shortest), drawn over the surface coloured by |f|."""
    out = {}
    for i, name in enumerate(names):
        label, V, F, view, up = _mesh(name, i + 1)
        problem = prepare(V, F)
        spectra = solve_bundles(problem, 1, "all" if problem.beta <= 6 else "trivial")
        entries = []
        for b in spectra.bundles[1:]:
            z = bundle_zero_set(problem, b)
            x = b.eigenvectors[:, 0]
            entries.append((z.length, b, z, np.abs(x[: len(V)])))
        entries.sort(key=lambda t: t[0])
        panels = [
            dict(
                V=V,
                F=F,
                values=a,
                cmap="Greys",
                colorbar_label="|f|",
                vmin=0,
                vmax=2 * a.max(),
                curves=z.polylines(),
                curve_colors="crimson",
                view=view,
                up=up,
                title=f"chi={b.chi} len={z.length:.3g} class={z.class_chi}",
            )
            for _, b, z, a in entries[:max_panels]
        ]
        stem = Path(label.replace("(", "_").replace(")", "").replace(",", "_")).stem
        path = out_dir / f"zero_sets_{stem}.png"
        render_panels(
            panels,
            path,
            ncols=3,
            panel_px=(450, 450),
            suptitle=f"{label}: zero sets of first eigenfunctions (shortest first)",
        )
        out[label] = {
            "file": path.name,
            "bundles": [
                {
                    "chi": b.chi,
                    "eigenvalue": float(b.eigenvalues[0]),
                    "length": z.length,
                    "class": z.class_chi,
                    "components": len(z.components),
                }
                for _, b, z, _ in entries
            ],
        }
    return out


def fig_generators(out_dir: Path, max_bundles: int | None = 255) -> dict:
    """The paper's Fig. 5: geometry-aware homology generators for genus 1–4, one panel per shape,
    each selected cycle in its own colour."""
    specs = [("kitten.off", 1), ("eight.off", 2), ("genus3.off", 3), ("fertility.obj", 4)]
    panels, out = [], {}
    for name, genus in specs:
        try:
            label, V, F, view, up = _mesh(name, genus)
        except Exception as exc:  # genus_surface may be unavailable: use what there is
            log.warning("skipping %s: %s", name, exc)
            continue
        t0 = time.perf_counter()
        problem = prepare(V, F)
        sel = geometry_aware_generators(problem, max_bundles=max_bundles)
        secs = time.perf_counter() - t0
        curves = [c for i in sel.selected for c in sel.zero_sets[i].polylines()]
        colors = []
        palette = [
            "crimson",
            "royalblue",
            "darkorange",
            "seagreen",
            "purple",
            "gold",
            "deeppink",
            "cyan",
        ]
        for j, i in enumerate(sel.selected):
            colors += [palette[j % len(palette)]] * len(sel.zero_sets[i].components)
        panels.append(
            dict(
                V=V,
                F=F,
                values=None,
                curves=curves,
                curve_colors=colors,
                view=view,
                up=up,
                curve_width=3.0,
                title=f"{label}: beta={problem.beta}, {len(sel.zero_sets)} bundles",
            )
        )
        out[label] = {
            "beta": problem.beta,
            "bundles_examined": len(sel.zero_sets),
            "seconds": secs,
            "selected": [
                {
                    "chi": sel.zero_sets[i].chi,
                    "length": sel.zero_sets[i].length,
                    "class": sel.zero_sets[i].class_chi,
                    "eigenvalue": sel.zero_sets[i].eigenvalue,
                }
                for i in sel.selected
            ],
            "all_lengths": {z.chi: z.length for z in sel.zero_sets},
            "all_classes_match": all(z.class_chi == z.chi for z in sel.zero_sets),
        }
    path = out_dir / "geometry_aware_generators.png"
    render_panels(
        panels,
        path,
        ncols=2,
        panel_px=(550, 550),
        suptitle="geometry-aware generators: shortest independent zero sets",
    )
    return {"file": path.name, "shapes": out}


def main(out_dir: str | Path = "figures", max_bundles: int | None = 255) -> dict:
    """Write all cycle figures and ``cycles_figures.json`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    doc = {
        "eigenfunction": fig_eigenfunction(out_dir),
        "zero_sets": fig_cycles(out_dir),
        "generators": fig_generators(out_dir, max_bundles=max_bundles),
    }
    (out_dir / "cycles_figures.json").write_text(json.dumps(doc, indent=1))
    return doc


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, stream=sys.stderr)
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
