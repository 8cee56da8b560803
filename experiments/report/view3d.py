"""Interactive 3-D view of one bundle on a mesh, for the HTML report (plotly, offline).

The view shows, on one mesh (the kitten when it is present):

- the first eigenfunctions of a chosen nontrivial bundle, one face colour per triangle taken in
  that face's gauge (mean of its corner values), with a diverging colour scale centred on 0; a
  section flips sign across the transition set S, so the colour jumps from red to blue there
  (with no white band), while at the zero set it passes through white;
- the transition set S of that bundle (dashed) and the zero sets of the first eigenfunctions of
  every nontrivial bundle, as 3-D lines;
- the heat kernel signature of the trivial bundle (log) and, per nontrivial bundle, the ratio
  HKS_ξ / HKS_trivial at the same time.

A dropdown chooses the surface colouring; the legend switches the lines on and off.

Library: plotly. Its wheel carries the whole plotly.js bundle (``plotly.offline.get_plotlyjs``),
so the report can ship the script next to ``report.html`` and work with no network; its
``Mesh3d`` trace takes per-face intensities with a colour bar, WebGL rotation and zoom come
built in, and it is a widely used, actively released MIT-licensed project (already installed as
a dependency of LaPy, the peer library the tests compare with).

:func:`write_view` writes ``figure.json`` (the plotly figure) and ``view3d.json`` (the numbers
shown, with provenance); :func:`experiments.report.build.build_report` embeds the figure.
"""

from __future__ import annotations

import base64
import os
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.common.extras import require
from descriptors.signatures.geometry_aware import nontrivial_chis
from descriptors.signatures.heat import auto_times, spectra_hks
from descriptors.signatures.zero_sets import bundle_zero_set
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments.data import MESHES
from experiments.report.camera import plotly_layout, up_rotation
from experiments.report.shown import shown_mesh, write_figure

__all__ = ["bundle_view", "write_view"]

# camera of the kitten, as in experiments.figures_cycles: from behind, the tail is the handle
KITTEN_VIEW = ((10.0, 150.0), "y")


def _vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    vn = np.zeros_like(V)
    for c in range(3):
        np.add.at(vn, F[:, c], fn)
    return vn / np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-300)


def _lines(polylines, V: np.ndarray, vn: np.ndarray, lift: float) -> dict:
    """x, y, z lists of polylines joined by ``None`` gaps, lifted along the nearest vertex
    normal so that WebGL's depth test does not hide the parts lying exactly on the surface."""
    tree = cKDTree(V)
    xs, ys, zs = [], [], []
    for p in polylines:
        p = np.asarray(p, dtype=np.float64)
        if len(p) < 2:
            continue
        _, idx = tree.query(p)
        q = np.round(p + lift * vn[idx], 5)
        for a, lst in zip(q.T, (xs, ys, zs), strict=True):
            lst.extend(a.tolist())
            lst.append(None)
    return {"x": xs, "y": ys, "z": zs}


def _typed(a: np.ndarray) -> dict:
    """plotly.js's typed-array form (base64 float32) of an array, for restyle arguments."""
    return {"dtype": "f4", "bdata": base64.b64encode(np.asarray(a, np.float32).tobytes()).decode()}


def bundle_view(
    V: np.ndarray,
    F: np.ndarray,
    *,
    chi: str | None = None,
    k: int = 40,
    n_eigenfunctions: int = 3,
    max_bundles: int = 7,
    label: str = "mesh",
    view: tuple[float, float] = (20.0, -60.0),
    up: str = "z",
):
    """The plotly figure of one bundle's eigenfunctions, zero-set cycles and HKS on a mesh.

    Parameters
    ----------
    V : (n, 3) float array
    F : (m, 3) int array
    chi : str, optional
        Bundle whose eigenfunctions are shown (default: the nontrivial bundle with the smallest
        first eigenvalue).
    k : int
        Eigenpairs per bundle (for the HKS sums).
    n_eigenfunctions : int
        Eigenfunctions of the chosen bundle in the dropdown.
    max_bundles : int
        At most this many nontrivial bundles get a zero-set line and an HKS ratio.
    label : str
        Name of the mesh in titles.
    view, up
        Initial camera, as in :func:`experiments.report.render.render_scalar`.

    Returns
    -------
    (plotly.graph_objects.Figure, dict)
        The figure, and the numbers it shows (JSON-compatible).
    """
    go = require("plotly.graph_objects", "experiments", "the interactive 3-D view")
    import plotly.colors

    problem = prepare(V, F)
    if problem.beta == 0:
        raise ValueError(f"{label} has no nontrivial bundle (beta = 0)")
    chis = nontrivial_chis(problem.beta, max_bundles)
    if chi is not None and chi not in chis:
        chis = [chi, *chis[: max_bundles - 1]]
    spectra = solve_bundles(problem, k, ["0" * problem.beta, *chis])
    nontrivial = [b for b in spectra.bundles if not b.trivial]
    chosen = (
        min(nontrivial, key=lambda b: b.eigenvalues[0])
        if chi is None
        else next(b for b in nontrivial if b.chi == chi)
    )

    # the scene is rotated so that ``up`` is z: plotly's turntable rotation turns about z
    rot = up_rotation(up).T
    Vp, Fp = problem.V @ rot, problem.F
    disc = problem.discretization
    diag = float(np.linalg.norm(Vp.max(axis=0) - Vp.min(axis=0)))
    vn = _vertex_normals(Vp, Fp)
    lift = 2e-3 * diag
    xyz = dict(
        x=Vp[:, 0].astype(np.float32),
        y=Vp[:, 1].astype(np.float32),
        z=Vp[:, 2].astype(np.float32),
        i=Fp[:, 0].astype(np.int32),
        j=Fp[:, 1].astype(np.int32),
        k=Fp[:, 2].astype(np.int32),
    )
    # One Mesh3d carries the geometry; each colouring is a restyle of its intensity, so the
    # vertex and face arrays are stored once.
    colourings = []
    # explicit colour lists: a restyle passes names to plotly.js unchecked, and plotly.js
    # knows fewer names than plotly (no "Inferno")
    diverging = plotly.colors.get_colorscale("RdBu_r")
    sequential = plotly.colors.get_colorscale("Inferno")
    signs = disc.node_signs(chosen.transition)[:, :3]
    area = problem.info.area
    for j in range(min(n_eigenfunctions, chosen.eigenvectors.shape[1])):
        cell = (signs * chosen.eigenvectors[disc.dofs[:, :3], j]).mean(axis=1)
        amax = float(np.abs(cell).max()) or 1.0
        colourings.append(
            dict(
                name=f"f{j} of χ={chosen.chi} (λ·A={chosen.eigenvalues[j] * area:.2f})",
                intensity=cell,
                intensitymode="cell",
                colorscale=diverging,
                cmin=-amax,
                cmax=amax,
                bar=f"f{j} (face gauge)",
            )
        )
    full = auto_times(spectra.bundles[0].eigenvalues, 2)
    lo, hi = np.log(full)
    t = float(np.exp(lo + 0.6 * (hi - lo)))
    sigs = {s.chi: s for s in spectra_hks(spectra, np.array([t]))}
    h0 = sigs["0" * problem.beta].values[:, 0]
    logh = np.log(h0)
    colourings.append(
        dict(
            name=f"log HKS trivial, t={t:.3g}",
            intensity=logh,
            intensitymode="vertex",
            colorscale=sequential,
            cmin=float(logh.min()),
            cmax=float(logh.max()),
            bar="log HKS",
        )
    )
    ratios = {}
    for b in nontrivial:
        r = sigs[b.chi].values[:, 0] / h0
        ratios[b.chi] = {"min": float(r.min()), "max": float(r.max())}
        colourings.append(
            dict(
                name=f"HKS χ={b.chi} / trivial, t={t:.3g}",
                intensity=r,
                intensitymode="vertex",
                colorscale=sequential,
                cmin=0.0,
                cmax=1.0,
                bar=f"HKS χ={b.chi}<br>/ trivial",
            )
        )
    first = colourings[0]
    # how visible the flip is: sign changes of the face colour across S and across other edges
    topo = disc.topo
    inner = topo.edge_face_count == 2
    ef = topo.edge_faces
    flips = np.sign(first["intensity"][ef[:, 0]]) != np.sign(first["intensity"][ef[:, 1]])
    on_s = inner & chosen.transition.astype(bool)
    off_s = inner & ~chosen.transition.astype(bool)
    flip_stats = {
        "across_S": float(flips[on_s].mean()) if on_s.any() else None,
        "elsewhere": float(flips[off_s].mean()) if off_s.any() else None,
    }
    surface = go.Mesh3d(
        **xyz,
        intensity=first["intensity"].astype(np.float32),
        intensitymode=first["intensitymode"],
        colorscale=first["colorscale"],
        cmin=first["cmin"],
        cmax=first["cmax"],
        colorbar=dict(title=dict(text=first["bar"]), len=0.75, thickness=18),
        flatshading=True,
        # zero epsilons: plotly's defaults drop the normals of small faces (the kitten's
        # slivers), which then render in a different shade
        lighting=dict(
            ambient=0.55,
            diffuse=0.6,
            specular=0.1,
            roughness=0.8,
            facenormalsepsilon=0,
            vertexnormalsepsilon=0,
        ),
        name="surface",
        hoverinfo="skip",
    )
    buttons = [
        dict(
            label=c["name"],
            method="restyle",
            args=[
                {
                    "intensity": [_typed(c["intensity"])],
                    "intensitymode": [c["intensitymode"]],
                    "colorscale": [c["colorscale"]],
                    "cmin": [c["cmin"]],
                    "cmax": [c["cmax"]],
                    "colorbar.title.text": [c["bar"]],
                },
                [0],
            ],
        )
        for c in colourings
    ]
    names = [c["name"] for c in colourings]
    zero_sets = {}
    lines = []
    palette = ["black", "#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02"]
    for n, b in enumerate(nontrivial):
        z = bundle_zero_set(problem, b)
        zero_sets[b.chi] = {
            "length": z.length,
            "class": z.class_chi,
            "components": len(z.components),
        }
        lines.append(
            go.Scatter3d(
                **_lines([p @ rot for p in z.polylines()], Vp, vn, lift),
                mode="lines",
                line=dict(color=palette[n % len(palette)], width=6),
                name=f"zero set of f0, χ={b.chi} (length {z.length:.3g})",
                visible=True if b.chi == chosen.chi else "legendonly",
                hoverinfo="name",
            )
        )
    S = np.flatnonzero(chosen.transition)
    E = disc.topo.edges[S]
    lines.append(
        go.Scatter3d(
            **_lines([Vp[e] for e in E], Vp, vn, lift),
            mode="lines",
            line=dict(color="#2ca02c", width=4, dash="dash"),
            name=f"transition set S of χ={chosen.chi} ({len(S)} edges)",
            hoverinfo="name",
        )
    )
    fig = go.Figure([surface, *lines])
    fig.update_layout(**plotly_layout(view, 680, buttons, "view3d"))
    summary = {
        "mesh": label,
        "vertices": int(len(Vp)),
        "faces": int(len(Fp)),
        "beta": int(problem.beta),
        "chi": chosen.chi,
        "eigenvalues_times_area": [
            float(x * problem.info.area) for x in chosen.eigenvalues[:n_eigenfunctions]
        ],
        "transition_edges": int(len(S)),
        "face_sign_changes": flip_stats,
        "hks_time": t,
        "k": int(k),
        "hks_ratio": ratios,
        "zero_sets": zero_sets,
        "surfaces": names,
    }
    return fig, summary


def write_view(
    out: str | os.PathLike,
    mesh: str | os.PathLike | None = None,
    chi: str | None = None,
    k: int = 40,
) -> dict:
    """Compute :func:`bundle_view` and write ``out/figure.json`` and ``out/view3d.json``.

    Parameters
    ----------
    out : path-like
        Folder to write.
    mesh : path-like, optional
        Mesh file (default: ``kitten.off`` of :data:`experiments.data.MESHES`, else a torus of
        revolution).
    chi : str, optional
        Bundle to show (see :func:`bundle_view`).
    k : int
        Eigenpairs per bundle.

    Returns
    -------
    dict
        The summary written to ``view3d.json``.
    """
    pio = require("plotly.io", "experiments", "the interactive 3-D view")

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    V, F, label, view, up = shown_mesh(
        mesh, MESHES / "kitten.off", KITTEN_VIEW, lambda: torus_of_revolution(1.0, 0.4, 80, 32),
        "torus of revolution R=1 r=0.4", ((45.0, -60.0), "z"),
    )  # fmt: skip
    fig, summary = bundle_view(V, F, chi=chi, k=k, label=label, view=view, up=up)
    figure = pio.to_json(fig, validate=True)
    params = {"mesh": label, "chi": chi, "k": k}
    return write_figure(out, "figure.json", figure, summary, "view3d.json", params)
