"""What an interactive report view shows and how it is stored: its mesh with the side it is
seen from, and its plotly figure beside the summary."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from descriptors.bundles.problem import load_mesh
from experiments.outputs import write_json

# the side a mesh without a view of its own is seen from
DEFAULT_VIEW = ((20.0, -60.0), "z")


def shown_mesh(
    mesh: str | os.PathLike | None,
    default: Path,
    default_view: tuple,
    fallback: Callable[[], tuple[np.ndarray, np.ndarray]],
    fallback_label: str,
    fallback_view: tuple = DEFAULT_VIEW,
) -> tuple[np.ndarray, np.ndarray, str, tuple[float, float], str]:
    """``V, F, label, view, up`` of a view's mesh.

    ``mesh`` (default: the file ``default``, seen from ``default_view``), or, when that file is
    missing, the generated ``fallback()`` seen from ``fallback_view``; a file other than the
    default is seen from :data:`DEFAULT_VIEW`.
    """
    path = Path(mesh) if mesh is not None else default
    if path.is_file():
        V, F = load_mesh(path)
        (view, up) = default_view if path.name == default.name else DEFAULT_VIEW
        return V, F, path.name, view, up
    V, F = fallback()
    return V, F, fallback_label, *fallback_view


def write_figure(
    out: Path, name: str, figure_json: str, summary: dict, summary_name: str, params: dict
) -> dict:
    """Write a figure's plotly JSON as ``out/name`` and ``summary``, which then names the
    figure file, as ``out/summary_name``; returns ``summary``."""
    (out / name).write_text(figure_json, encoding="utf-8")
    summary["files"] = {"figure": name}
    write_json(out / summary_name, summary, params)
    return summary
