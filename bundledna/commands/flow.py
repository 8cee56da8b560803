"""``bundledna flow MESH --generator I``: spectral flow of flat U(1) bundles.

The holonomy phase of one generator runs over [0, 1] with the others fixed (``--base``); the
first k eigenvalues at each phase are written as CSV and JSON, with a figure of the curves.
Phases 0 and ½ of a real base are the real line bundles, marked in the figure.
"""

from __future__ import annotations

import io
import sys
import time
from pathlib import Path

import numpy as np

from descriptors.common.files import write_text_atomic

from ..output import write_json
from .common import add_bc_option, add_mesh_options, add_order_option, read_problem_from_args


def register(sub) -> None:
    p = sub.add_parser(
        "flow",
        help="eigenvalues of flat U(1) bundles as one holonomy phase runs over [0, 1]",
        description="Spectral flow: the first k Laplacian eigenvalues of the flat U(1) bundle "
        "whose holonomy phase along generator I runs over [0, 1] (the others fixed by --base), "
        "written to OUT/flow.csv, OUT/flow.json and OUT/flow.png. Phases are fractions of a "
        "turn; 0 and 1/2 are the real line bundles. Needs an orientable surface.",
    )
    p.add_argument("mesh", metavar="MESH", help="mesh file")
    p.add_argument(
        "--generator",
        type=int,
        required=True,
        metavar="I",
        help="index of the generator whose phase varies (as in the spectrum JSON)",
    )
    p.add_argument(
        "--steps",
        type=int,
        default=20,
        help="intervals of [0, 1] (default 20; phase 1/2 is always included)",
    )
    p.add_argument(
        "--base",
        default=None,
        metavar="A0,A1,...",
        help="phases of all generators (the varied one is ignored; default all 0)",
    )
    p.add_argument("--k", type=int, default=20, help="eigenvalues per phase (default 20)")
    add_order_option(p)
    add_bc_option(p)
    add_mesh_options(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=run)


def flow_phases(steps: int) -> np.ndarray:
    """``steps + 1`` equally spaced phases of [0, 1], and ½ if it is not among them."""
    return np.union1d(np.linspace(0.0, 1.0, steps + 1), [0.5])


def write_csv(path: Path, phases: np.ndarray, lam: np.ndarray) -> None:
    """One row per phase: ``phase, lambda_0, …, lambda_{k-1}``."""
    buf = io.StringIO()
    k = lam.shape[1]
    buf.write(",".join(["phase"] + [f"lambda_{j}" for j in range(k)]) + "\n")
    np.savetxt(buf, np.column_stack([phases, lam]), delimiter=",", fmt="%.12g")
    write_text_atomic(path, buf.getvalue())


def plot_flow(
    path: Path, phases: np.ndarray, lam: np.ndarray, generator: int, real_marks: bool, title: str
) -> None:
    """The eigenvalue curves against the phase, real bundles marked at 0 and ½ (and 1)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5), dpi=120)
    for j in range(lam.shape[1]):
        ax.plot(phases, lam[:, j], color="C0", lw=1.2)
    if real_marks:
        for a, label, color in ((0.0, "real bundle a=0", "C1"), (0.5, "real bundle a=1/2", "C3")):
            for at in (a, 1.0) if a == 0.0 else (a,):
                i = int(np.argmin(np.abs(phases - at)))
                ax.plot(
                    np.full(lam.shape[1], phases[i]), lam[i], "o", ms=4, color=color,
                    label=label if at == a else None,
                )  # fmt: skip
            ax.axvline(a, color=color, lw=0.6, ls="--")
        ax.axvline(1.0, color="C1", lw=0.6, ls="--")
        ax.legend(loc="upper left", fontsize=8)
    ax.set_xlabel(f"holonomy phase a of generator {generator} (turns)")
    ax.set_ylabel("eigenvalue λ")
    ax.set_xlim(0.0, 1.0)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def run(args) -> int:
    from descriptors.bundles.holonomy import check_phases, holonomy_spectrum, real_chi
    from descriptors.linalg.factorization import Analyses
    from descriptors.mesh.readers import display_path

    if args.k < 1:
        raise ValueError(f"--k must be positive, got {args.k}")
    if args.steps < 1:
        raise ValueError(f"--steps must be positive, got {args.steps}")
    t0 = time.perf_counter()
    problem = read_problem_from_args(args)
    info = problem.info
    if not 0 <= args.generator < info.beta:
        raise ValueError(
            f"--generator {args.generator} out of range: this mesh has beta = {info.beta} "
            "generators"
        )
    base = check_phases(problem, args.base if args.base is not None else [0.0] * info.beta)
    # the flow leaves the real bundles: refuse a non-orientable surface up front
    probe = base.copy()
    probe[args.generator] = 0.25
    check_phases(problem, probe)
    phases = flow_phases(args.steps)
    others_real = real_chi(np.delete(base, args.generator)) is not None
    print(
        f"{display_path(args.mesh)}: {info.vertices} vertices, beta {info.beta}; generator "
        f"{args.generator}, {len(phases)} phases, base {base.tolist()}, P{args.order}, "
        f"k={args.k}",
        file=sys.stderr,
    )
    # with the other phases real, a -> 1 - a is complex conjugation: same spectrum
    mirror = others_real
    lam = np.zeros((len(phases), args.k))
    residual = 0.0
    done: dict[float, np.ndarray] = {}
    analyses = Analyses()  # every phase off {0, 1/2} has the same pattern: one analysis
    for i, a in enumerate(phases):
        key = round(min(a, 1.0 - a), 12) if mirror else round(a % 1.0, 12)
        if key not in done:
            ph = base.copy()
            ph[args.generator] = a
            s = holonomy_spectrum(problem, ph, args.k, keep_eigenvectors=False, analyses=analyses)
            done[key] = s.eigenvalues
            residual = max(residual, float(s.residuals.max()))
            print(
                f"  phase {i + 1}/{len(phases)} a={a:.4f}: lowest {s.eigenvalues[0]:.6g}",
                file=sys.stderr,
            )
        lam[i] = done[key]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "flow.csv", phases, lam)
    seconds = time.perf_counter() - t0
    write_json(
        {
            "mesh": {"path": str(args.mesh), **info.as_dict()},
            "order": args.order,
            "k": args.k,
            "boundary_condition": problem.boundary_condition_label,
            "generators": [g.as_dict() for g in problem.generators.generators],
            "generator": args.generator,
            "base": base.tolist(),
            "phases": phases.tolist(),
            "eigenvalues": lam.tolist(),
            "real_bundles": {
                str(a): real_chi(np.where(np.arange(info.beta) == args.generator, a, base))
                for a in (0.0, 0.5)
            }
            if others_real
            else {},
            "max_residual": residual,
            "seconds": seconds,
        },
        str(out / "flow.json"),
    )
    plot_flow(
        out / "flow.png",
        phases,
        lam,
        args.generator,
        others_real,
        f"{display_path(args.mesh)}: spectral flow along generator {args.generator}",
    )
    print(
        f"done in {seconds:.2f} s: {len(done)} spectra -> {out}/flow.csv, flow.json, flow.png; "
        f"max residual {residual:.1e}",
        file=sys.stderr,
    )
    return 0
