"""``bundledna fields MESH --n N --out DIR``: the smoothest N-direction field and its singularities.

Writes ``DIR/field.npz`` (``vertices``, ``faces``, ``vectors`` (n, N, 3), ``singular_faces``,
``indices``, ``positions``, ``eigenvalue``, ``n``), ``DIR/field.ply`` (the mesh with the N unit
directions of every vertex as properties ``d0x d0y d0z d1x …``) and ``DIR/field.json`` (the
singularities with their indices and positions, and their sum); with ``--png`` also
``DIR/field.png``, the field drawn on the surface.
"""

from __future__ import annotations

import io
import sys
import time
from pathlib import Path

import numpy as np

from descriptors.common.files import write_npz_atomic, write_text_atomic

from ..output import write_json
from .common import add_bc_option, add_mesh_options, read_problem_from_args


def register(sub) -> None:
    p = sub.add_parser(
        "fields",
        help="the globally smoothest N-direction field of a mesh and its singularities",
        description="Compute the smoothest N-direction field (N = 1 vector field, 2 line "
        "field, 4 cross field): the lowest eigenvector of the connection Laplacian of the N-th "
        "power of the tangent bundle, as N unit tangent directions per vertex, with its "
        "singularities and their indices (which add up to the Euler characteristic on a closed "
        "surface). Writes DIR/field.npz, DIR/field.ply and DIR/field.json.",
    )
    p.add_argument("mesh", metavar="MESH", help="mesh file (orientable)")
    p.add_argument(
        "--n", type=int, default=1, metavar="N", help="symmetry of the field (default 1)"
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--png",
        action="store_true",
        help="also draw the field (hatches, singularities red + and blue -) to DIR/field.png",
    )
    p.add_argument(
        "--view",
        default="20,-60",
        metavar="ELEV,AZIM",
        help="camera angles of --png in degrees (default 20,-60)",
    )
    add_bc_option(p)
    add_mesh_options(p)
    p.set_defaults(func=run, order=1)


def write_field_ply(path: Path, V: np.ndarray, F: np.ndarray, vectors: np.ndarray) -> None:
    """ASCII PLY of the mesh with the directions of every vertex as ``d{j}{x,y,z}``."""
    n, N, _ = vectors.shape
    head = ["ply", "format ascii 1.0", "comment bundledna fields", f"element vertex {n}"]
    head += [f"property double {c}" for c in "xyz"]
    head += [f"property double d{j}{c}" for j in range(N) for c in "xyz"]
    head += [f"element face {len(F)}", "property list uchar int vertex_indices", "end_header"]
    buf = io.StringIO()
    buf.write("\n".join(head) + "\n")
    np.savetxt(buf, np.column_stack([V, vectors.reshape(n, 3 * N)]), fmt="%.10g", delimiter=" ")
    np.savetxt(buf, np.column_stack([np.full(len(F), 3), F]), fmt="%d", delimiter=" ")
    write_text_atomic(path, buf.getvalue())


def _view(text: str) -> tuple[float, float]:
    try:
        elev, azim = (float(x) for x in text.split(","))
    except ValueError:
        raise ValueError(f"--view must be ELEV,AZIM in degrees, got {text!r}") from None
    if not (np.isfinite(elev) and np.isfinite(azim)):
        raise ValueError(f"--view must be finite, got {text!r}")
    return elev, azim


def run(args) -> int:
    from descriptors.bundles.direction_fields import smoothest_field
    from descriptors.mesh.readers import display_path

    if args.n < 1:
        raise ValueError(f"--n must be a positive integer, got {args.n}")
    view = _view(args.view)
    t0 = time.perf_counter()
    problem = read_problem_from_args(args)
    info = problem.info
    field = smoothest_field(problem, args.n)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_npz_atomic(
        out / "field.npz",
        vertices=problem.V,
        faces=problem.F,
        vectors=field.vectors,
        singular_faces=field.singular_faces,
        indices=field.indices,
        positions=field.positions,
        eigenvalue=np.array(field.eigenvalue),
        n=np.array(field.n),
    )
    write_field_ply(out / "field.ply", problem.V, problem.F, field.vectors)
    if args.png:
        from experiments.report.field_figure import render_field

        render_field(
            problem.V,
            problem.F,
            field.vectors,
            field.positions,
            field.indices,
            out / "field.png",
            view=view,
            title=f"{display_path(args.mesh)}: smoothest {args.n}-direction field",
        )
    doc = {
        "mesh": {"path": str(args.mesh), **info.as_dict()},
        "boundary_condition": problem.boundary_condition_label,
        **field.as_dict(),
        "seconds": time.perf_counter() - t0,
    }
    write_json(doc, str(out / "field.json"))
    print(
        f"{display_path(args.mesh)}: {info.vertices} vertices, chi {info.euler_characteristic}; "
        f"smoothest {args.n}-direction field (eigenvalue {field.eigenvalue:.6g}): "
        f"{len(field.singular_faces)} singularities, indices sum to {field.index_sum:g}"
        f"{_boundary_note(field.boundary)} -> {out}",
        file=sys.stderr,
    )
    return 0


def _boundary_note(turns) -> str:
    """What the boundary adds to the index sum, for the summary line (nothing when closed)."""
    if len(turns) == 0:
        return ""
    if any(t != t for t in turns):  # NaN: the field vanishes on a Dirichlet loop
        return " (the field vanishes on the boundary)"
    return f", boundary tangent turns {sum(turns):g} relative to it ({len(turns)} loops)"
