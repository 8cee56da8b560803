"""Options shared by several subcommands."""

from __future__ import annotations

import argparse

from descriptors.mesh.weld import DEFAULT_WELD_TOLERANCE, weld_tolerance


def _tolerance(text: str) -> float:
    """argparse ``type`` of ``--weld``: a usage error (exit 1, one line) on bad input."""
    try:
        return weld_tolerance(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_weld_option(p, what: str = "the mesh") -> None:
    """``--weld [TOL]``: merge coincident vertices before anything else."""
    p.add_argument(
        "--weld",
        nargs="?",
        const=DEFAULT_WELD_TOLERANCE,
        default=None,
        type=_tolerance,
        metavar="TOL",
        help=f"merge the vertices of {what} closer than TOL times the bounding-box diagonal "
        "(triangle soups, vertices duplicated along UV seams) and drop the faces that collapse; "
        f"TOL defaults to {DEFAULT_WELD_TOLERANCE:g}, 0 merges exact duplicates only",
    )


def add_order_option(p) -> None:
    """``--order``: the Lagrange element order."""
    p.add_argument(
        "--order", type=int, choices=(1, 2, 3), default=1, help="Lagrange element order (default 1)"
    )


def add_bc_option(p) -> None:
    """``--bc``: one boundary condition, or one per boundary loop."""
    p.add_argument(
        "--bc",
        default="neumann",
        help="boundary condition: neumann (default), dirichlet, or one per boundary loop, "
        "comma-separated, loops ordered by smallest vertex index",
    )


def add_mesh_options(p) -> None:
    """``--generators``, ``--largest-component`` and ``--weld``: how a mesh is prepared."""
    p.add_argument(
        "--generators",
        choices=("shortest", "bfs"),
        default="shortest",
        help="tree-cotree variant (default shortest)",
    )
    p.add_argument(
        "--largest-component",
        action="store_true",
        help="keep the largest connected component instead of refusing several",
    )
    add_weld_option(p)


def add_descriptor_options(p, verb: str) -> None:
    """``--descriptor`` and ``--metric`` of an index's stored descriptors."""
    p.add_argument(
        "--descriptor",
        choices=("trivial", "multi", "ranked", "connection"),
        default=None,
        help=f"stored descriptor to {verb} (default: the index's own)",
    )
    p.add_argument(
        "--metric",
        choices=("log", "euclidean"),
        default=None,
        help="distance on the logarithms of the values or on the values (default log, the "
        "distance the retrieval study selects; see docs/retrieval.md)",
    )


def positive_jobs(text: str) -> int:
    """``--jobs`` value: a positive integer (argparse turns the error into ``error: …``)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {n}")
    return n


def add_jobs_option(p) -> None:
    """``--jobs N``: processes solving the bundles of the mesh at the same time."""
    p.add_argument(
        "--jobs",
        type=positive_jobs,
        default=None,
        metavar="N",
        help="processes solving bundles at the same time (default: all cores when more than "
        "one bundle is solved; 1 = serial, in this process)",
    )


def read_problem_from_args(args, bc: bool = True):
    """The prepared mesh of a command: its MESH argument and the shared mesh options."""
    from descriptors.bundles.problem import read_problem

    return read_problem(
        args.mesh,
        order=args.order,
        generators=args.generators,
        bc=args.bc if bc else "neumann",
        largest_component=args.largest_component,
        weld=args.weld,
    )


def solve_and_report(args, problem, chis: list[str], max_beta: int, solve, t0: float) -> int:
    """Solve the bundles ``chis`` with ``solve`` (a surface's or a solid's), write the
    ``spectrum`` JSON to ``args.json`` and print the summary line; the exit status.

    Only eigenvalues are written: dropping each bundle's eigenvectors keeps the peak memory of
    all bundles at that of one.
    """
    import sys
    import time

    from ..output import write_json

    def progress(i, n, chi):
        print(f"  bundle {i + 1}/{n} chi={chi or '(none)'}", file=sys.stderr)

    spectra = solve(
        problem,
        args.k,
        chis,
        max_beta=max_beta,
        progress=progress,
        workers=args.jobs,
        keep_eigenvectors=False,
    )
    doc = spectra.as_dict(path=str(args.mesh))
    doc["seconds"] = time.perf_counter() - t0
    write_json(doc, args.json)
    worst = max(float(b.residuals.max()) for b in spectra.bundles)
    print(
        f"done in {doc['seconds']:.2f} s; lowest eigenvalue per bundle: "
        + ", ".join(f"{b.chi or '-'}={b.eigenvalues[0]:.6g}" for b in spectra.bundles[:8])
        + (" ..." if len(spectra.bundles) > 8 else "")
        + f"; max residual {worst:.1e}",
        file=sys.stderr,
    )
    return 0


def write_one_bundle(args, problem, bundle, t0: float) -> dict:
    """Write the ``spectrum`` JSON of a single bundle (``--holonomy``, ``--tangent``,
    ``--degree``) to ``args.json``; the document written."""
    import time

    from ..output import write_json

    doc = {
        "mesh": {"path": str(args.mesh), **problem.info.as_dict()},
        "order": problem.order,
        "k": args.k,
        "boundary_condition": problem.boundary_condition_label,
        "generators": [g.as_dict() for g in problem.generators.generators],
        "bundles": [bundle.as_dict()],
        "seconds": time.perf_counter() - t0,
    }
    write_json(doc, args.json)
    return doc
