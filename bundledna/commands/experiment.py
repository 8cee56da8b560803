"""``bundledna experiment NAME --out DIR``: the paper's experiments and figures.

NAME is one of ``deformation`` (the paper §4.1.3, Fig. 6), ``holonomy-sweep`` (the deformation SNR
of flat U(1) bundles as the holonomy phase around the thickened tube runs over [0, ½]),
``fisher`` (a Fisher-weighted combination of all bundles' eigenvalues, scored on held-out noise
draws and remeshings), ``figures`` (Figs. 5, 7, 8, 9 and the validation table), ``retrieval``
(the retrieval study), ``robustness`` (the SHREC 2010-style robustness benchmark on the real
meshes) and ``dataset`` (write the generated labelled dataset only). Progress goes
to stderr; every number is written next to its figure.
"""

from __future__ import annotations

import sys
from pathlib import Path

NAMES = (
    "deformation",
    "holonomy-sweep",
    "fisher",
    "figures",
    "retrieval",
    "robustness",
    "dataset",
)


def register(sub) -> None:
    p = sub.add_parser(
        "experiment",
        help="run one of the paper's experiments",
        description="Run an experiment and write its figures (PNG) and raw numbers (CSV/JSON) "
        "to --out. deformation: spectral curves and sensitivity of every bundle while one handle "
        "thickens; holonomy-sweep: the same SNR for flat U(1) bundles whose holonomy around the "
        "thickened tube runs over [0, 1/2]; fisher: the SNR of a Fisher-weighted combination of "
        "all bundles' eigenvalues on held-out draws; figures: the paper's figures and the "
        "validation table; retrieval: baseline vs trivial vs multi-bundle Shape-DNA on a generated "
        "dataset; robustness: retrieval of transformed real meshes (bending, remeshing, noise, "
        "scaling, holes, topology changes) per transformation; dataset: write the dataset.",
    )
    p.add_argument("name", choices=NAMES, help="which experiment")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--frames",
        type=int,
        default=None,
        help="deformation, holonomy-sweep, fisher: frames (default 30; holonomy-sweep --quick: "
        "4; fisher --quick: 6)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="small meshes and fewer eigenvalues (minutes instead of tens of minutes)",
    )
    p.add_argument(
        "--no-shared",
        action="store_true",
        help="generated surfaces only: do not use the real meshes of data/meshes",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=2,
        help="retrieval, robustness: indexing processes (default 2)",
    )
    p.add_argument("--seed", type=int, default=0, help="dataset seed (default 0)")
    p.set_defaults(func=run)


def run(args) -> int:
    out = Path(args.out)
    if args.frames is not None and args.frames < 2:
        raise ValueError(f"--frames must be at least 2, got {args.frames}")
    if args.jobs == 0 or args.jobs < -1:
        raise ValueError(f"--jobs must be positive or -1, got {args.jobs}")
    out.mkdir(parents=True, exist_ok=True)
    if args.name == "deformation":
        from experiments.deformation import main

        main(
            out,
            frames=30 if args.frames is None else args.frames,
            quick=args.quick,
            kitten=False if args.no_shared else None,
        )
    elif args.name == "holonomy-sweep":
        from experiments.holonomy_sweep import main

        main(out, frames=args.frames, quick=args.quick, kitten=not args.no_shared)
    elif args.name == "fisher":
        from experiments.fisher_snr import main

        main(out, quick=args.quick, kitten=not args.no_shared, frames=args.frames)
    elif args.name == "figures":
        from experiments.figures import main

        main(out, quick=args.quick, shared=not args.no_shared)
    elif args.name == "retrieval":
        from experiments.retrieval_study import main

        main(out, quick=args.quick, jobs=args.jobs, seed=args.seed, shared=not args.no_shared)
    elif args.name == "robustness":
        from experiments.shrec_robustness import main

        main(out, quick=args.quick, jobs=args.jobs, seed=args.seed)
    else:
        from experiments.datasets import write_dataset

        write_dataset(out, quick=args.quick, seed=args.seed)
    print(f"wrote {out}", file=sys.stderr)
    return 0
