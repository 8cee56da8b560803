"""``bundledna index DATASET --out INDEX``: spectra and descriptors of a dataset.

Exit status: 0 when the index holds at least one shape (failures are counted in the summary on
stderr and listed in the index's failures table); 1 when no shape could be indexed, or with
``--strict`` when any shape failed.
"""

from __future__ import annotations

import signal
import sys

from ..output import write_json
from .common import add_order_option, add_weld_option
from .solid import add_tetrahedralize_option


def register(sub) -> None:
    p = sub.add_parser(
        "index",
        help="index a dataset of meshes for retrieval",
        description="Compute spectra and Shape-DNA descriptors of every mesh of a dataset (a "
        "folder whose first-level subfolders are class labels, or a CSV manifest path,label) "
        "and store them as Parquet tables in an index folder. Shapes already in the index "
        "(same file content and parameters) are not recomputed; an interrupted run resumes. "
        "Tetrahedral meshes (Gmsh, Medit, VTK, TetGen) are indexed as solids, which are "
        "compared with solids only.",
    )
    p.add_argument(
        "dataset", metavar="DATASET", help="folder of meshes (surfaces, solids) or CSV manifest"
    )
    p.add_argument("--out", required=True, metavar="INDEX", help="index folder")
    p.add_argument("--k", type=int, default=50, help="descriptor values per bundle (default 50)")
    add_order_option(p)
    p.add_argument(
        "--descriptor",
        choices=("trivial", "multi", "connection"),
        default="trivial",
        help="trivial: classic Shape-DNA; multi: all 2^beta bundles, pooled; connection: "
        "the trivial bundle, the tangent bundle TM and, where beta = 0, the bundles L1, L2 of "
        "degrees 1 and 2 (4k values on beta 0, 2k otherwise; orientable surfaces only, others "
        "are recorded as failures) (default trivial)",
    )
    p.add_argument(
        "--normalization",
        choices=("area", "weyl", "none"),
        default="area",
        help="eigenvalue scaling (default area: lambda*A on a surface, lambda*V^(2/3) on a "
        "solid; weyl: the Weyl-law count, lambda*A/(4 pi), V lambda^(3/2)/(6 pi^2))",
    )
    p.add_argument(
        "--max-beta",
        type=int,
        default=6,
        help="multi: shapes with larger beta do not get all 2^beta bundles but the --lowest "
        "form and a note (default 6, i.e. at most 64 bundles per shape)",
    )
    p.add_argument(
        "--lowest",
        type=int,
        default=8,
        metavar="M",
        help="multi, beta > --max-beta: pool the spectra of the M nontrivial bundles of lowest "
        "lambda_0, found with O(beta^2 + M*beta + M^2) one-eigenpair solves (form "
        "lowest-M); 0: trivial descriptor only (default 8)",
    )
    p.add_argument(
        "--largest-component",
        action="store_true",
        help="keep the largest component of multi-component meshes",
    )
    add_weld_option(p, "every surface")
    add_tetrahedralize_option(
        p,
        "every closed surface of the dataset",
        "index the solid (surfaces with a boundary stay surfaces)",
        save=False,
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="shapes computed at the same time in local processes (joblib); -1 = all "
        "cores (default 1). With more than one, each shape's bundles are solved serially; "
        "with 1, the bundles of each shape are solved on all cores",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="Dask scheduler address (e.g. tcp://host:8786): run the shapes on that "
        "cluster instead of locally",
    )
    p.add_argument(
        "--batch-size",
        type=int,
        default=8,
        help="completed shapes between two writes to disk (default 8)",
    )
    p.add_argument(
        "--retry-failed", action="store_true", help="recompute files recorded as failures"
    )
    p.add_argument("--strict", action="store_true", help="exit 1 when any shape failed")
    p.add_argument(
        "--json", metavar="OUT", default=None, help="write a JSON summary to OUT ('-' for stdout)"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _sigterm(signum, frame):  # let `kill` flush the completed batch like Ctrl-C does
    raise KeyboardInterrupt


def run(args) -> int:
    from tqdm import tqdm

    from retrieval.indexing import build_index
    from retrieval.store import IndexParams

    params = IndexParams(
        descriptor=args.descriptor,
        k=args.k,
        order=args.order,
        normalization=args.normalization,
        max_beta=args.max_beta,
        lowest=args.lowest,
        largest_component=args.largest_component,
        weld=args.weld,
        tetrahedralize=args.tetrahedralize,
    )
    bar = None

    def progress(done, total, res):
        nonlocal bar
        if args.no_progress:
            return
        if bar is None:
            bar = tqdm(total=total, file=sys.stderr, unit="shape", desc="indexing")
        bar.update(1)
        if not res["ok"]:
            bar.set_postfix_str(f"failed: {res['key']}")

    old = signal.signal(signal.SIGTERM, _sigterm)
    try:
        summary = build_index(
            args.dataset,
            args.out,
            params,
            jobs=args.jobs,
            scheduler=args.scheduler,
            batch_size=args.batch_size,
            retry_failed=args.retry_failed,
            progress=progress,
        )
    finally:
        signal.signal(signal.SIGTERM, old)
        if bar is not None:
            bar.close()
    for sid, err in summary.failures:
        print(f"failed: {sid}: {err}", file=sys.stderr)
    print(
        f"{summary.folder}: {summary.indexed} shapes indexed, {summary.failed} failed "
        f"({summary.computed} computed, {summary.cached} cached, {summary.removed} removed) "
        f"in {summary.seconds:.1f} s",
        file=sys.stderr,
    )
    if args.json:
        write_json(summary.as_dict(), args.json)
    if summary.indexed == 0:
        print(f"error: no shape could be indexed ({summary.failed} failed)", file=sys.stderr)
        return 1
    if args.strict and summary.failed:
        print(f"error: {summary.failed} shape(s) failed (--strict)", file=sys.stderr)
        return 1
    return 0
