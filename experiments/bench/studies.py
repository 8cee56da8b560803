"""The parts of the benchmark: LaPy vs bundledna per mesh, solver variants, memory, accuracy per
second on the flat torus, growth with size.

Each study runs :func:`experiments.bench.runner.run_task` (one fresh worker process per run)
and returns plain rows for :mod:`experiments.bench.run` to collect; the tables and plots of
those rows are in :mod:`experiments.bench.figures`.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from descriptors.mesh.readers import read_mesh
from descriptors.surfaces.flat_orientable import flat_torus, flat_torus_eigenvalues
from experiments.bench.meshes import SYNTHETIC, cache_mesh, synthetic
from experiments.bench.runner import K, median, rel_diff, run_task
from experiments.data import MESHES

log = logging.getLogger("experiments.bench")


def make_meshes(out: Path, sizes: list[int]) -> list[dict]:
    """The synthetic meshes (every kind of :data:`SYNTHETIC` at every size), cached as .npz."""
    meshes = []
    for kind in SYNTHETIC:
        for n in sizes:
            V, F = synthetic(kind, n)
            path = cache_mesh(out / "meshes", f"{kind}_{n // 1000}k", V, F)
            meshes.append(
                {
                    "name": f"{kind} {n // 1000}k",
                    "kind": kind,
                    "size": n,
                    "path": str(path),
                    "nv": len(V),
                }
            )
    return meshes


def real_meshes(limit_vertices: int | None) -> list[dict]:
    """The real meshes (OBJ and OFF files of the mesh folder), optionally up to a vertex count."""
    if not MESHES.exists():
        log.info("no real meshes at %s; skipping them", MESHES)
        return []
    out = []
    for p in sorted(MESHES.iterdir()):
        if p.suffix not in (".obj", ".off"):
            continue
        V, F = read_mesh(p)
        if limit_vertices and len(V) > limit_vertices:
            continue
        out.append({"name": p.name, "kind": "real", "size": len(V), "path": str(p), "nv": len(V)})
    return out


def compare(
    mesh: dict, reps: int, all_bundles: bool, extra: dict | None = None, reps_all: int = 1
) -> dict:
    """LaPy vs bundledna trivial (and all bundles), alternating, ``reps`` times."""
    rows: dict[str, list] = {"lapy": [], "trivial": [], "all": []}
    tasks = {
        "lapy": {"tool": "lapy", "mesh": mesh["path"], "k": K},
        "trivial": {
            "tool": "bundledna",
            "mesh": mesh["path"],
            "k": K,
            "bundles": "trivial",
            **(extra or {}),
        },
    }
    if all_bundles:
        tasks["all"] = {
            "tool": "bundledna",
            "mesh": mesh["path"],
            "k": K,
            "bundles": "all",
            **(extra or {}),
        }
    for r in range(reps):
        names = list(tasks)
        if r % 2:
            names = names[::-1]
        for name in names:
            if name == "all" and r >= reps_all:
                continue
            res = run_task(tasks[name])
            rows[name].append(res)
            log.info(
                "%-18s %-8s rep %d: %s",
                mesh["name"],
                name,
                r,
                res.get("error") or f"{res['wall']:.2f} s, {res['rss_mib']:.0f} MiB",
            )
    entry = {"mesh": mesh["name"], "kind": mesh["kind"], "vertices": mesh["nv"], "runs": rows}
    for name in tasks:
        entry[f"{name}_wall"] = median(rows[name], "wall")
        entry[f"{name}_rss"] = median(rows[name], "rss_mib")
    ok = [r for r in rows["trivial"] if "error" not in r]
    okl = [r for r in rows["lapy"] if "error" not in r]
    if ok and okl:
        entry["eig_rel_diff"] = rel_diff(okl[0]["eigenvalues"][0], ok[0]["eigenvalues"][0])
        entry["max_residual"] = ok[0]["max_residual"]
        entry["beta"] = ok[0]["beta"]
        entry["solves_trivial"] = ok[0]["solves"]
    oka = [r for r in rows["all"] if "error" not in r]
    if oka:
        entry["n_bundles"] = len(oka[0]["chis"])
        entry["all_max_residual"] = oka[0]["max_residual"]
    if entry.get("lapy_wall") and entry.get("trivial_wall"):
        entry["ratio_trivial"] = entry["trivial_wall"] / entry["lapy_wall"]
    if entry.get("lapy_wall") and entry.get("all_wall"):
        entry["ratio_all"] = entry["all_wall"] / entry["lapy_wall"]
        entry["ratio_all_rss"] = entry["all_rss"] / entry["lapy_rss"]
    return entry


def variants(mesh: dict, reps: int) -> list[dict]:
    """Solver variants on one nontrivial bundle (whole process, medians)."""
    chi = "1" + "0" * 3
    base = {"tool": "bundledna", "mesh": mesh["path"], "k": K, "bundles": chi}
    cases = [
        ("ARPACK shift-invert (eigsh, ncv=2k+1)", {"method": "arpack"}),
        ("block Krylov-Schur b=8, ncv=2k+8b (default)", {"method": "block", "block": 8}),
        ("block Krylov-Schur b=8, ncv=2k+4b", {"method": "block", "block": 8, "ncv": 132}),
        ("block Krylov-Schur b=16, ncv=2k+8b", {"method": "block", "block": 16, "ncv": 228}),
    ]
    out = []
    rows = {name: [] for name, _ in cases}
    ref = None
    for r in range(reps):
        for name, opts in cases:
            res = run_task({**base, **opts})
            rows[name].append(res)
            log.info(
                "variant %-42s rep %d: %s", name, r, res.get("error") or f"{res['wall']:.2f} s"
            )
    for name, _ in cases:
        ok = [x for x in rows[name] if "error" not in x]
        e = {
            "variant": name,
            "wall": median(ok, "wall"),
            "solve": median(ok, "t_solve"),
            "rss": median(ok, "rss_mib"),
            "solves": ok[0]["solves"] if ok else None,
            "max_residual": ok[0]["max_residual"] if ok else None,
        }
        if ok and ref is None:
            ref = ok[0]["eigenvalues"][0]
        if ok:
            e["eig_rel_diff_vs_arpack"] = rel_diff(ref, ok[0]["eigenvalues"][0])
        out.append(e)
    return out


def memory_study(mesh: dict) -> dict:
    """Peak memory of LaPy trivial vs bundledna trivial vs all bundles without eigenvectors."""
    tasks = {
        "lapy": {"tool": "lapy", "mesh": mesh["path"], "k": K},
        "trivial": {"tool": "bundledna", "mesh": mesh["path"], "k": K, "bundles": "trivial"},
        "all_lean": {
            "tool": "bundledna",
            "mesh": mesh["path"],
            "k": K,
            "bundles": "all",
            "keep_eigenvectors": False,
        },
    }
    out = {"mesh": mesh["name"]}
    for name, t in tasks.items():
        r = run_task(t)
        out[f"{name}_wall"], out[f"{name}_rss"] = r.get("wall"), r.get("rss_mib")
        log.info(
            "memory %-10s %s: %s",
            name,
            mesh["name"],
            r.get("error") or f"{r['wall']:.2f} s, {r['rss_mib']:.0f} MiB",
        )
    return out


def flat_torus_study(out: Path, quick: bool) -> list[dict]:
    """Error of the first 20 trivial eigenvalues vs analytic, against whole-process time."""
    a, b = 1.0, 0.8
    exact = flat_torus_eigenvalues(a, b, (0, 0), 20)
    grids = {1: [40, 80, 160, 320], 2: [10, 20, 40, 80, 160], 3: [6, 12, 24, 48, 96]}
    if quick:
        grids = {1: [40, 80], 2: [10, 20], 3: [6, 12]}
    rows = []
    for order, nxs in grids.items():
        for nx in nxs:
            ny = max(3, int(round(nx * b / a)))
            V, F, L = flat_torus(a, b, nx, ny)
            path = out / "meshes" / f"flat_{nx}x{ny}.npz"
            path.parent.mkdir(parents=True, exist_ok=True)
            np.savez(path, V=V, F=F, L=L)
            res = run_task(
                {
                    "tool": "bundledna",
                    "mesh": str(path),
                    "k": 20,
                    "order": order,
                    "bundles": "trivial",
                }
            )
            if "error" in res:
                log.warning("flat torus P%d %d: %s", order, nx, res["error"])
                continue
            lam = np.asarray(res["eigenvalues"][0])
            err = float(np.max(np.abs(lam[1:] - exact[1:]) / exact[1:]))
            rows.append(
                {
                    "order": order,
                    "nx": nx,
                    "ny": ny,
                    "n_dofs": res["n_dofs"],
                    "wall": res["wall"],
                    "t_solve": res["t_solve"],
                    "t_setup": res["t_setup"],
                    "max_rel_error": err,
                }
            )
            log.info(
                "flat torus P%d %dx%d (%d dofs): err %.2e in %.2f s",
                order,
                nx,
                ny,
                res["n_dofs"],
                err,
                res["wall"],
            )
    return rows


def scaling_study(out: Path, quick: bool) -> list[dict]:
    """Time and memory against DOFs for P1, P2, P3 (torus of revolution, trivial, k=50)."""
    dof_targets = [10_000, 25_000, 50_000, 100_000]
    if quick:
        dof_targets = [5_000, 10_000]
    per_vertex = {1: 1, 2: 4, 3: 9}  # dofs per vertex on a closed triangle mesh
    rows = []
    for order in (1, 2, 3):
        for d in dof_targets:
            nv = d // per_vertex[order]
            V, F = synthetic("torus", nv)
            path = cache_mesh(out / "meshes", f"scal_torus_{nv}", V, F)
            res = run_task(
                {
                    "tool": "bundledna",
                    "mesh": str(path),
                    "k": K,
                    "order": order,
                    "bundles": "trivial",
                }
            )
            if "error" in res:
                log.warning("scaling P%d %d: %s", order, d, res["error"])
                continue
            rows.append(
                {
                    "order": order,
                    "n_dofs": res["n_dofs"],
                    "wall": res["wall"],
                    "t_solve": res["t_solve"],
                    "t_setup": res["t_setup"],
                    "rss_mib": res["rss_mib"],
                }
            )
            log.info(
                "scaling P%d %d dofs: %.2f s %.0f MiB",
                order,
                res["n_dofs"],
                res["wall"],
                res["rss_mib"],
            )
    return rows


def fit_exponent(x, y) -> float | None:
    """Slope of ``log y`` against ``log x`` (the growth exponent); None below two points."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2:
        return None
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])
