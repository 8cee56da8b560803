"""``bundledna cycles MESH --out cycles.json``: zero-set cycles and geometry-aware generators.

JSON contract::

    {"mesh": {...as in spectrum...}, "generators": [{"index", "kind", "vertices"}, ...],
     "bundles": [{"chi", "eigenvalue", "length", "class",
                  "components": [{"closed", "length", "points", "edges"}, ...]}, ...],
     "selected": [indices into "bundles" of the geometry-aware basis]}

Point j of a component lies on mesh edge ``edges[j] = (a, b)``. With ``--order 2|3`` the zero
set is extracted on a subdivision of each face: points strictly inside a face then have
``edges[j] = (-1, -1)`` and ``faces[j]`` (an added key) gives their face.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from descriptors.common.files import write_text_atomic

from ..output import write_json
from .common import (
    add_bc_option,
    add_jobs_option,
    add_mesh_options,
    add_order_option,
    read_problem_from_args,
)


def register(sub) -> None:
    p = sub.add_parser(
        "cycles",
        help="zero-set cycles of first bundle eigenfunctions; geometry-aware generators",
        description="Extract the zero sets of the first eigenfunction of nontrivial line "
        "bundles (polylines with length and Z2 homology class) and select the shortest "
        "basis of homology among them (seed Fig. 5). Writes JSON (and OBJ polylines).",
    )
    p.add_argument("mesh", metavar="MESH", help="mesh file")
    p.add_argument(
        "--out", metavar="JSON", default="-", help="output JSON file, '-' for stdout (default)"
    )
    p.add_argument(
        "--obj", metavar="OBJ", default=None, help="also write the polylines as OBJ v/l records"
    )
    add_order_option(p)
    p.add_argument(
        "--bundles",
        default="all",
        help="'all' (default: every nontrivial bundle, capped by --max-bundles) or "
        "comma-separated nontrivial CHI strings",
    )
    p.add_argument(
        "--max-bundles",
        type=int,
        default=255,
        help="cap for --bundles all: bundles with fewest active generators first "
        "(default 255 = all bundles up to genus 4); 0 = no cap",
    )
    p.add_argument(
        "--k",
        type=int,
        default=1,
        help="eigenpairs solved per bundle (the first one is used; default 1)",
    )
    p.add_argument(
        "--subdivisions",
        type=int,
        default=None,
        help="lattice steps per edge for P2/P3 zero sets (default 2*order)",
    )
    add_mesh_options(p)
    add_jobs_option(p)
    add_bc_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from descriptors.signatures.geometry_aware import geometry_aware_generators

    if args.k < 1:
        raise ValueError(f"--k must be positive, got {args.k}")
    if args.max_bundles < 0:
        raise ValueError(f"--max-bundles must be >= 0, got {args.max_bundles}")
    t0 = time.perf_counter()
    problem = read_problem_from_args(args)
    info = problem.info
    if info.beta == 0:
        raise ValueError(f"{args.mesh} has beta = 0: no nontrivial bundle, no cycles")
    print(
        f"{args.mesh}: {info.vertices} vertices, {info.faces} faces, genus {info.genus}, "
        f"{info.boundary_loops} boundary loops, beta {info.beta}; P{args.order}",
        file=sys.stderr,
    )

    def progress(i, n, chi):
        if n <= 16 or i % 16 == 0 or i == n - 1:
            print(f"  bundle {i + 1}/{n} chi={chi}", file=sys.stderr)

    sel = geometry_aware_generators(
        problem,
        args.bundles,
        k=args.k,
        max_bundles=args.max_bundles or None,
        subdivisions=args.subdivisions,
        progress=progress,
        workers=args.jobs,
    )
    doc = {
        "mesh": {"path": str(args.mesh), **info.as_dict()},
        "order": problem.order,
        "boundary_condition": problem.boundary_condition_label,
        "generators": [g.as_dict() for g in problem.generators.generators],
        "bundles": [z.as_dict() for z in sel.zero_sets],
        "selected": list(sel.selected),
        "complete": sel.complete,
        "seconds": time.perf_counter() - t0,
    }
    write_json(doc, args.out)
    if args.obj:
        write_text_atomic(Path(args.obj), polylines_obj(sel))
    for z in sel.zero_sets[:32]:
        print(
            f"  chi={z.chi} eigenvalue={z.eigenvalue:.6g} length={z.length:.6g} "
            f"class={z.class_chi} components={len(z.components)}",
            file=sys.stderr,
        )
    if len(sel.zero_sets) > 32:
        print(f"  ... {len(sel.zero_sets) - 32} more bundles", file=sys.stderr)
    print(
        "selected basis: "
        + ", ".join(
            f"{sel.zero_sets[i].chi} (length {sel.zero_sets[i].length:.4g})" for i in sel.selected
        )
        + ("" if sel.complete else f"  [incomplete: {len(sel.selected)} of {info.beta}]")
        + f"; done in {doc['seconds']:.2f} s",
        file=sys.stderr,
    )
    return 0


def polylines_obj(sel) -> str:
    """OBJ text: one ``v`` per point and one ``l`` record per component (loops closed)."""
    lines = ["# bundledna cycles: zero sets of first eigenfunctions, one 'g' per bundle"]
    nv = 0
    for z in sel.zero_sets:
        lines.append(f"g chi_{z.chi}")
        for c in z.components:
            lines += [f"v {p[0]:.9g} {p[1]:.9g} {p[2]:.9g}" for p in c.points]
            idx = list(range(nv + 1, nv + len(c.points) + 1))
            if c.closed:
                idx.append(nv + 1)
            nv += len(c.points)
            lines.append("l " + " ".join(map(str, idx)))
    return "\n".join(lines) + "\n"
