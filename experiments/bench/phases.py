"""Reading and :func:`descriptors.spectra.prepare`, phase by phase, next to LaPy's OFF reader.

Run ``python -m experiments.bench.phases [--reps 3] [--out DIR] [--json PATH]``. The meshes are
the 100k-vertex Fibonacci sphere and the 89k-vertex genus-2 surface (``eight.off`` from the
real meshes upsampled twice; the synthetic genus-2 surface when that file is absent), each
written once as OFF and OBJ by libigl. Every phase runs ``--reps`` times in this process and
the median is reported; set ``OPENBLAS_NUM_THREADS=1`` for numbers comparable with the
benchmark (:func:`experiments.bench.runner.run_task` does).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from descriptors.bundles.problem import load_mesh, prepare
from descriptors.discretization.assembly import discretize
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import mesh_info, validate_and_measure
from descriptors.surfaces.sphere import fibonacci_sphere
from descriptors.topology.generators import tree_cotree
from experiments.bench.meshes import synthetic
from experiments.data import MESHES


def _genus2() -> tuple[np.ndarray, np.ndarray]:
    import igl

    eight = MESHES / "eight.off"
    if not eight.exists():
        return synthetic("genus2", 89000)
    V, F = igl.read_triangle_mesh(str(eight))
    return igl.upsample(V, F, 2)


def write_meshes(folder: Path) -> dict[str, dict[str, Path]]:
    """The benchmark meshes as OFF and OBJ files in ``folder`` (written once, then reused)."""
    import igl

    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, make in (("sphere_100k", lambda: fibonacci_sphere(100000)), ("genus2_89k", _genus2)):
        paths = {ext: folder / f"{name}.{ext}" for ext in ("off", "obj")}
        if not all(p.exists() for p in paths.values()):
            V, F = make()
            for p in paths.values():
                igl.write_triangle_mesh(str(p), np.asarray(V, np.float64), np.asarray(F, np.int64))
        out[name] = paths
    return out


def _median_time(fn, reps: int, label: str, cpu: dict[str, float]) -> tuple[float, object]:
    """Median wall seconds of ``reps`` calls and the last result; the median CPU seconds go to
    ``cpu[label]`` (on shared cores the wall clock also counts time spent waiting for a core)."""
    times, cpus, result = [], [], None
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    cpu[label] = float(np.median(cpus))
    return float(np.median(times)), result


def read_phases(paths: dict[str, Path], reps: int, cpu: dict[str, float]) -> dict[str, float]:
    """Seconds to read the OFF and OBJ files, to load (read and validate) the OFF, and LaPy's
    ``TriaMesh.read_off`` on the same OFF; their CPU seconds go to ``cpu``."""
    from lapy import TriaMesh

    out = {}
    out["read_off"], _ = _median_time(lambda: read_mesh(paths["off"]), reps, "read_off", cpu)
    out["read_obj"], _ = _median_time(lambda: read_mesh(paths["obj"]), reps, "read_obj", cpu)
    out["load_mesh_off"], _ = _median_time(
        lambda: load_mesh(paths["off"]), reps, "load_mesh_off", cpu
    )
    out["lapy_read_off"], _ = _median_time(
        lambda: TriaMesh.read_off(str(paths["off"])), reps, "lapy_read_off", cpu
    )
    return out


def prepare_phases(
    V: np.ndarray, F: np.ndarray, reps: int, cpu: dict[str, float], order: int = 1
) -> dict[str, float]:
    """Seconds of each step of :func:`descriptors.bundles.problem.prepare`, in its order and with
    what it passes on, and in total; their CPU seconds go to ``cpu``."""
    out = {}
    out["validate_mesh"], (V, F, L, topo, area) = _median_time(
        lambda: validate_and_measure(V, F), reps, "validate_mesh", cpu
    )
    out["mesh_info"], _ = _median_time(
        lambda: mesh_info(F, L, topo, components=1, area=area), reps, "mesh_info", cpu
    )
    out["tree_cotree"], _ = _median_time(lambda: tree_cotree(F, L, topo), reps, "tree_cotree", cpu)
    out["discretize"], _ = _median_time(
        lambda: discretize(F, L, order, topo, area=area), reps, "discretize", cpu
    )
    out["prepare"], _ = _median_time(lambda: prepare(V, F, order), reps, "prepare", cpu)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.bench.phases", description=__doc__)
    ap.add_argument("--reps", type=int, default=3, help="runs per phase (median reported)")
    ap.add_argument("--out", type=Path, default=None, help="folder for the mesh files")
    ap.add_argument("--json", type=Path, default=None, help="write the timings here")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    folder = args.out or Path(tempfile.gettempdir()) / "bundledna-phases"
    results = {}
    for name, paths in write_meshes(folder).items():
        cpu: dict[str, float] = {}
        res = read_phases(paths, args.reps, cpu)
        V, F = read_mesh(paths["off"])
        res.update(prepare_phases(V, F, args.reps, cpu))
        results[name] = {"vertices": len(V), "wall": res, "cpu": cpu}
        print(f"{name} ({len(V)} vertices), median of {args.reps}, s:", file=sys.stderr)
        print(f"  {'phase':<14} {'wall':>7} {'cpu':>7}", file=sys.stderr)
        for k, v in res.items():
            print(f"  {k:<14} {v:7.3f} {cpu[k]:7.3f}", file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
