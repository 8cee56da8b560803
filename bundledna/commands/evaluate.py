"""``bundledna evaluate INDEX``: leave-one-out retrieval measures of an index."""

from __future__ import annotations

import sys

from ..output import write_json
from .common import add_descriptor_options


def register(sub) -> None:
    p = sub.add_parser(
        "evaluate",
        help="leave-one-out retrieval evaluation of an index (NN, FT, ST, E, DCG, mAP)",
        description="Query every labelled shape of the index against all others and report "
        "the Princeton Shape Benchmark measures, overall and per class.",
    )
    p.add_argument("index", metavar="INDEX", help="index folder")
    add_descriptor_options(p, "evaluate")
    p.add_argument(
        "--json", metavar="OUT", default="-", help="output file, '-' for stdout (default)"
    )
    p.add_argument(
        "--plot", metavar="PR.png", default=None, help="write the precision-recall curve as a PNG"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from retrieval.evaluate import (
        METRIC_NAMES,
        evaluate_index,
        mixed_kinds_note,
        plot_precision_recall,
    )
    from retrieval.search import DEFAULT_METRIC, ShapeIndex

    metric = args.metric or DEFAULT_METRIC
    index = ShapeIndex.load(args.index, descriptor=args.descriptor, metric=metric)
    ev = evaluate_index(index)
    note = mixed_kinds_note(index)
    doc = ev.as_dict(str(args.index), index.describe(), note)
    write_json(doc, args.json)
    if args.plot:
        plot_precision_recall(ev, args.plot, title=f"{args.index} [{index.descriptor_}]")
    m = ev.metrics
    if note:
        print(f"note: {note}", file=sys.stderr)
    print(
        f"{ev.shapes} shapes, {ev.classes} classes, {ev.queries} queries: "
        + "  ".join(f"{k} {m[k]:.3f}" for k in METRIC_NAMES),
        file=sys.stderr,
    )
    return 0
