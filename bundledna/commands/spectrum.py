"""``bundledna spectrum MESH``: eigenvalues of the selected bundles, as JSON (see the README)."""

from __future__ import annotations

import sys
import time

from .common import (
    add_bc_option,
    add_jobs_option,
    add_mesh_options,
    add_order_option,
    read_problem_from_args,
    solve_and_report,
    write_one_bundle,
)
from .connection import add_connection_options, run_connection_spectrum, wants_connection
from .solid import (
    add_tetrahedralize_option,
    read_solid_problem_from_args,
    run_solid_spectrum,
    wants_solid,
)


def register(sub) -> None:
    p = sub.add_parser(
        "spectrum",
        help="Laplacian spectra of the line bundles of a mesh",
        description="Compute the first k Laplacian eigenvalues of every selected real line "
        "bundle of a triangle mesh (OBJ, OFF, PLY, STL) and write them as JSON.",
    )
    p.add_argument("mesh", metavar="MESH", help="mesh file")
    p.add_argument("--k", type=int, default=50, help="eigenvalues per bundle (default 50)")
    add_order_option(p)
    p.add_argument(
        "--bundles",
        default="all",
        help="'all' (default), 'trivial', or comma-separated CHI strings of 0/1, "
        "one character per generator",
    )
    p.add_argument(
        "--holonomy",
        default=None,
        metavar="A0,A1,...",
        help="one flat U(1) bundle instead of the real ones: a holonomy phase per generator "
        "(fraction of a turn, modulo 1), in the order of the JSON's 'generators'; 0 and 1/2 "
        "are the real bundles; other phases need an orientable surface",
    )
    add_connection_options(p)
    add_tetrahedralize_option(p)
    add_bc_option(p)
    add_mesh_options(p)
    add_jobs_option(p)
    p.add_argument(
        "--max-beta",
        type=int,
        default=None,
        help="largest beta for which --bundles all is accepted (default 12)",
    )
    p.add_argument(
        "--json", metavar="OUT", default="-", help="output file, '-' for stdout (default)"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from descriptors.bundles.selection import MAX_ALL_BETA, select_bundles
    from descriptors.bundles.solve import solve_bundles
    from descriptors.mesh.readers import display_path

    if args.k < 1:
        raise ValueError(f"--k must be positive, got {args.k}")
    t0 = time.perf_counter()
    if wants_solid(args):
        if wants_connection(args):
            raise ValueError(
                "--tangent and --degree are for triangle meshes (surfaces); a solid has the "
                "real bundles of --bundles"
            )
        return run_solid_spectrum(args, read_solid_problem_from_args(args), t0)
    problem = read_problem_from_args(args)
    info = problem.info
    if wants_connection(args):
        return run_connection_spectrum(args, problem, t0)
    if args.holonomy is not None:
        return _run_holonomy(args, problem, t0)
    max_beta = MAX_ALL_BETA if args.max_beta is None else args.max_beta
    chis = select_bundles(args.bundles, info.beta, max_beta)
    print(
        f"{display_path(args.mesh)}: {info.vertices} vertices, {info.faces} faces, "
        f"genus {info.genus}, {info.boundary_loops} boundary loops, beta {info.beta}; "
        f"{len(chis)} bundle(s), P{args.order}, k={args.k}",
        file=sys.stderr,
    )

    return solve_and_report(args, problem, chis, max_beta, solve_bundles, t0)


def _run_holonomy(args, problem, t0: float) -> int:
    """``--holonomy``: the spectrum of one flat U(1) bundle, in the ``spectrum`` schema."""
    from descriptors.bundles.holonomy import check_phases, holonomy_spectrum
    from descriptors.mesh.readers import display_path

    info = problem.info
    phases = check_phases(problem, args.holonomy)
    print(
        f"{display_path(args.mesh)}: {info.vertices} vertices, {info.faces} faces, "
        f"genus {info.genus}, beta {info.beta}; holonomy {phases.tolist()}, P{args.order}, "
        f"k={args.k}",
        file=sys.stderr,
    )
    s = holonomy_spectrum(problem, phases, args.k, keep_eigenvectors=False)
    doc = write_one_bundle(args, problem, s, t0)
    print(
        f"done in {doc['seconds']:.2f} s; lowest eigenvalue {s.eigenvalues[0]:.6g} "
        f"({'real bundle ' + repr(s.chi) if s.real else 'complex'}); max residual "
        f"{float(s.residuals.max()):.1e}",
        file=sys.stderr,
    )
    return 0
