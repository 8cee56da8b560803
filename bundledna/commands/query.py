"""``bundledna query INDEX MESH``: nearest neighbours of a mesh in an index."""

from __future__ import annotations

import sys

from ..output import write_json
from .common import add_descriptor_options, add_weld_option
from .solid import add_tetrahedralize_option


def register(sub) -> None:
    p = sub.add_parser(
        "query",
        help="rank the shapes of an index by similarity to a mesh",
        description="Compute the descriptor of MESH with the index's own parameters and print "
        "its nearest neighbours. Shapes with the query's beta rank first; shapes of another "
        "beta follow, ranked by their trivial (classic Shape-DNA) block (in an index of the "
        "connection descriptor: the trivial and tangent blocks). A solid (tetrahedral "
        "mesh) is compared with the index's solids only, a surface with its surfaces.",
    )
    p.add_argument("index", metavar="INDEX", help="index folder (bundledna index --out)")
    p.add_argument("mesh", metavar="MESH", help="query mesh file (triangles or tetrahedra)")
    p.add_argument("--top", type=int, default=10, help="number of results (default 10)")
    add_descriptor_options(p, "search")
    add_weld_option(p, "the query surface (default: as the index's shapes were)")
    add_tetrahedralize_option(
        p,
        "the closed surface MESH",
        "query the solid (default: as the index's shapes were)",
        save=False,
    )
    p.add_argument(
        "--json",
        metavar="OUT",
        default=None,
        help="write the results as JSON to OUT ('-' for stdout)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from retrieval.search import DEFAULT_METRIC, ShapeIndex

    if args.top < 1:
        raise ValueError(f"--top must be positive, got {args.top}")
    metric = args.metric or DEFAULT_METRIC
    index = ShapeIndex.load(args.index, descriptor=args.descriptor, metric=metric)
    doc = index.query_document(
        args.mesh, args.top, weld=args.weld, tetrahedralize=args.tetrahedralize
    )
    beta, kind = doc["descriptor"]["beta"], doc["descriptor"]["kind"]
    lines = [
        f"query {args.mesh} ({kind}, beta {beta}) in {args.index} [{index.descriptor_}]",
        *([f"note: {doc['note']}"] if doc["note"] else []),
        f"{'rank':>4}  {'distance':>12}  {'beta':>4}  {'label':<12}  id",
    ]
    for r in doc["results"]:
        mark = "" if r["same_beta"] else "  (other beta)"
        lines.append(
            f"{r['rank']:>4}  {r['distance']:>12.6g}  {r['beta']:>4}  "
            f"{str(r['label']):<12}  {r['id']}{mark}"
        )
    print("\n".join(lines), file=sys.stderr)
    if args.json:
        write_json(doc, args.json)
    return 0
