"""Reproductions of the paper's figures and the validation table.

- Fig. 7 (:func:`fig7_spectra`): all 16 bundle spectra of a genus-2 shape.
- Fig. 9 (:func:`fig9_boundary`): Dirichlet vs Neumann on a surface with boundary
  (``eight-hole.off`` from ``data/meshes`` when present, else a genus-2 surface with a hole cut).
- Validation table (:func:`validation_table`): eigenvalue errors against the analytic spectra of
  the flat torus, cylinder, Klein bottle and Möbius strip, and against the 1-D Sturm–Liouville
  reference of the torus of revolution, for P1/P2/P3 at a few resolutions (CSV + Markdown).
- Figs. 8 and 5 come from :mod:`experiments.figures_hks` and :mod:`experiments.figures_cycles`,
  called by :func:`main`.

Bundle labels of the reference spectra are holonomy bits along known loops (``seam_loops``,
``torus_loops``); a computed bundle is matched to its analytic label by its holonomies along the
same loops, so the comparison does not depend on which generators tree–cotree chose.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import igl
import numpy as np
import pandas as pd

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.surfaces.flat_nonorientable import (
    flat_klein_bottle,
    flat_klein_bottle_eigenvalues,
    flat_moebius_eigenvalues,
    flat_moebius_strip,
)
from descriptors.surfaces.flat_orientable import (
    flat_cylinder,
    flat_cylinder_eigenvalues,
    flat_torus,
    flat_torus_eigenvalues,
)
from descriptors.surfaces.genus_surface import genus_surface
from descriptors.surfaces.seams import seam_loops
from descriptors.surfaces.sturm_liouville import torus_of_revolution_eigenvalues
from descriptors.surfaces.torus_of_revolution import torus_loops, torus_of_revolution
from experiments import figures_cycles, figures_hks
from experiments.data import MESHES
from experiments.labelled_spectra import holonomies
from experiments.outputs import markdown_table, write_json
from experiments.report.render import render_panels, render_scalar

# Stated bounds of the validation table: max relative error over the first K_VALID eigenvalues
# of every bundle at the finest resolution (flat shapes, exact geometry) and for the torus of
# revolution (polyhedral geometry: O(h^2) for every order).
K_VALID = 20
BOUNDS = {1: 0.1, 2: 1e-3, 3: 1e-5}
TORUS_BOUND = 1e-2


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _rel_err(lam: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Relative error, absolute where the reference is 0 (λ_0 of the trivial bundle)."""
    return np.abs(lam - ref) / np.where(np.abs(ref) > 1e-8, np.abs(ref), 1.0)


# (label, seam_loops kind, mesh, exact spectrum, has boundary): the surfaces with boundary are
# checked with both boundary conditions
_FLAT_SHAPES = (
    (
        "flat torus",
        "torus",
        flat_torus,
        lambda a, b, chi, k, bc: flat_torus_eigenvalues(a, b, chi, k),
        False,
    ),
    (
        "flat cylinder",
        "cylinder",
        flat_cylinder,
        lambda a, b, chi, k, bc: flat_cylinder_eigenvalues(a, b, chi[0], k, bc),
        True,
    ),
    (
        "flat Klein bottle",
        "klein",
        flat_klein_bottle,
        lambda a, b, chi, k, bc: flat_klein_bottle_eigenvalues(a, b, chi, k),
        False,
    ),
    (
        "flat Möbius strip",
        "moebius",
        flat_moebius_strip,
        lambda a, b, chi, k, bc: flat_moebius_eigenvalues(a, b, chi[0], k, bc),
        True,
    ),
)


def _flat_cases(res: int):
    a, b = 1.0, 1.3
    n1, n2 = res, int(round(res * 1.3)) // 2 * 2
    for label, kind, mesh, exact, bounded in _FLAT_SHAPES:
        for bc in ("neumann", "dirichlet") if bounded else ("neumann",):
            yield (
                f"{label} ({bc})" if bounded else label,
                bc,
                mesh(a, b, n1, n2),
                seam_loops(kind, n1, n2),
                lambda chi, k, exact=exact, bc=bc: exact(a, b, chi, k, bc),
            )


def validation_table(out: str | os.PathLike, quick: bool = False, k: int = K_VALID) -> pd.DataFrame:
    """Errors of the computed bundle spectra against the analytic and 1-D references.

    Parameters
    ----------
    out : path-like
        Folder for ``validation.csv``, ``validation.md``, ``validation.json`` and
        ``validation.png`` (error vs mesh size).
    quick : bool
        Two coarse resolutions only.
    k : int
        Eigenvalues per bundle compared.

    Returns
    -------
    pandas.DataFrame
        One row per (shape, order, resolution): ``h`` (mean edge length), ``dofs``,
        ``max_rel_error`` and ``mean_rel_error`` over all bundles and the first ``k``
        eigenvalues, ``bundles`` matched, and the observed ``rate`` against the previous
        resolution (log error / log h).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    flat_res = (6, 12) if quick else (8, 16, 32)
    torus_res = ((24, 10), (48, 20)) if quick else ((24, 10), (48, 20), (96, 40))
    rows = []

    def compare(shape, order, h, problem, refs, loops, nres):
        spectra = solve_bundles(problem, k)
        errs, matched = [], 0
        for bnd in spectra.bundles:
            sig = holonomies(problem, bnd.transition, loops)
            chi = tuple(int(s < 0) for s in sig)
            ref = refs(chi, k)
            errs.append(_rel_err(np.asarray(bnd.eigenvalues), ref))
            matched += 1
        e = np.concatenate(errs)
        rows.append(
            {
                "shape": shape,
                "order": order,
                "resolution": nres,
                "h": h,
                "dofs": int(problem.discretization.n_dofs),
                "bundles": matched,
                "max_rel_error": float(e.max()),
                "mean_rel_error": float(e.mean()),
            }
        )

    for order in (1, 2, 3):
        for res in flat_res:
            for shape, bc, (V, F, L), loops, refs in _flat_cases(res):
                problem = prepare(V, F, order=order, lengths=L, bc=bc)
                compare(shape, order, float(L.mean()), problem, refs, loops, f"{res}")
        for nu, nv in torus_res:
            R, r = 1.0, 0.4
            V, F = torus_of_revolution(R, r, nu, nv)
            par, mer = torus_loops(nu, nv)
            problem = prepare(V, F, order=order)

            def refs(chi, kk, R=R, r=r):
                return torus_of_revolution_eigenvalues(R, r, chi, kk)

            compare(
                "torus of revolution R=1 r=0.4 (1-D reference)",
                order,
                float(problem.L.mean()),
                problem,
                refs,
                [par, mer],
                f"{nu}x{nv}",
            )
        print(f"validation: order {order} done", file=sys.stderr, flush=True)
    df = pd.DataFrame(rows)
    df["rate"] = np.nan
    for (_, _), g in df.groupby(["shape", "order"], sort=False):
        idx = g.index.to_numpy()
        for a, b in zip(idx[:-1], idx[1:], strict=False):
            ea, eb = df.loc[a, "max_rel_error"], df.loc[b, "max_rel_error"]
            if ea > 0 and eb > 0:
                df.loc[b, "rate"] = np.log(ea / eb) / np.log(df.loc[a, "h"] / df.loc[b, "h"])
    finest = df.groupby(["shape", "order"], sort=False).tail(1)
    checks = []
    for row in finest.itertuples():
        bound = TORUS_BOUND if "revolution" in row.shape else BOUNDS[row.order]
        checks.append(
            {
                "shape": row.shape,
                "order": row.order,
                "max_rel_error": row.max_rel_error,
                "bound": bound,
                "ok": bool(row.max_rel_error < bound),
            }
        )
    df.to_csv(out / "validation.csv", index=False)
    (out / "validation.md").write_text(
        f"Max/mean relative error of the first {k} eigenvalues of every bundle (λ_0 = 0: "
        "absolute error).\n\n" + markdown_table(df),
        encoding="utf-8",
    )
    write_json(
        out / "validation.json",
        {
            "rows": df.to_dict("records"),
            "checks": checks,
            "files": {"csv": "validation.csv", "md": "validation.md", "png": "validation.png"},
        },
        {
            "k": k,
            "quick": quick,
            "flat_resolutions": list(flat_res),
            "torus_resolutions": [list(t) for t in torus_res],
            "bounds": BOUNDS,
            "torus_bound": TORUS_BOUND,
            "flat_sides": [1.0, 1.3],
        },
    )
    _plot_validation(df, out / "validation.png")
    return df


def _plot_validation(df: pd.DataFrame, path: Path) -> None:
    plt = _plt()
    shapes = list(dict.fromkeys(df["shape"]))
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), dpi=100, sharey=True)
    for ax, order in zip(axes, (1, 2, 3), strict=False):
        for j, s in enumerate(shapes):
            g = df[(df["shape"] == s) & (df["order"] == order)]
            ax.loglog(g["h"], g["max_rel_error"], marker="o", label=s, color=f"C{j}")
        h = np.array([df["h"].min(), df["h"].max()])
        ax.loglog(h, 1e-1 * (h / h.max()) ** (2 * order), "k--", lw=0.8, label=f"slope {2 * order}")
        ax.set_title(f"P{order}")
        ax.set_xlabel("mean edge length h")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel(f"max relative error, first {K_VALID} eigenvalues, all bundles")
    axes[-1].legend(fontsize=7)
    fig.suptitle(
        "Validation against analytic spectra (flat shapes) and the 1-D Sturm–Liouville "
        "reference (torus of revolution)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def fig7_spectra(out: str | os.PathLike, quick: bool = False, k: int = 30) -> dict:
    """All 16 bundle spectra of a genus-2 surface (Fig. 7).

    Writes ``fig7_spectra.png`` (λ_i vs i per bundle, and the spectra as bar codes),
    ``fig7_shape.png`` (the shape with its generator loops) and ``fig7_spectra.csv/json``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    resolution = 16 if quick else 30
    V, F = genus_surface(2, resolution)
    problem = prepare(V, F, order=1 if quick else 2)
    t0 = time.perf_counter()
    spectra = solve_bundles(problem, k)
    seconds = time.perf_counter() - t0
    area = problem.info.area
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 5), dpi=100)
    cmap = plt.get_cmap("tab20")
    rows = []
    for j, b in enumerate(spectra.bundles):
        lam = np.asarray(b.eigenvalues) * area
        ax1.plot(
            np.arange(len(lam)),
            lam,
            marker=".",
            ms=4,
            lw=1 if not b.trivial else 2.5,
            color="black" if b.trivial else cmap(j % 20),
            label=f"χ={b.chi}",
        )
        ax2.eventplot(
            [lam], lineoffsets=j, linelengths=0.8, colors=["black" if b.trivial else cmap(j % 20)]
        )
        rows += [
            {"chi": b.chi, "i": i, "eigenvalue": float(x), "eigenvalue_times_area": float(y)}
            for i, (x, y) in enumerate(zip(b.eigenvalues, lam, strict=False))
        ]
    weyl = 4 * np.pi * np.arange(k)
    ax1.plot(np.arange(k), weyl, "k:", lw=1, label="Weyl 4πi")
    ax1.set_xlabel("index i")
    ax1.set_ylabel("λ_i · area")
    ax1.legend(fontsize=6, ncol=2)
    ax1.grid(alpha=0.3)
    ax2.set_yticks(range(len(spectra.bundles)), [f"χ={b.chi}" for b in spectra.bundles], fontsize=7)
    ax2.set_xlabel("λ · area")
    ax2.set_title("spectra as bar codes")
    ax1.set_title(
        f"genus-2 surface ({len(problem.V)} vertices, P{problem.order}): "
        f"first {k} eigenvalues of all {len(spectra.bundles)} bundles",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(out / "fig7_spectra.png")
    plt.close(fig)
    curves = [problem.V[np.r_[g.vertices, g.vertices[:1]]] for g in problem.generators.generators]
    render_scalar(
        problem.V,
        problem.F,
        None,
        out / "fig7_shape.png",
        curves=curves,
        view=(35, -70),
        title="genus-2 surface and its 4 tree–cotree generator loops",
        size_px=(700, 500),
    )
    pd.DataFrame(rows).to_csv(out / "fig7_spectra.csv", index=False)
    first = {b.chi: float(b.eigenvalues[0] * area) for b in spectra.bundles}
    doc = {
        "vertices": len(problem.V),
        "order": problem.order,
        "k": k,
        "seconds": seconds,
        "first_eigenvalue_times_area": first,
        "distinct_spectra": int(len({tuple(np.round(b.eigenvalues, 6)) for b in spectra.bundles})),
        "files": {"png": "fig7_spectra.png", "shape": "fig7_shape.png", "csv": "fig7_spectra.csv"},
    }
    write_json(
        out / "fig7_spectra.json",
        doc,
        {"shape": f"genus_surface(2, {resolution})", "order": problem.order, "k": k},
    )
    return doc


def _surface_with_boundary(shared: bool):
    path = MESHES / "eight-hole.off"
    if shared and path.is_file():
        V, F = load_mesh(path)
        V, F = igl.upsample(V, F)  # smoother pictures; the geometry (flat faces) is unchanged
        return V, F, "eight-hole.off (once midpoint-upsampled)"

    V, F = genus_surface(2, 24)
    keep = np.linalg.norm(V[F].mean(axis=1) - np.array([1.9, 0.0, 0.0]), axis=1) > 0.3
    V, F, _, _ = igl.remove_unreferenced(V, F[keep])
    return V, F, "genus_surface(2, 24) with a disk cut at (1.9, 0, 0)"


def fig9_boundary(
    out: str | os.PathLike, quick: bool = False, shared: bool = True, k: int = 20
) -> dict:
    """Dirichlet vs Neumann spectra on a surface with boundary (Fig. 9).

    Writes ``fig9_boundary.png`` (first eigenvalues of every bundle under both conditions),
    ``fig9_eigenfunctions.png`` (first eigenfunction of the trivial and of one nontrivial bundle
    under both), and ``fig9_boundary.csv/json``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    V, F, name = _surface_with_boundary(shared)
    res = {}
    for bc in ("neumann", "dirichlet"):
        problem = prepare(V, F, order=1, bc=bc)
        res[bc] = (problem, solve_bundles(problem, k))
    pN, sN = res["neumann"]
    pD, sD = res["dirichlet"]
    area = pN.info.area
    plt = _plt()
    chis = [b.chi for b in sN.bundles]
    fig, ax = plt.subplots(figsize=(11, 4.5), dpi=100)
    rows = []
    x = np.arange(len(chis))
    for bc, spec, mk, col in (("neumann", sN, "o", "tab:blue"), ("dirichlet", sD, "s", "tab:red")):
        for j, b in enumerate(spec.bundles):
            lam = np.asarray(b.eigenvalues) * area
            ax.scatter(
                np.full(5, j) + (-0.15 if bc == "neumann" else 0.15),
                lam[:5],
                marker=mk,
                color=col,
                s=14,
                label=bc if j == 0 else None,
            )
            rows += [
                {"bc": bc, "chi": b.chi, "i": i, "eigenvalue": float(v)}
                for i, v in enumerate(b.eigenvalues)
            ]
    ax.set_xticks(x, [f"{c}" for c in chis], rotation=90, fontsize=7)
    ax.set_xlabel("bundle χ")
    ax.set_ylabel("λ · area (first 5)")
    ax.set_title(
        f"{name}: β={pN.beta}, {pN.info.boundary_loops} boundary loop(s); Neumann vs Dirichlet",
        fontsize=9,
    )
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fig9_boundary.png")
    plt.close(fig)
    # first eigenfunctions: trivial, and the nontrivial bundle with the smallest Neumann λ_0
    nontriv = min((b for b in sN.bundles if not b.trivial), key=lambda b: b.eigenvalues[0])
    panels = []
    for bc, (problem, spec) in res.items():
        rim = [problem.V[np.r_[lp, lp[:1]]] for lp in igl.boundary_loop_all(problem.F)]
        disc = problem.discretization
        for chi, idx in ((chis[0], 1 if bc == "neumann" else 0), (nontriv.chi, 0)):
            b = spec.bundle(chi)
            vals = disc.node_signs(b.transition)[:, :3] * b.eigenvectors[disc.dofs[:, :3], idx]
            panels.append(
                dict(
                    V=problem.V,
                    F=problem.F,
                    values=vals,
                    diverging=True,
                    colorbar_label="f",
                    curves=rim,
                    curve_colors="black",
                    view=(-40, -60),
                    title=f"{bc}, χ={chi}, λ_{idx}·A={b.eigenvalues[idx] * area:.2f}",
                )
            )
    render_panels(panels, out / "fig9_eigenfunctions.png", ncols=2)
    pd.DataFrame(rows).to_csv(out / "fig9_boundary.csv", index=False)
    first = {
        bc: {b.chi: float(b.eigenvalues[0] * area) for b in s.bundles} for bc, (_, s) in res.items()
    }
    dirichlet_higher = all(first["dirichlet"][c] >= first["neumann"][c] - 1e-9 for c in chis)
    doc = {
        "mesh": name,
        "beta": pN.beta,
        "boundary_loops": pN.info.boundary_loops,
        "vertices": len(pN.V),
        "first_eigenvalue_times_area": first,
        "dirichlet_above_neumann": bool(dirichlet_higher),
        "nontrivial_shown": nontriv.chi,
        "files": {
            "png": "fig9_boundary.png",
            "eigenfunctions": "fig9_eigenfunctions.png",
            "csv": "fig9_boundary.csv",
        },
    }
    write_json(out / "fig9_boundary.json", doc, {"mesh": name, "k": k, "order": 1})
    return doc


def _optional_figure(module: str, call: Callable[[], object]) -> bool:
    """Draw the figures of another module; a failure is reported on stderr, not raised, so that
    one failing figure does not stop the others."""
    try:
        call()
    except SystemExit as exc:  # argparse-based mains may exit
        if exc.code not in (0, None):
            print(f"warning: {module} exited with {exc.code}", file=sys.stderr)
            return False
    except Exception as exc:  # report, do not stop the figures
        print(f"warning: {module} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return False
    return True


def main(out: str | os.PathLike, quick: bool = False, shared: bool = True) -> dict:
    """All figures: 7, 9, the validation table, 8 and 5."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    docs = {}
    print("figures: Fig. 7 (16 spectra of a genus-2 surface)", file=sys.stderr, flush=True)
    docs["fig7"] = fig7_spectra(out, quick=quick)
    print("figures: Fig. 9 (Dirichlet vs Neumann)", file=sys.stderr, flush=True)
    docs["fig9"] = fig9_boundary(out, quick=quick, shared=shared)
    print("figures: validation table", file=sys.stderr, flush=True)
    validation_table(out, quick=quick)
    docs["validation"] = "validation.csv"
    print(
        "figures: Fig. 8 (HKS) and Fig. 5 (cycles) from their modules", file=sys.stderr, flush=True
    )
    hks_args = [str(out / "fig8_hks.png")] + (["--k", "40"] if quick else [])
    if not shared:
        hks_args += ["--mesh", "/nonexistent-use-torus"]
    docs["fig8"] = _optional_figure("experiments.figures_hks", lambda: figures_hks.main(hks_args))
    # Fig. 5 and the zero-set figures go to their own folder (their module names the files)
    docs["fig5"] = _optional_figure(
        "experiments.figures_cycles",
        lambda: figures_cycles.main(out / "fig5_cycles", max_bundles=15 if quick else 255),
    )
    return docs
