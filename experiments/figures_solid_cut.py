"""A solid's eigenfunctions on a planar cut: the trivial and the twisted bundle of a solid torus.

    python -m experiments.figures_solid_cut            # docs/figures/solid_cut_torus.png

The solid torus ``R = 1, a = 0.4`` (:func:`descriptors.surfaces.solids.solid_torus`, 48 slices,
4 rings, P1, Neumann) is cut by its equatorial plane ``z = 0``, an annulus. On it: the first
non-constant eigenfunction of the trivial bundle (angular frequency ``m = 1``, one sign change
per half turn, continuous) and the first eigenfunction of the twisted bundle (``m = 1/2``),
drawn in the gauge the solver uses: its local representative changes sign across the transition
set (the black segment, where that surface meets the plane), while ``|f|`` is continuous there.
Values are the P1 interpolant at the grid points of the plane, located in their cells by
barycentric coordinates.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from descriptors.bundles.solid_problem import SolidProblem, prepare_solid  # noqa: E402
from descriptors.bundles.solid_solve import solve_solid_bundle  # noqa: E402
from descriptors.surfaces.solids import solid_torus  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "docs" / "figures"
MAJOR, MINOR = 1.0, 0.4


def locate(V: np.ndarray, T: np.ndarray, P: np.ndarray, near: int = 64) -> tuple:
    """The cell holding each point and its barycentric coordinates (cell ``-1``: outside).

    Candidates are the ``near`` cells with the closest centroids; a point on a shared face
    takes the first candidate whose coordinates are all ``>= -1e-9``.
    """
    tree = cKDTree(V[T].mean(axis=1))
    _, cand = tree.query(P, k=near)
    cell = np.full(len(P), -1)
    bary = np.zeros((len(P), 4))
    for j in range(near):
        c = cand[:, j]
        todo = cell < 0
        A = V[T[c, 1:]] - V[T[c, :1]]  # (p, 3, 3): edge vectors as rows
        x = np.linalg.solve(np.transpose(A, (0, 2, 1)), (P - V[T[c, 0]])[..., None])[..., 0]
        b = np.column_stack([1 - x.sum(axis=1), x])
        hit = todo & (b.min(axis=1) >= -1e-9)
        cell[hit], bary[hit] = c[hit], b[hit]
    return cell, bary


def cut_values(problem: SolidProblem, x: np.ndarray, gauge: np.ndarray, P: np.ndarray):
    """The P1 section ``x`` at the points ``P``, each cell's corners taken with ``gauge``."""
    cell, bary = locate(problem.V, problem.T, P)
    inside = cell >= 0
    c = cell[inside]
    local = gauge[c, :4] * x[problem.discretization.dofs[c, :4]]
    out = np.full(len(P), np.nan)
    out[inside] = (bary[inside] * local).sum(axis=1)
    return out


def transition_segments(problem: SolidProblem, chi: str) -> list[np.ndarray]:
    """Where the transition set's triangles meet the plane ``z = 0``: 2-D segments."""
    tris = problem.discretization.topo.triangles[problem.transition_set(chi)]
    segs = []
    for t in problem.V[tris]:
        z = t[:, 2]
        pts = []
        for i, j in ((0, 1), (1, 2), (2, 0)):
            if (z[i] > 0) != (z[j] > 0):
                s = z[i] / (z[i] - z[j])
                pts.append(t[i, :2] + s * (t[j, :2] - t[i, :2]))
        if len(pts) == 2:
            segs.append(np.array(pts))
    return segs


def figure(out: Path = OUT, slices: int = 48, rings: int = 4, grid: int = 360) -> Path:
    """Draw the two cuts side by side; returns the PNG's path."""
    problem = prepare_solid(*solid_torus(MAJOR, MINOR, slices, rings))
    s = np.linspace(-(MAJOR + MINOR), MAJOR + MINOR, grid)
    X, Y = np.meshgrid(s, s)
    # just above z = 0, where vertices of the cross-section lie: off the cells' faces
    P = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, 1e-4)])
    panels = []
    for chi, index in (("0", 1), ("1", 0)):
        b = solve_solid_bundle(problem, chi, 4)
        gauge = problem.discretization.node_signs(problem.transition_set(chi))
        f = b.eigenvectors[:, index]
        f = f / np.abs(f).max()
        F = cut_values(problem, f, gauge, P).reshape(X.shape)
        panels.append((chi, b.eigenvalues[index], F))
    fig, axes = plt.subplots(1, 2, figsize=(10.4, 4.9), constrained_layout=True)
    titles = {
        "0": "trivial bundle: λ₁ = {:.3f} (m = 1)",
        "1": "twisted bundle: λ₀ = {:.3f} (m = 1/2)",
    }
    for ax, (chi, lam, F) in zip(axes, panels, strict=True):
        im = ax.pcolormesh(X, Y, F, cmap="RdBu_r", vmin=-1, vmax=1, shading="auto")
        # the nodal set (for the twisted bundle also along the jump, under the black line)
        ax.contour(X, Y, np.ma.masked_invalid(F), levels=[0.0], colors="0.2",
                   linewidths=1.0, linestyles="dashed")  # fmt: skip
        for seg in transition_segments(problem, chi):
            ax.plot(seg[:, 0], seg[:, 1], color="k", lw=2.2)
        ax.set_title(titles[chi].format(lam))
        ax.set_aspect("equal")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        if chi == "1":
            ax.annotate("transition set ∩ cut:\nthe sign of the\nrepresentative jumps",
                        xy=_segment_middle(problem, chi), xytext=(0.05, 0.1),
                        arrowprops={"arrowstyle": "->"}, fontsize=9)  # fmt: skip
    fig.colorbar(im, ax=axes, shrink=0.85, label="eigenfunction f / max |f|   (dashed: f = 0)")
    fig.suptitle("Solid torus R = 1, a = 0.4 (P1, Neumann, 48 × 4 prisms), cut by the plane z = 0")
    out.mkdir(parents=True, exist_ok=True)
    path = out / "solid_cut_torus.png"
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _segment_middle(problem: SolidProblem, chi: str) -> tuple[float, float]:
    segs = transition_segments(problem, chi)
    mid = np.concatenate(segs).mean(axis=0) if segs else np.zeros(2)
    return float(mid[0]), float(mid[1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.figures_solid_cut")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    print(figure(args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
