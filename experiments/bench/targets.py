"""The eigensolver targets, side by side with LaPy in one run, with a per-phase breakdown.

``python -m experiments.bench.targets [--reps 3] [--out DIR]`` (also the first part of
``make bench``). Every run is a fresh process (:mod:`experiments.bench.worker`) with one BLAS
thread, reading the mesh from an OFF file as a user would (LaPy with its own reader), and
LaPy and bundledna alternate. Cases:

- trivial P1, k = 50, on a 100k-vertex sphere: bundledna's default solver, its ARPACK path
  and LaPy;
- all 16 bundles of the 89k-vertex genus-2 mesh (``eight.off`` subdivided twice) on all
  cores (``workers=None``, what ``--jobs`` defaults to), against one LaPy trivial run, with
  the peak memory of every worker;
- one flat U(1) spectrum against one real bundle on a 20k torus (solve time only; the
  generators' oriented crossings, per mesh like the real bundles' transition sets, are counted
  with prepare), and the tangent bundle TM (``tangent=1``) against the same real bundle;
- what ``index`` pays per shape at 10k vertices: the kitten read, prepared and solved five
  times in one process by each tool (start-up and imports paid once);
- P2 and P3 (trivial, k = 50) on a 22k-vertex genus-2 mesh, default solver vs ARPACK path.

Phases: read (parsing the file), prepare (validation, topology, generators, FE space),
order (the eigensolver's bandwidth-reducing order, permuting the matrices, forming A − σB),
factorization, solves, products (sparse products with A and B: mass products, residuals,
polishing), dense (everything else the eigensolver does: orthogonalization, Rayleigh–Ritz,
restarts, Ritz vectors; ARPACK's own work on its path) and start-up (interpreter and imports:
whole-process time minus the in-process time). For several bundles the phase times are summed
over bundles (over all workers), so they add up to more than the wall time on 2 cores.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from descriptors.mesh.readers import read_mesh
from descriptors.surfaces.sphere import fibonacci_sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments.bench.figures import targets_markdown
from experiments.bench.runner import (
    K,
    add_reps,
    alternate,
    median,
    part_main,
    rel_diff,
)
from experiments.data import MESHES

PHASES = ("t_read", "t_setup", "t_order", "t_factorization", "t_solves", "t_products", "t_dense")
PHASE_NAMES = ("read", "prepare", "order", "factorization", "solves", "products", "dense")


def write_off(path: Path, V: np.ndarray, F: np.ndarray) -> Path:
    import igl

    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists():
        igl.write_triangle_mesh(str(path), V, F)
    return path


def all_bundles_tasks(mesh: str) -> dict[str, dict]:
    """One LaPy trivial run and all bundles of ``mesh`` on all cores (``workers=None``, what
    ``--jobs`` defaults to), eigenvectors dropped as they are solved."""
    base = {"mesh": mesh, "k": K, "read": True}
    return {
        "lapy": {"tool": "lapy", **base},
        "bundledna all": {
            "tool": "bundledna",
            "bundles": "all",
            "workers": None,
            "keep_eigenvectors": False,
            **base,
        },  # fmt: skip
    }


def target_meshes(out: Path) -> dict:
    """The 100k sphere, the 89k genus-2 mesh and a 10k genus-2 mesh, as OFF files."""
    import igl

    meshes = {}
    V, F = fibonacci_sphere(100_000)
    meshes["sphere 100k"] = write_off(out / "sphere_100k.off", V, F)
    V, F = read_mesh(MESHES / "eight.off")
    V2, F2 = igl.upsample(V, F, 2)
    meshes["genus2 89k"] = write_off(out / "eight_x2.off", V2, F2)
    V1, F1 = igl.upsample(V, F, 1)
    meshes["genus2 22k"] = write_off(out / "eight_x1.off", V1, F1)
    meshes["genus2 6k"] = write_off(out / "eight.off", V, F)
    meshes["torus 20k"] = write_off(out / "torus_20k.off", *torus_of_revolution(1.0, 0.4, 224, 90))
    meshes["kitten 10k"] = str(MESHES / "kitten.off")
    return {k: str(v) for k, v in meshes.items()}


def run_phases(rows: list[dict]) -> dict:
    """Median phases, wall time, start-up, peak memory, solve count and largest residual of
    repeated runs of one task (failed runs left out)."""
    ok = [r for r in rows if "error" not in r]
    out = {name: median(ok, key) for name, key in zip(PHASE_NAMES, PHASES, strict=True)}
    starts = [r["wall"] - r["t_in_process"] for r in ok if r.get("t_in_process")]
    out["start-up"] = float(np.median(starts)) if starts else None
    out["wall"] = median(ok, "wall")
    out["rss_mib"] = median(ok, "rss_mib")
    out["solves_count"] = ok[0].get("solves") if ok else None
    out["max_residual"] = ok[0].get("max_residual") if ok else None
    return out


def run_targets(out: Path, reps: int) -> dict:
    """Run the four target cases (module docstring); their phases, ratios and differences."""
    meshes = target_meshes(out / "meshes")
    doc: dict = {"k": K, "reps": reps, "meshes": meshes, "cases": {}}

    # 1. trivial P1 on the 100k sphere
    sph = meshes["sphere 100k"]
    base = {"mesh": sph, "k": K, "read": True}
    rows = alternate(
        {
            "lapy": {"tool": "lapy", **base},
            "bundledna": {"tool": "bundledna", "bundles": "trivial", **base},
            "bundledna arpack": {
                "tool": "bundledna",
                "bundles": "trivial",
                "method": "arpack",
                **base,
            },
        },
        reps,
    )
    case = {name: run_phases(r) for name, r in rows.items()}
    ok = {name: [x for x in r if "error" not in x] for name, r in rows.items()}
    if ok["bundledna"] and ok["bundledna arpack"] and ok["lapy"]:
        case["ratio_vs_lapy"] = case["bundledna"]["wall"] / case["lapy"]["wall"]
        case["eig_rel_diff_vs_arpack"] = rel_diff(
            ok["bundledna arpack"][0]["eigenvalues"][0], ok["bundledna"][0]["eigenvalues"][0]
        )
        case["eig_rel_diff_vs_lapy"] = rel_diff(
            ok["lapy"][0]["eigenvalues"][0], ok["bundledna"][0]["eigenvalues"][0]
        )
    doc["cases"]["sphere 100k trivial P1"] = case

    # 2. all 16 bundles of the 89k genus-2 mesh on all cores, against one LaPy trivial run
    rows = alternate(all_bundles_tasks(meshes["genus2 89k"]), max(1, reps - 1))
    case = {name: run_phases(r) for name, r in rows.items()}
    ok = [x for x in rows["bundledna all"] if "error" not in x]
    if ok:
        case["n_bundles"] = len(ok[0]["chis"])
        hwm = [max(x["worker_hwm_mib"]) for x in ok if x.get("worker_hwm_mib")]
        case["worker_peak_mib"] = float(np.median(hwm)) if hwm else None
        case["parent_peak_mib"] = median(ok, "rss_mib")
    if ok and case["lapy"]["wall"]:
        case["ratio_vs_lapy"] = case["bundledna all"]["wall"] / case["lapy"]["wall"]
        if case.get("worker_peak_mib"):
            case["worker_peak_vs_lapy"] = case["worker_peak_mib"] / case["lapy"]["rss_mib"]
    doc["cases"]["genus2 89k all bundles"] = case

    # 3. a flat U(1) bundle against a real one on the same mesh (complex Krylov, the solves
    # through the 2n real embedding)
    tor = meshes["torus 20k"]
    base = {"tool": "bundledna", "mesh": tor, "k": K, "read": True}
    rows = alternate(
        {"real χ=10": {**base, "bundles": "10"}, "U(1) a=(0.3, 0)": {**base, "holonomy": "0.3,0"}},
        reps,
    )
    case = {name: run_phases(r) for name, r in rows.items()}
    if case["real χ=10"]["wall"] and case["U(1) a=(0.3, 0)"]["wall"]:
        in_process = {
            name: np.median([x["t_solve"] for x in r if "error" not in x])
            for name, r in rows.items()
        }
        case["spectrum_ratio_u1_vs_real"] = float(
            in_process["U(1) a=(0.3, 0)"] / in_process["real χ=10"]
        )
    doc["cases"]["torus 20k U(1) vs real"] = case

    # 3b. the tangent bundle against the same real bundle (a connection with curvature; the
    # complex factor CHOLMOD's own, no embedding)
    rows = alternate({"real χ=10": {**base, "bundles": "10"}, "TM": {**base, "tangent": 1}}, reps)
    case = {name: run_phases(r) for name, r in rows.items()}
    if case["real χ=10"]["wall"] and case["TM"]["wall"]:
        in_process = {
            name: np.median([x["t_solve"] for x in r if "error" not in x])
            for name, r in rows.items()
        }
        case["spectrum_ratio_tm_vs_real"] = float(in_process["TM"] / in_process["real χ=10"])
    doc["cases"]["torus 20k TM vs real"] = case

    # 3c. what index pays per shape at the size of most collections: a 10k mesh read, prepared
    # and solved again and again in one process (imports and start-up paid once)
    base = {"tool": "per_shape", "mesh": meshes["kitten 10k"], "k": K, "reps": 5}
    tasks = {side: {**base, "side": side} for side in ("lapy", "bundledna")}
    rows = alternate(tasks, reps)
    per = {
        side: [t for x in r if "error" not in x for t in x["per_shape"]] for side, r in rows.items()
    }
    case = {}
    for side, ts in per.items():
        if ts:
            case[f"{side}_min_s"], case[f"{side}_median_s"] = min(ts), float(np.median(ts))
    if per["lapy"] and per["bundledna"]:
        case["ratio_min"] = min(per["bundledna"]) / min(per["lapy"])
        case["ratio_median"] = case["bundledna_median_s"] / case["lapy_median_s"]
    doc["cases"]["kitten 10k per shape, one process"] = case

    # 4. higher orders: default solver against the ARPACK path
    for order, mesh in ((2, "genus2 22k"), (3, "genus2 22k")):
        base = {"tool": "bundledna", "mesh": meshes[mesh], "k": K, "read": True}
        rows = alternate(
            {
                "bundledna": {**base, "order": order},
                "bundledna arpack": {**base, "order": order, "method": "arpack"},
            },
            max(1, reps - 1),
        )
        case = {name: run_phases(r) for name, r in rows.items()}
        ok = {name: [x for x in r if "error" not in x] for name, r in rows.items()}
        if ok["bundledna"] and ok["bundledna arpack"]:
            case["n_dofs"] = ok["bundledna"][0]["n_dofs"]
            case["ratio_vs_arpack"] = case["bundledna"]["wall"] / case["bundledna arpack"]["wall"]
            case["eig_rel_diff_vs_arpack"] = rel_diff(
                ok["bundledna arpack"][0]["eigenvalues"][0],
                ok["bundledna"][0]["eigenvalues"][0],
            )
        doc["cases"][f"{mesh} trivial P{order}"] = case
    return doc


def main(argv=None) -> int:
    return part_main(
        argv,
        "targets",
        __doc__,
        lambda out, a: run_targets(out, a.reps),
        targets_markdown,
        add_reps,
    )


if __name__ == "__main__":
    raise SystemExit(main())
