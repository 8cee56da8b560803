"""Commands on a tetrahedral mesh: reading a solid, and ``bundledna spectrum SOLID``.

The file's extension (:data:`descriptors.mesh.solid_readers.SOLID_FORMATS`) decides: a Gmsh,
Medit, VTK or TetGen file is read as a solid (as is a closed surface with ``--tetrahedralize``,
filled with tetrahedra by :mod:`descriptors.mesh.tetrahedralize`), and its bundles are solved by
:mod:`descriptors.bundles.solid_solve`, into the same JSON document as a surface's, whose
``mesh`` object describes the tetrahedra. ``hks`` reads its solid here too.
"""

from __future__ import annotations

import sys

import numpy as np

from .common import solve_and_report


def add_tetrahedralize_option(
    p,
    what: str = "the closed surface MESH",
    then: str = "compute the spectra of the solid",
    save: bool = True,
) -> None:
    """``--tetrahedralize [EDGE]``: fill a closed surface with tetrahedra and use the solid;
    with ``save``, also ``--save-solid FILE``, which keeps the fill."""
    from descriptors.mesh.tetrahedralize import DEFAULT_EDGE

    p.add_argument(
        "--tetrahedralize",
        nargs="?",
        const=DEFAULT_EDGE,
        default=None,
        type=float,
        metavar="EDGE",
        help=f"fill {what} with tetrahedra (fTetWild, from the optional wildmeshing package) of "
        f"edge length EDGE times the bounding-box diagonal (default {DEFAULT_EDGE:g}) and "
        f"{then}",
    )
    if save:
        p.add_argument(
            "--save-solid",
            default=None,
            metavar="FILE",
            help="write the tetrahedra of --tetrahedralize to FILE (.msh, .mesh, .vtk or .vtu), "
            "to be read again: fTetWild's fill differs from run to run",
        )


def wants_solid(args) -> bool:
    """Whether a command's MESH is to be read as a solid."""
    from descriptors.mesh.solid_readers import is_solid_path

    if getattr(args, "save_solid", None) is not None and args.tetrahedralize is None:
        raise ValueError("--save-solid writes the fill of --tetrahedralize, which is not given")
    return is_solid_path(args.mesh) or getattr(args, "tetrahedralize", None) is not None


def read_solid_problem_from_args(args, bc: bool = True):
    """The prepared solid of a command: its MESH argument and the options that apply to it."""
    from descriptors.bundles.solid_problem import prepare_solid, read_solid_problem

    if getattr(args, "holonomy", None) is not None:
        raise ValueError("--holonomy applies to triangle meshes, not to tetrahedral ones")
    save = getattr(args, "save_solid", None)
    if save is not None:
        from descriptors.mesh.solid_writers import solid_format

        solid_format(save)  # a wrong extension is one line before, not after, the fill
    options = {
        "order": args.order,
        "generators": args.generators,
        "bc": args.bc if bc else "neumann",
        "largest_component": args.largest_component,
    }
    if getattr(args, "tetrahedralize", None) is not None:
        from descriptors.bundles.problem import load_mesh
        from descriptors.mesh.solid_readers import is_solid_path
        from descriptors.mesh.tetrahedralize import tetrahedralize

        if is_solid_path(args.mesh):
            raise ValueError(
                f"--tetrahedralize fills a closed surface; {args.mesh} is a tetrahedral mesh "
                "already"
            )

        V, F = load_mesh(args.mesh, largest_component=args.largest_component, weld=args.weld)
        V, T = tetrahedralize(V, F, args.tetrahedralize)
        problem = prepare_solid(V, T, **options)
        if save is not None:
            from descriptors.mesh.solid_writers import write_solid

            write_solid(save, V, T)
        return problem
    if getattr(args, "weld", None) is not None:
        raise ValueError("--weld applies to triangle meshes; a tetrahedral mesh is read as is")
    return read_solid_problem(args.mesh, **options)


def solid_boundary_faces(problem) -> np.ndarray:
    """The boundary triangles of a prepared solid, oriented outwards (for a PLY of it)."""
    from descriptors.topology.tetrahedra import face_orientation

    topo = problem.discretization.topo
    on = topo.boundary
    F = topo.triangles[on].copy()
    sign = face_orientation(problem.T, topo.triangle_cells[on, 0], topo.triangle_corners[on, 0])
    # a cell of positive volume induces the outward orientation on its boundary triangles
    F[sign < 0] = F[sign < 0][:, [0, 2, 1]]
    return F


def run_solid_spectrum(args, problem, t0: float) -> int:
    """The rest of ``spectrum`` once the solid is prepared: solve, write the JSON, summarize."""
    from descriptors.bundles.selection import MAX_ALL_BETA, select_bundles
    from descriptors.bundles.solid_solve import solve_solid_bundles
    from descriptors.mesh.readers import display_path

    info = problem.info
    max_beta = MAX_ALL_BETA if args.max_beta is None else args.max_beta
    chis = select_bundles(args.bundles, info.beta, max_beta)
    print(
        f"{display_path(args.mesh)}: {info.vertices} vertices, {info.tetrahedra} tetrahedra, "
        f"{info.boundary_components} boundary components (genus "
        f"{', '.join(map(str, info.boundary_genus)) or '-'}), beta {info.beta}; "
        f"{len(chis)} bundle(s), P{args.order}, k={args.k}",
        file=sys.stderr,
    )

    return solve_and_report(args, problem, chis, max_beta, solve_solid_bundles, t0)
