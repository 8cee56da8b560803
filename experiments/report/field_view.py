"""Interactive 3-D view of the smoothest direction fields of a mesh, for the HTML report.

One surface (spot, the genus-0 cow, when it is present), and for each symmetry N (1 vector
field, 2 line field, 4 cross field) the globally smoothest N-direction field of
:func:`descriptors.bundles.direction_fields.smoothest_field` drawn as short segments on a
subsample of the vertices, with its singularities marked by index (red positive, blue
negative). A dropdown switches between the symmetries; the legend switches the layers.

The figure uses plotly, as :mod:`experiments.report.view3d` does; :func:`write_field_view` writes
``field_figure.json`` and ``field_view.json`` (singularities, index sums and χ, with provenance),
which :func:`experiments.report.build.build_report` embeds.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from descriptors.bundles.direction_fields import smoothest_field
from descriptors.bundles.problem import prepare
from descriptors.common.extras import require
from descriptors.mesh.measure import edge_lengths
from descriptors.surfaces.sphere import sphere
from experiments.data import MESHES
from experiments.report.camera import plotly_layout, up_rotation
from experiments.report.shown import shown_mesh, write_figure

__all__ = ["field_view", "write_field_view"]

SYMMETRIES = (1, 2, 4)


def _segments(V: np.ndarray, directions: np.ndarray, stride: int, length: float) -> dict:
    """x, y, z lists of segments along ``directions`` (n, N, 3) at every ``stride``-th vertex,
    ``None``-separated (plotly's gaps).

    For N = 1 a segment starts at the vertex and points along the vector; for N > 1 the N
    directions, a half length each, form a star centred on the vertex: its N-fold symmetry
    shows."""
    idx = np.arange(0, len(V), stride)
    d = directions[idx]  # (m, N, 3)
    reach = length if d.shape[1] == 1 else 0.5 * length
    a = np.broadcast_to(V[idx][:, None, :], d.shape)
    b = a + reach * d
    pts = np.stack([a, b, np.full_like(b, np.nan)], axis=2)
    pts = np.round(pts.reshape(-1, 3), 5)
    return {c: [None if np.isnan(x) else float(x) for x in pts[:, j]] for j, c in enumerate("xyz")}


def field_view(
    V: np.ndarray,
    F: np.ndarray,
    *,
    symmetries: tuple[int, ...] = SYMMETRIES,
    label: str = "mesh",
    view: tuple[float, float] = (20.0, -60.0),
    up: str = "z",
    max_segments: int = 1200,
):
    """The plotly figure of a mesh's smoothest N-direction fields and their singularities.

    Parameters
    ----------
    V, F : arrays
        A closed orientable triangle mesh.
    symmetries : tuple of int
        The N shown (the first is visible, the dropdown shows the others).
    label : str
        Name of the mesh in the summary.
    view : (float, float)
        Initial camera as matplotlib's ``(elev, azim)``.
    up : {"x", "y", "z"}
        The model axis drawn vertical (plotly's turntable turns about it).
    max_segments : int
        Vertices carrying a drawn direction (a subsample; the field is computed on all).

    Returns
    -------
    (plotly.graph_objects.Figure, dict)
        The figure and a summary: per N the eigenvalue, the singularities (index, position) and
        their index sum, and χ.
    """
    go = require("plotly.graph_objects", "experiments", "the interactive field view")

    problem = prepare(V, F)
    info = problem.info
    rot = up_rotation(up).T
    V = problem.V @ rot
    stride = max(1, int(np.ceil(len(V) / max_segments)))
    length = 1.2 * float(edge_lengths(V, F).mean()) * np.sqrt(stride)
    surface = go.Mesh3d(
        x=V[:, 0],
        y=V[:, 1],
        z=V[:, 2],
        i=F[:, 0],
        j=F[:, 1],
        k=F[:, 2],
        color="#d9d9d9",
        flatshading=True,
        lighting=dict(ambient=0.6, diffuse=0.6, specular=0.05, roughness=0.9),
        name="surface",
        hoverinfo="skip",
        showlegend=False,
    )
    traces, groups, fields = [surface], [], {}
    for n in symmetries:
        field = smoothest_field(problem, n)
        directions = field.vectors @ rot
        positions = field.positions @ rot
        first = n == symmetries[0]
        seg = go.Scatter3d(
            **_segments(V, directions, stride, length),
            mode="lines",
            line=dict(color="#333333", width=2),
            name=f"N = {n} field",
            visible=first,
            hoverinfo="skip",
        )
        group = [len(traces)]
        traces.append(seg)
        for sign, colour, word in ((1, "#d62728", "positive"), (-1, "#1f77b4", "negative")):
            pick = np.sign(field.indices) == sign
            P = positions[pick]
            traces.append(
                go.Scatter3d(
                    x=P[:, 0],
                    y=P[:, 1],
                    z=P[:, 2],
                    mode="markers",
                    marker=dict(size=6, color=colour, line=dict(color="white", width=1)),
                    text=[f"index {i:+g}" for i in field.indices[pick]],
                    hoverinfo="text",
                    name=f"N = {n}: {int(pick.sum())} {word} singularities",
                    visible=first,
                )
            )
            group.append(len(traces) - 1)
        groups.append(group)
        fields[str(n)] = {
            "eigenvalue": field.eigenvalue,
            "eigenvalue_times_area": field.eigenvalue * info.area,
            "singularities": int(len(field.indices)),
            "index_sum": field.index_sum,
            "indices": sorted({float(i) for i in field.indices}),
        }
    buttons = []
    for n, group in zip(symmetries, groups, strict=True):
        visible = [True] + [False] * (len(traces) - 1)
        for t in group:
            visible[t] = True
        buttons.append(dict(label=f"N = {n}", method="restyle", args=[{"visible": visible}]))
    fig = go.Figure(traces)
    fig.update_layout(**plotly_layout(view, 620, buttons, "fieldview"))
    summary = {
        "mesh": label,
        "vertices": int(info.vertices),
        "faces": int(info.faces),
        "euler_characteristic": int(info.euler_characteristic),
        "drawn_every": int(stride),
        "fields": fields,
    }
    return fig, summary


def write_field_view(
    out: str | os.PathLike,
    mesh: str | os.PathLike | None = None,
    symmetries: tuple[int, ...] = SYMMETRIES,
) -> dict:
    """Compute :func:`field_view` and write ``out/field_figure.json`` and ``out/field_view.json``.

    Parameters
    ----------
    out : path-like
        Folder to write.
    mesh : path-like, optional
        Closed orientable mesh (default: ``spot.obj`` of :data:`experiments.data.MESHES`, else
        an icosphere).
    symmetries : tuple of int
        The N of the fields shown.

    Returns
    -------
    dict
        The summary written to ``field_view.json``.
    """
    pio = require("plotly.io", "experiments", "the interactive field view")

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    V, F, label, view, up = shown_mesh(
        mesh, MESHES / "spot.obj", ((15.0, 35.0), "y"), lambda: sphere(4),
        "icosphere (4 subdivisions)",
    )  # fmt: skip
    fig, summary = field_view(V, F, symmetries=tuple(symmetries), label=label, view=view, up=up)
    params = {"mesh": label, "symmetries": list(symmetries)}
    figure = pio.to_json(fig, validate=True)
    return write_figure(out, "field_figure.json", figure, summary, "field_view.json", params)
