"""``bundledna demo --out DIR``: the main job on generated shapes and on the real meshes.

Generates a small labelled dataset, indexes it in parallel, runs the retrieval study and the
deformation-sensitivity experiment at a reduced size (two generated surfaces and the kitten's
tail), the spectra of every bundle on the real meshes of ``data/meshes`` with the weld check,
the validation table and Figs. 7 and 9, and the interactive 3-D view of a bundle on the kitten,
and writes ``DIR/report.html`` (one page: tables, figures, the 3-D view, and sentences
generated from the numbers; the plotly.js bundle is written next to it).
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="run the main job on a generated dataset and write DIR/report.html",
        description="Generate a labelled dataset, index it in parallel, run the retrieval study "
        "(libigl baseline vs trivial vs multi-bundle Shape-DNA), the deformation-sensitivity "
        "experiment (generated surfaces and the kitten's tail), the spectra of all bundles on "
        "the real meshes of data/meshes and the validation table at a reduced size (a few "
        "minutes on 2 cores), and write DIR/report.html. Progress on stderr.",
    )
    p.add_argument("--out", default="demo-output", help="output folder (default demo-output)")
    p.add_argument("--jobs", type=int, default=2, help="indexing processes (default 2)")
    p.add_argument(
        "--frames", type=int, default=20, help="frames of the deformation sequences (default 20)"
    )
    p.add_argument("--seed", type=int, default=0, help="dataset seed (default 0)")
    p.add_argument(
        "--tiny",
        action="store_true",
        help="smallest run (for tests): two torus classes, genus 1 only, 4 frames, two real "
        "meshes, no validation table",
    )
    p.set_defaults(func=run)


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run(args) -> int:
    if args.jobs == 0 or args.jobs < -1:
        raise ValueError(f"--jobs must be positive or -1, got {args.jobs}")
    if args.frames < 2:
        raise ValueError(f"--frames must be at least 2, got {args.frames}")
    from experiments import real_meshes, retrieval_study
    from experiments.datasets import write_dataset
    from experiments.figures import fig7_spectra, fig9_boundary, validation_table
    from experiments.outputs import write_json
    from experiments.report.build import build_report
    from experiments.report.field_view import write_field_view
    from experiments.report.view3d import write_view

    if not args.verbose:
        # generated remeshings carry a few thin triangles on purpose; one warning per mesh
        # would bury the demo's own progress lines
        logging.getLogger("descriptors.mesh.validate").setLevel(logging.ERROR)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    timings = {}
    _say(f"demo: writing to {out}")
    manifest = write_dataset(
        out / "retrieval" / "dataset",
        quick=True,
        seed=args.seed,
        members=3 if args.tiny else None,
        classes=("torus_r30", "torus_r34") if args.tiny else None,
    )
    timings["dataset"] = time.perf_counter() - t0
    t = time.perf_counter()
    retrieval_study.run_study(
        manifest,
        out / "retrieval",
        k_max=10 if args.tiny else 20,
        jobs=args.jobs,
        seed=args.seed,
        name="generated",
        progress=_say,
    )
    timings["retrieval"] = time.perf_counter() - t
    t = time.perf_counter()
    frames = 4 if args.tiny else args.frames
    _run_deformation(out / "deformation", frames, tiny=args.tiny)
    timings["deformation"] = time.perf_counter() - t
    t = time.perf_counter()
    _say("demo: spectra of every bundle on the real meshes, and the weld check")
    real_meshes.run(
        out / "real",
        names=real_meshes.TINY_MESHES if args.tiny else real_meshes.DEMO_MESHES,
        k=6 if args.tiny else 10,
        progress=_say,
    )
    timings["real meshes"] = time.perf_counter() - t
    if not args.tiny:
        t = time.perf_counter()
        validation_table(out / "figures", quick=True)
        timings["validation"] = time.perf_counter() - t
        t = time.perf_counter()
        _say("demo: Fig. 7 (all 16 spectra of a genus-2 surface), Fig. 9 (Dirichlet vs Neumann)")
        fig7_spectra(out / "figures", quick=True)
        fig9_boundary(out / "figures", quick=True)
        timings["figures"] = time.perf_counter() - t
    t = time.perf_counter()
    _say("demo: interactive 3-D view (a bundle's eigenfunctions, zero sets and HKS)")
    write_view(out / "view3d", k=20 if args.tiny else 40)
    timings["view3d"] = time.perf_counter() - t
    t = time.perf_counter()
    _say("demo: interactive view of the smoothest vector, line and cross fields")
    write_field_view(out / "fields", symmetries=(1, 4) if args.tiny else (1, 2, 4))
    timings["fields"] = time.perf_counter() - t
    total = time.perf_counter() - t0
    timings["total"] = total
    write_json(
        out / "demo_timings.json",
        {"seconds": timings},
        {"jobs": args.jobs, "frames": frames, "seed": args.seed, "tiny": args.tiny},
    )
    report = build_report(
        out,
        title="bundledna demo: bundle spectra, retrieval and deformation sensitivity",
        seconds=total,
    )
    _say(
        f"demo: done in {total:.0f} s ("
        + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items() if k != "total")
        + f"); open {report}"
    )
    return 0


def _run_deformation(out: Path, frames: int, tiny: bool) -> None:
    from experiments.deformation import run_case, write_outputs
    from experiments.snr import DETECT, K_GRID, METRICS
    from experiments.thickening import genus_case, kitten_case

    if tiny:
        cases = [genus_case(1, 12)]
        cfg = dict(k=10, n_noise=6, n_remesh=2)
    else:
        cases = [genus_case(1, 16), genus_case(2, 12), kitten_case()]
        cfg = dict(k=20, n_noise=20, n_remesh=10)
    for case in cases:
        # the kitten (10k vertices) costs ~1.4 s per spectra set: fewer frames and draws
        kitten = case.name == "kitten"
        n = min(frames, 10) if kitten else frames
        case_cfg = dict(cfg, n_noise=8, n_remesh=3) if kitten else cfg
        params = {
            "case": case.name,
            "description": case.description,
            "frames": n,
            "demo": True,
            "tiny": tiny,
            "noise_sigma": 0.1,
            "order": 1,
            "normalization": "area",
            "k_grid": list(K_GRID),
            "metrics": list(METRICS),
            "detect": DETECT,
            "vertices": int(len(case.V)),
            **case_cfg,
        }
        _say(f"deformation {case.name}: {len(case.V)} vertices, {n} frames")
        res = run_case(case, n_frames=n, progress=None, **case_cfg)
        doc = write_outputs(res, out, params, case=case)
        v = doc["verdict"]
        _say(
            f"deformation {case.name}: most responsive χ={v['most_responsive']} "
            f"(flips around the tube: {v['most_responsive_flips_tube']}), {res.seconds:.0f} s"
        )
