"""Spectra of every bundle on the real meshes of ``data/meshes``, and welding checked on them.

:func:`run` computes, for each mesh of a list, the first eigenvalues of all its 2^β bundles
(only the trivial one past ``max_beta``) and writes ``real_meshes.json`` and a PNG of the first
eigenvalue·area of every bundle; it also breaks the kitten apart the two ways exporters do (a
triangle soup, and vertices duplicated along a plane like UV seams), welds it back and compares
the spectra with the original's. :func:`experiments.report.sections.real_meshes_section` turns
the JSON into the demo report's section.
"""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

import numpy as np

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.bundles.solve import bundle_spectra, solve_bundles
from descriptors.mesh.errors import MeshError
from descriptors.mesh.weld import weld_vertices
from descriptors.signatures.spectra_comparison import max_relative_difference
from descriptors.surfaces.perturbations import seam_split, soup
from experiments.data import MESHES
from experiments.outputs import write_json

log = logging.getLogger(__name__)

# every β from 0 to 8 and 48, with and without boundary; small enough for the demo
DEMO_MESHES = (
    "spot.obj",
    "train-station.off",
    "torus.obj",
    "kitten.off",
    "rocker-arm2500.obj",
    "chipped-torus.obj",
    "eight.off",
    "eight-hole.off",
    "genus3.off",
    "fertility.obj",
    "wallplate.obj",
)
TINY_MESHES = ("kitten.off", "chipped-torus.obj")


def mesh_row(path: Path, k: int, max_beta: int) -> dict:
    """Spectra summary of one mesh: topology, first eigenvalue·area per bundle, timing."""
    t0 = time.perf_counter()
    V, F = load_mesh(path)
    problem = prepare(V, F)
    info = problem.info
    every = info.beta <= max_beta
    spectra = solve_bundles(
        problem,
        k,
        "all" if every else "trivial",
        max_beta=max(max_beta, info.beta if every else 0),
        keep_eigenvectors=False,
    )
    area = float(info.area)
    first = {
        b.chi: float(b.eigenvalues[1 if b.trivial else 0]) * area for b in spectra.bundles
    }  # λ_1·A for the trivial bundle (λ_0 = 0), λ_0·A for the others
    nontrivial = [v for c, v in first.items() if c != "0" * info.beta]
    return {
        "mesh": path.name,
        "vertices": int(info.vertices),
        "faces": int(info.faces),
        "genus": info.genus,
        "boundary_loops": int(info.boundary_loops),
        "beta": int(info.beta),
        "bundles": len(spectra.bundles),
        "all_bundles": bool(every),
        "trivial_first": first["0" * info.beta],
        "nontrivial_first_min": min(nontrivial) if nontrivial else None,
        "nontrivial_first_max": max(nontrivial) if nontrivial else None,
        "first_eigenvalue_times_area": first,
        "max_residual": float(max(b.residuals.max() for b in spectra.bundles)),
        "seconds": time.perf_counter() - t0,
    }


def weld_check(path: Path, k: int) -> list[dict]:
    """The mesh broken into a soup and along a seam, welded back, compared with the original."""
    V, F = load_mesh(path)
    reference = bundle_spectra(V, F, k=k)
    rows = []
    for kind, (W, G) in (("triangle soup", soup(V, F)), ("seam split", seam_split(V, F))):
        try:
            prepare(W, G)
            refusal = None
        except MeshError as exc:
            refusal = str(exc)
        w = weld_vertices(W, G)
        problem = prepare(w.V, w.F)
        rows.append(
            {
                "mesh": path.name,
                "kind": kind,
                "vertices_before": int(len(W)),
                "merged": w.merged,
                "collapsed": w.collapsed,
                "vertices_after": int(len(w.V)),
                "refusal_without_weld": refusal,
                "beta": int(problem.info.beta),
                "beta_original": int(reference.problem.info.beta),
                "max_relative_difference": max_relative_difference(
                    solve_bundles(problem, k, keep_eigenvectors=False), reference
                ),
            }
        )
    return rows


def plot(rows: list[dict], path: Path) -> None:
    """First eigenvalue·area of every bundle, one column per mesh (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4))
    for i, r in enumerate(rows):
        zero = "0" * r["beta"]
        triv = r["first_eigenvalue_times_area"][zero]
        others = [v for c, v in r["first_eigenvalue_times_area"].items() if c != zero]
        ax.scatter(np.full(len(others), i), others, s=10, c="tab:blue", alpha=0.6)
        ax.scatter([i], [triv], s=40, marker="_", c="tab:red")
    ax.scatter([], [], s=10, c="tab:blue", label="nontrivial bundles: λ₀·A")
    ax.scatter([], [], s=40, marker="_", c="tab:red", label="trivial bundle: λ₁·A")
    ax.set_xticks(range(len(rows)))
    ax.set_xticklabels([f"{r['mesh']}\nβ={r['beta']}" for r in rows], fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("first nonzero eigenvalue × area")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def run(
    out: str | os.PathLike,
    names: tuple[str, ...] = DEMO_MESHES,
    k: int = 10,
    max_beta: int = 6,
    weld_mesh: str = "kitten.off",
    progress=None,
) -> dict:
    """Spectra of the real meshes ``names`` and the weld check; writes JSON and PNG to ``out``.

    Parameters
    ----------
    out : path-like
        Output folder (``real_meshes.json``, ``real_meshes.png``).
    names : tuple of str
        File names in :data:`experiments.data.MESHES`.
    k : int
        Eigenvalues per bundle.
    max_beta : int
        All 2^β bundles up to this β; only the trivial bundle above it.
    weld_mesh : str
        Mesh broken apart and welded back.
    progress : callable, optional
        Called with one line per mesh.

    Returns
    -------
    dict
        The JSON document.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = []
    for name in names:
        rows.append(mesh_row(MESHES / name, k, max_beta))
        if progress:
            r = rows[-1]
            progress(
                f"real meshes: {name} beta {r['beta']}, {r['bundles']} bundle(s), "
                f"{r['seconds']:.1f} s"
            )
    welds = weld_check(MESHES / weld_mesh, k)
    plot(rows, out / "real_meshes.png")
    doc = {
        "meshes": rows,
        "weld": welds,
        "seconds": time.perf_counter() - t0,
        "files": {"png": "real_meshes.png"},
    }
    write_json(
        out / "real_meshes.json",
        doc,
        {"k": k, "max_beta": max_beta, "folder": str(MESHES), "weld_mesh": weld_mesh},
    )
    return doc
