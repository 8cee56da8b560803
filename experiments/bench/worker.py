"""One timed benchmark task in a fresh process: ``python -m experiments.bench.worker TASK_JSON``.

Prints one JSON line with the eigenvalues and in-process timings on stdout.

Every import is made inside the task that needs it: the whole process is what is timed, so each
run loads only what its task uses (a LaPy run none of bundledna's solver, a bundledna run no
LaPy).
"""

from __future__ import annotations

import json
import sys
import time

T_START = time.perf_counter()


def _mesh(task):
    import numpy as np

    from experiments.bench.meshes import load_cached

    if task["mesh"].endswith(".npz"):
        with np.load(task["mesh"], allow_pickle=False) as z:
            return z["V"], z["F"], (z["L"] if "L" in z.files else None)
    V, F = load_cached(task["mesh"])
    return V, F, None


def run_lapy(task) -> dict:
    import numpy as np
    from lapy import Solver, TriaMesh

    t_read = None
    if task.get("read"):
        # what a LaPy user does: its own OFF reader (float32 coordinates)
        t = time.perf_counter()
        mesh = TriaMesh.read_off(task["mesh"])
        t_read = time.perf_counter() - t
    else:
        V, F, _ = _mesh(task)
        if task.get("validate", True):
            from descriptors.mesh.validate import validate_mesh

            V, F, _ = validate_mesh(V, F)  # same cleaned mesh as bundledna sees
    t0 = time.perf_counter()
    if t_read is None:
        mesh = TriaMesh(np.asarray(V, np.float64), np.asarray(F, np.int64))
    solver = Solver(mesh, lump=False, use_cholmod=True)
    t1 = time.perf_counter()
    evals, _ = solver.eigs(k=task["k"])
    t2 = time.perf_counter()
    return {
        "eigenvalues": [np.sort(evals).tolist()],
        "t_read": t_read,
        "t_setup": t1 - t0,
        "t_solve": t2 - t1,
    }


def run_bundledna(task) -> dict:
    from descriptors.bundles.problem import prepare
    from descriptors.bundles.solve import solve_bundles
    from descriptors.linalg.runtime import configure_process
    from descriptors.topology.generators import TopologyError

    configure_process()  # as the command line does

    t_read = None
    if task.get("read"):
        from descriptors.mesh.readers import read_mesh

        t = time.perf_counter()
        V, F = read_mesh(task["mesh"])
        L = None
        t_read = time.perf_counter() - t
    else:
        V, F, L = _mesh(task)
    t0 = time.perf_counter()
    gen = task.get("generators", "shortest")
    try:
        problem = prepare(V, F, task.get("order", 1), lengths=L, generators=gen)
        if task.get("bundles", "trivial") != "trivial":
            _ = problem.generators  # built on first use: here, with the preparation
    except TopologyError:
        # shortest-path tree-cotree failed on some large meshes (reported); BFS trees give
        # the same spectra (they only change the representatives of the classes)
        gen = "bfs"
        problem = prepare(V, F, task.get("order", 1), lengths=L, generators=gen)
    if task.get("holonomy") is not None:
        from descriptors.bundles.holonomy import problem_structure

        # the oriented crossings of the generators, shared by every phase of the mesh as the
        # real bundles' transition sets are: per mesh, with the rest of the preparation
        problem_structure(problem)
    t1 = time.perf_counter()
    opts = {
        k: task[k]
        for k in ("method", "block", "ncv", "tol", "workers", "keep_eigenvectors")
        if k in task
    }
    # serial unless asked: a task's timings should not depend on the machine's core count
    opts.setdefault("workers", 1)
    peaks = _ChildPeaks() if opts["workers"] != 1 else None
    if task.get("tangent") or task.get("degree"):
        from descriptors.bundles.connection_spectrum import connection_spectrum

        opts.pop("workers")
        opts.pop("keep_eigenvectors", None)
        c = connection_spectrum(
            problem, task.get("tangent", 0), task.get("degree", 0), task.get("holonomy"),
            k=task["k"], keep_eigenvectors=False, **opts,
        )  # fmt: skip
        results, chis = [c], [f"TM^{task.get('tangent', 0)} L_{task.get('degree', 0)}"]
    elif task.get("holonomy") is not None:
        from descriptors.bundles.holonomy import holonomy_spectrum

        opts.pop("workers")
        opts.pop("keep_eigenvectors", None)
        h = holonomy_spectrum(problem, task["holonomy"], task["k"], keep_eigenvectors=False, **opts)
        results = [h]
        chis = [h.chi or "u1"]
    else:
        s = solve_bundles(problem, task["k"], task.get("bundles", "trivial"), **opts)
        results, chis = list(s.bundles), [b.chi for b in s.bundles]
    t2 = time.perf_counter()
    worker_hwm, worker_cpu = peaks.stop() if peaks is not None else (None, None)
    out = {
        "eigenvalues": [b.eigenvalues.tolist() for b in results],
        "chis": chis,
        "max_residual": max(float(b.residuals.max()) for b in results),
        "solves": sum(b.solver.solves for b in results),
        "n_dofs": problem.discretization.n_dofs,
        "vertices": len(problem.V),
        "beta": problem.beta,
        "generators": gen,
        "t_read": t_read,
        "t_setup": t1 - t0,
        "t_solve": t2 - t1,
        # summed over bundles (over all workers when parallel)
        "t_factorization": sum(b.solver.seconds.get("factorization", 0.0) for b in results),
        "t_solves": sum(b.solver.seconds.get("solves", 0.0) for b in results),
        "t_products": sum(b.solver.seconds.get("products", 0.0) for b in results),
        "t_order": sum(b.solver.seconds.get("setup", 0.0) for b in results),
        "t_dense": sum(b.solver.seconds.get("dense", 0.0) for b in results),
        "methods": sorted({b.solver.method for b in results}),
    }
    if worker_hwm is not None:
        out["worker_hwm_mib"], out["worker_cpu_s"] = worker_hwm, worker_cpu
    if task.get("warm"):
        # a deformation frame: bend slightly, same connectivity, generators and gauge
        from descriptors.surfaces.perturbations import bend

        V2 = bend(problem.V, 0.05)
        p2 = prepare(V2, problem.F, problem.order, generators=gen)
        t3 = time.perf_counter()
        cold = solve_bundles(p2, task["k"], task.get("bundles", "trivial"), **opts)
        t4 = time.perf_counter()
        warm = solve_bundles(p2, task["k"], task.get("bundles", "trivial"), warm_start=s, **opts)
        t5 = time.perf_counter()
        import numpy as np

        out["t_cold"], out["t_warm"] = t4 - t3, t5 - t4
        out["warm_diff"] = max(
            float(np.max(np.abs(a.eigenvalues - b.eigenvalues) / np.abs(a.eigenvalues).max()))
            for a, b in zip(cold.bundles, warm.bundles, strict=True)
        )
        out["solves_cold"] = sum(b.solver.solves for b in cold.bundles)
        out["solves_warm"] = sum(b.solver.solves for b in warm.bundles)
    return out


def run_assembly(task) -> dict:
    from descriptors.discretization.assembly import discretize
    from descriptors.mesh.validate import validate_mesh
    from descriptors.topology.edges import edge_topology

    V, F, _ = _mesh(task)
    V, F, _ = validate_mesh(V, F)
    from descriptors.mesh.measure import edge_lengths

    L = edge_lengths(V, F)
    t0 = time.perf_counter()
    topo = edge_topology(F)
    t1 = time.perf_counter()
    d = discretize(F, L, task["order"], topo)
    t2 = time.perf_counter()
    A, B = d.matrices(None)
    return {
        "t_topology": t1 - t0,
        "t_discretize": t2 - t1,
        "n_dofs": d.n_dofs,
        "nnz": int(A.nnz),
        "eigenvalues": [],
    }


def run_lapy_solid(task) -> dict:
    """LaPy's ``TetMesh`` on a tetrahedral mesh file, read with meshio (LaPy reads no .vtu)."""
    import meshio
    import numpy as np
    from lapy import Solver, TetMesh

    t0 = time.perf_counter()
    mesh = meshio.read(task["mesh"])
    V, T = mesh.points, mesh.cells_dict["tetra"]
    t1 = time.perf_counter()
    solver = Solver(TetMesh(V, T), lump=False, use_cholmod=True)
    t2 = time.perf_counter()
    evals, _ = solver.eigs(k=task["k"])
    t3 = time.perf_counter()
    return {
        "eigenvalues": [np.sort(evals).tolist()],
        "vertices": len(V),
        "tetrahedra": len(T),
        "t_read": t1 - t0,
        "t_assembly": t2 - t1,
        "t_eigensolve": t3 - t2,
    }


def run_bundledna_solid(task) -> dict:
    """bundledna on a tetrahedral mesh file: the steps of ``prepare_solid``, each timed, then
    the bundles (trivial by default) serially."""
    import numpy as np

    from descriptors.bundles.problem import parse_boundary_condition
    from descriptors.bundles.solid_problem import SolidProblem
    from descriptors.bundles.solid_solve import solve_solid_bundles
    from descriptors.discretization.solid_assembly import discretize_solid
    from descriptors.linalg.runtime import configure_process
    from descriptors.mesh.solid_readers import read_solid
    from descriptors.mesh.solid_validate import solid_info, validate_solid
    from descriptors.topology.solid_generators import solid_tree_cotree

    configure_process()  # as the command line does
    t0 = time.perf_counter()
    V, T = read_solid(task["mesh"])
    t1 = time.perf_counter()
    V, T, L, topo, volume = validate_solid(V, T)
    t2 = time.perf_counter()
    gens = solid_tree_cotree(T, L, topo)
    info = solid_info(T, L, topo, volume, gens.beta)
    t3 = time.perf_counter()
    disc = discretize_solid(T, L, task.get("order", 1), topo, volume=volume)
    t4 = time.perf_counter()
    bcs = parse_boundary_condition("neumann", info.boundary_components)
    problem = SolidProblem(V, T, L, info, gens, disc, bcs, np.zeros(0, np.int64))
    s = solve_solid_bundles(problem, task["k"], task.get("bundles", "trivial"), workers=1)
    t5 = time.perf_counter()
    results = list(s.bundles)

    def summed(key: str) -> float:
        return sum(b.solver.seconds.get(key, 0.0) for b in results)

    return {
        "eigenvalues": [b.eigenvalues.tolist() for b in results],
        "chis": [b.chi for b in results],
        "vertices": info.vertices,
        "tetrahedra": info.tetrahedra,
        "beta": problem.beta,
        "n_dofs": disc.n_dofs,
        "max_residual": max(float(b.residuals.max()) for b in results),
        "solves": sum(b.solver.solves for b in results),
        "t_read": t1 - t0,
        "t_validation": t2 - t1,
        "t_generators": t3 - t2,
        "t_assembly": t4 - t3,
        "t_solve": t5 - t4,
        "t_order": summed("setup"),
        "t_factorization": summed("factorization"),
        # the Krylov iteration: solves with the factor, products with A and B, dense work
        "t_eigensolve": summed("solves") + summed("products") + summed("dense"),
    }


def run_per_shape(task) -> dict:
    """One shape after another in one process, as ``index`` pays per shape: read, prepare and
    solve the trivial bundle (bundledna, ``side="bundledna"``) or read and solve with LaPy
    (``side="lapy"``), ``task["reps"]`` times after one warm-up; the seconds of each."""
    import numpy as np

    if task["side"] == "lapy":
        from lapy import Solver, TriaMesh

        def once():
            mesh = TriaMesh.read_off(task["mesh"])
            evals, _ = Solver(mesh, lump=False, use_cholmod=True).eigs(k=task["k"])
            return np.sort(evals)

    else:
        from descriptors.bundles.problem import prepare
        from descriptors.bundles.solve import solve_bundles
        from descriptors.linalg.runtime import configure_process
        from descriptors.mesh.readers import read_mesh

        configure_process()

        def once():
            # as index reads a shape: prepare validates the mesh once
            V, F = read_mesh(task["mesh"])
            s = solve_bundles(prepare(V, F), task["k"], "trivial", workers=1,
                              keep_eigenvectors=False)  # fmt: skip
            return s.bundles[0].eigenvalues

    once()
    seconds = []
    for _ in range(task.get("reps", 5)):
        t = time.perf_counter()
        lam = once()
        seconds.append(time.perf_counter() - t)
    return {"eigenvalues": [np.asarray(lam).tolist()], "per_shape": seconds}


def run_load(task) -> dict:
    """``load_mesh`` (read and validate, bundledna) and ``TriaMesh.read_off`` (LaPy) on one OFF
    file, alternating in this process, ``task["reps"]`` times each after one warm-up of each
    (imports paid before); the seconds of each."""
    from lapy import TriaMesh

    from descriptors.bundles.problem import load_mesh

    readers = {"bundledna": load_mesh, "lapy": TriaMesh.read_off}
    for read in readers.values():
        read(task["mesh"])
    seconds: dict[str, list[float]] = {side: [] for side in readers}
    for r in range(task.get("reps", 7)):
        for side in list(readers) if r % 2 == 0 else list(readers)[::-1]:
            t = time.perf_counter()
            readers[side](task["mesh"])
            seconds[side].append(time.perf_counter() - t)
    return {"load": seconds}


def _vm_hwm_mib(pid: int | str = "self") -> float | None:
    """Peak RSS (VmHWM) of a process (default this one) in MiB; None when it cannot be read.

    Unlike ``ru_maxrss`` seen by the parent, it is not floored at the parent's RSS (Linux
    carries the pre-exec, forked-from-parent high-water mark into ``ru_maxrss``).
    """
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def _child_pids() -> set[int]:
    """Live child processes of this one, read from /proc without reaping them."""
    import os
    from pathlib import Path

    pids: set[int] = set()
    for task in Path(f"/proc/{os.getpid()}/task").glob("*/children"):
        try:
            pids.update(int(x) for x in task.read_text().split())
        except OSError:
            pass
    return pids


def _cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of a process from ``/proc/PID/stat``; None when it is gone."""
    import os

    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        # fields after the command name start at stat's 3rd field: utime, stime are 14, 15
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


class _ChildPeaks:
    """VmHWM and CPU time of each child process (the bundle workers), polled while they live.

    The high-water mark and the CPU time only grow and the pool's workers live until every
    bundle is done, so the last reading of each is its total. CPU times show how the work was
    shared whatever else runs on the machine.
    """

    def __init__(self, interval: float = 0.05):
        import threading

        self.peaks: dict[int, float] = {}
        self.cpu: dict[int, float] = {}
        self._interval = interval
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._done.wait(self._interval):
            for pid in _child_pids():
                hwm, cpu = _vm_hwm_mib(pid), _cpu_seconds(pid)
                if hwm is not None:
                    self.peaks[pid] = max(hwm, self.peaks.get(pid, 0.0))
                if cpu is not None:
                    self.cpu[pid] = max(cpu, self.cpu.get(pid, 0.0))

    def stop(self) -> tuple[list[float], list[float]]:
        """Stop polling; peaks in MiB and CPU seconds, one per child seen, by pid."""
        self._done.set()
        self._thread.join()
        pids = sorted(self.peaks)
        return [self.peaks[p] for p in pids], [self.cpu.get(p, 0.0) for p in pids]


def main() -> int:
    task = json.loads(sys.argv[1])
    fn = {
        "lapy": run_lapy,
        "bundledna": run_bundledna,
        "assembly": run_assembly,
        "lapy_solid": run_lapy_solid,
        "bundledna_solid": run_bundledna_solid,
        "per_shape": run_per_shape,
        "load": run_load,
    }[task["tool"]]
    out = fn(task)
    out["t_in_process"] = time.perf_counter() - T_START
    out["cpu_s"] = time.process_time()  # this process only, not its workers
    out["hwm_mib"] = _vm_hwm_mib()
    sys.stdout.write(json.dumps(out) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
