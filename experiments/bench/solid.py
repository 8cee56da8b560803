"""The solid row: trivial P1, k = 50, on a 100k-vertex tetrahedral solid torus, against LaPy.

``python -m experiments.bench.solid [--reps 3] [--out DIR]`` (also part of ``make bench``, and
``python -m experiments.bench --only solid``). The mesh is generated deterministically
(:func:`descriptors.surfaces.solids.solid_torus`, its cells made right-handed) and written once
as a VTU file by meshio into the benchmark's mesh folder; every run is a fresh process
(:mod:`experiments.bench.worker`) with one BLAS thread reading that file, bundledna with its
reader, LaPy's ``TetMesh`` through meshio (LaPy reads no VTU, and its Gmsh reader keeps
coordinates in single precision), and the two alternate. The minimum over the repetitions is
reported, the machine being shared, for the whole process and for the time inside it.

Phases: read; validation (with the triangles and edges of the cells); generators (tree–cotree
and the mesh's invariants); assembly (the P1 space and its trivial matrices; LaPy's ``Solver``);
order (the eigensolver's bandwidth-reducing order and A − σB); factorization; eigensolve (the
Krylov iteration: solves, products and dense work; LaPy's ``eigs`` with its factorization).
"""

from __future__ import annotations

from importlib.metadata import version
from pathlib import Path

from descriptors.mesh.solid_measure import signed_volumes
from descriptors.surfaces.solids import solid_torus
from experiments.bench.figures import solid_markdown
from experiments.bench.runner import (
    K,
    add_reps,
    alternate,
    part_main,
    rel_diff,
)

# 213 slices of a disk of 12 rings (469 points): 99,897 vertices, 552,096 cells, with
# cells about as long around the axis as across it (major radius 1, minor 0.4)
SLICES, RINGS = 213, 12

PHASES = (
    "read",
    "validation",
    "generators",
    "assembly",
    "order",
    "factorization",
    "eigensolve",
)


def solid_mesh(folder: Path) -> Path:
    """The benchmark's solid torus as a VTU file in ``folder`` (written once, then reused)."""
    import meshio

    path = folder / f"solid_torus_{SLICES}x{RINGS}.vtu"
    if not path.exists():
        V, T = solid_torus(1.0, 0.4, SLICES, RINGS)
        left = signed_volumes(V, T) < 0
        T[left] = T[left][:, [0, 1, 3, 2]]
        folder.mkdir(parents=True, exist_ok=True)
        meshio.write(path, meshio.Mesh(V, [("tetra", T)]))
    return path


def _summary(rows: list[dict]) -> dict:
    """Minimum over the runs that did not fail of the wall times and of every phase."""
    ok = [r for r in rows if "error" not in r]
    out: dict = {"runs": len(rows), "failed": len(rows) - len(ok)}
    if not ok:
        out["error"] = rows[0].get("error") if rows else "no runs"
        return out
    for key in ("wall", "t_in_process", "rss_mib", *(f"t_{p}" for p in PHASES)):
        vals = [r[key] for r in ok if r.get(key) is not None]
        out[key] = min(vals) if vals else None
    out["start-up"] = min(r["wall"] - r["t_in_process"] for r in ok)
    for key in ("vertices", "tetrahedra", "beta", "n_dofs", "solves", "max_residual"):
        out[key] = ok[0].get(key)
    return out


def run_solid(out: Path, reps: int) -> dict:
    """LaPy's ``TetMesh`` and bundledna on the benchmark's solid torus, ``reps`` times each."""
    path = str(solid_mesh(out / "meshes"))
    tasks = {
        "lapy": {"tool": "lapy_solid", "mesh": path, "k": K},
        "bundledna": {"tool": "bundledna_solid", "mesh": path, "k": K, "bundles": "trivial"},
    }
    rows = alternate(tasks, reps, label="solid ")
    doc: dict = {
        "k": K,
        "reps": reps,
        "mesh": f"solid torus {SLICES}x{RINGS}",
        "lapy_version": version("lapy"),
        "phases": PHASES,
        "lapy": _summary(rows["lapy"]),
        "bundledna": _summary(rows["bundledna"]),
        "walls": {name: [r.get("wall") for r in rs] for name, rs in rows.items()},
    }
    lapy, ours = doc["lapy"], doc["bundledna"]
    if "error" not in lapy and "error" not in ours:
        doc["ratio"] = ours["wall"] / lapy["wall"]
        doc["ratio_in_process"] = ours["t_in_process"] / lapy["t_in_process"]
        okl = next(x for x in rows["lapy"] if "error" not in x)
        oko = next(x for x in rows["bundledna"] if "error" not in x)
        doc["eig_rel_diff"] = rel_diff(okl["eigenvalues"][0], oko["eigenvalues"][0])
    return doc


def main(argv=None) -> int:
    return part_main(
        argv, "solid", __doc__, lambda out, a: run_solid(out, a.reps), solid_markdown, add_reps
    )


if __name__ == "__main__":
    raise SystemExit(main())
