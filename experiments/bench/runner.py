"""One timed run of a benchmark task in a fresh process, and the statistics of repeated runs.

:func:`run_task` starts ``python -m experiments.bench.worker TASK_JSON`` with one BLAS thread
(``OPENBLAS_NUM_THREADS``, also OMP and MKL) and measures the whole process: wall time around
it, peak memory as the worker's own high-water mark. Every part of the benchmark
(:mod:`experiments.bench.run`, :mod:`experiments.bench.targets`) times through it, so both tools
are measured the same way.
"""

from __future__ import annotations

import argparse
import compileall
import json
import logging
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
K = 50


log = logging.getLogger("experiments.bench")


def compile_sources() -> None:
    """Byte-compile this repository's packages, once per benchmark run.

    pip byte-compiles what it installs (LaPy, numpy, scipy), but not an editable install,
    and with ``PYTHONDONTWRITEBYTECODE`` set nothing is cached either: every worker would
    then compile bundledna's modules again, a large part of its start-up. Compiled here, both
    tools start from bytecode, as they do once installed.
    """
    for pkg in ("descriptors", "retrieval", "experiments", "bundledna"):
        compileall.compile_dir(str(REPO / pkg), quiet=1)


def run_task(task: dict) -> dict:
    """Run one worker task in a fresh process; add whole-process wall time and peak RSS.

    Parameters
    ----------
    task : dict
        The worker's task (``tool``, ``mesh``, ``k``, ...; see :mod:`experiments.bench.worker`).

    Returns
    -------
    dict
        The worker's result with ``wall`` (seconds) and ``rss_mib``, or ``{"error", "wall"}``
        when the worker failed.
    """
    cmd = [sys.executable, "-m", "experiments.bench.worker", json.dumps(task)]
    code, wall, maxrss_mib, out, err = _timed(cmd)
    if code != 0:
        msg = err.decode(errors="replace").strip().splitlines()
        return {"error": msg[-1] if msg else f"exit {code}", "wall": wall}
    res = json.loads(out.decode().strip().splitlines()[-1])
    res["wall"] = wall
    # The worker's own VmHWM: on Linux the parent's ru_maxrss of a child is floored at the
    # parent's RSS at fork time, so every small run would read the driver's size.
    res["rss_mib"] = res.get("hwm_mib") or maxrss_mib
    return res


def run_command(args: list[str]) -> dict:
    """Run a command of this repository's environment (e.g. ``bundledna spectrum ...``) as
    :func:`run_task` runs a worker: one BLAS thread, whole-process wall time; ``{"wall"}``, or
    ``{"error", "wall"}`` when it failed."""
    code, wall, _, _, err = _timed(args)
    if code != 0:
        msg = err.decode(errors="replace").strip().splitlines()
        return {"error": msg[-1] if msg else f"exit {code}", "wall": wall}
    return {"wall": wall}


def _timed(cmd: list[str]) -> tuple[int, float, float, bytes, bytes]:
    """Exit code, wall seconds, peak RSS (MiB, as the kernel reports it for this child),
    standard output and error of ``cmd`` run with one BLAS thread from the repository."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, env=env, cwd=REPO)
        # wait4 gives this child's own peak RSS (RUSAGE_CHILDREN would be a running maximum)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        fo.seek(0)
        fe.seek(0)
        out, err = fo.read(), fe.read()
    return os.waitstatus_to_exitcode(status), wall, ru.ru_maxrss / 1024.0, out, err


def rel_diff(a, b) -> float:
    """Max relative eigenvalue difference; a zero eigenvalue is compared on the scale of λ_max."""
    a, b = np.asarray(a), np.asarray(b)
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    scale = np.maximum(np.abs(a), 1e-8 * np.abs(a).max())
    big = np.abs(a) > 1e-8 * np.abs(a).max()
    d = np.abs(a - b)
    return float(
        max(
            np.max(d[big] / scale[big], initial=0.0), np.max(d[~big] / np.abs(a).max(), initial=0.0)
        )
    )


def median(rows: list[dict], key: str) -> float | None:
    """Median of ``key`` over the runs that have it and did not fail; None when none did."""
    vals = [r[key] for r in rows if r.get(key) is not None and "error" not in r]
    return float(np.median(vals)) if vals else None


def part_main(
    argv,
    name: str,
    description: str,
    run: Callable[[Path, argparse.Namespace], dict],
    markdown: Callable[[dict], str],
    add_arguments: Callable[[argparse.ArgumentParser], None] | None = None,
) -> int:
    """The command line of one benchmark part: ``python -m experiments.bench.NAME``.

    Parses ``--out`` (and what ``add_arguments`` adds), compiles the sources, calls
    ``run(out, args)`` and writes ``NAME.json`` and ``NAME.md`` into ``out``, printing the
    Markdown; the exit status.
    """
    ap = argparse.ArgumentParser(
        prog=f"python -m experiments.bench.{name}", description=description
    )
    if add_arguments is not None:
        add_arguments(ap)
    ap.add_argument("--out", default=str(REPO / "bench"), help="output folder")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", stream=sys.stderr)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    compile_sources()
    doc = run(out, args)
    doc["duration_s"] = time.perf_counter() - t0
    (out / f"{name}.json").write_text(json.dumps(doc, indent=1, default=float))
    (out / f"{name}.md").write_text(markdown(doc))
    sys.stdout.write(markdown(doc))
    return 0


def add_reps(ap: argparse.ArgumentParser) -> None:
    """``--reps N`` (default 3)."""
    ap.add_argument("--reps", type=int, default=3, help="repetitions (default 3)")


def alternate(tasks: dict[str, dict], reps: int, label: str = "") -> dict[str, list]:
    """Run every task ``reps`` times, in turn, the order reversed every other round (so that
    a drift of the machine's speed falls on all alike); the results per task."""
    rows: dict[str, list] = {name: [] for name in tasks}
    for r in range(reps):
        names = list(tasks) if r % 2 == 0 else list(tasks)[::-1]
        for name in names:
            res = run_task(tasks[name])
            rows[name].append(res)
            log.info(
                "%s%-28s rep %d: %s",
                label,
                name,
                r,
                res.get("error") or f"{res['wall']:.2f} s, {res['rss_mib']:.0f} MiB",
            )
    return rows
