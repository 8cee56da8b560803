"""The paper's Fig. 8: heat kernel signatures of the trivial and nontrivial bundles over time.

Rows are bundles, columns times; each column shares one colour range (log HKS) so the rows can
be compared: where the active loop passes, the nontrivial HKS is lower ("cools down").

    python -m experiments.figures_hks [OUT.png] [--mesh MESH]

Default mesh: the kitten of ``data/meshes`` (genus 1), else a torus of revolution.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.signatures.heat import auto_times, spectra_hks
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments.data import MESHES
from experiments.report.render import render_panels

log = logging.getLogger(__name__)


def hks_figure(
    V: np.ndarray,
    F: np.ndarray,
    path: str | Path,
    k: int = 100,
    n_times: int = 4,
    view: tuple[float, float] = (20.0, -60.0),
    up: str = "z",
    title: str = "",
) -> dict:
    """Render HKS of every bundle (rows) at ``n_times`` times (columns) to ``path`` (PNG).

    Times: log-spaced over the middle of the trivial bundle's automatic range (the ends are
    uniform: the short end is local, the long end constant).

    Returns
    -------
    dict with ``times`` (n_times,), ``chis``, ``hks`` (bundles, n, n_times) and
    ``ratio_min`` (bundles,): min over vertices of HKS_ξ/HKS_trivial at the longest time.
    """
    spectra = solve_bundles(prepare(V, F), k, "all")
    full = auto_times(spectra.bundles[0].eigenvalues, 2)
    lo, hi = np.log(full)
    times = np.exp(np.linspace(lo + 0.35 * (hi - lo), hi - 0.1 * (hi - lo), n_times))
    sigs = spectra_hks(spectra, times)
    H = np.stack([s.values for s in sigs])
    logH = np.log(H)
    panels = []
    # row 0: log HKS_trivial (own range per panel); rows 1..: HKS_ξ / HKS_trivial in [0, 1],
    # which is what "cools down" means and stays readable where HKS_ξ spans many decades
    for bi, s in enumerate(sigs):
        for ti, t in enumerate(times):
            if bi == 0:
                kw = dict(
                    values=logH[0, :, ti],
                    cmap="inferno",
                    colorbar_label="log HKS",
                    title=f"log HKS trivial  t={t:.3g}",
                )
            else:
                kw = dict(
                    values=H[bi, :, ti] / H[0, :, ti],
                    vmin=0.0,
                    vmax=1.0,
                    cmap="inferno",
                    colorbar_label="HKS ratio",
                    title=f"HKS {s.chi} / trivial  t={t:.3g}",
                )
            panels.append(dict(V=V, F=F, view=view, up=up, **kw))
    render_panels(panels, path, ncols=n_times, suptitle=title or "HKS on line bundles")
    ratio = (H[:, :, -1] / H[0, :, -1]).min(axis=1)
    return {
        "times": times,
        "chis": [s.chi for s in sigs],
        "hks": H,
        "ratio_min": ratio,
        "converged": [bool(np.all(s.converged())) for s in sigs],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="fig8_hks.png")
    ap.add_argument("--mesh", default=None)
    ap.add_argument("--k", type=int, default=100)
    args = ap.parse_args(argv)
    mesh = Path(args.mesh) if args.mesh else MESHES / "kitten.off"
    if mesh.is_file():
        V, F = load_mesh(mesh)
        name = mesh.name
    else:
        V, F = torus_of_revolution(1.0, 0.4, 80, 32)
        name = "torus of revolution R=1 r=0.4"
    info = hks_figure(
        V,
        F,
        args.out,
        k=args.k,
        up="y" if mesh.is_file() else "z",
        title=f"{name}: top log HKS of the trivial bundle; below HKS_xi/HKS_trivial (0..1)",
    )
    print(
        f"wrote {args.out}; times {np.round(info['times'], 4).tolist()}; "
        f"min HKS_xi/HKS_0 at the longest time: "
        + ", ".join(f"{c}={r:.3g}" for c, r in zip(info["chis"], info["ratio_min"], strict=True))
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
