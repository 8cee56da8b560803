"""One parallel map over local worker processes that survives the death of a worker.

:func:`process_map` runs ``fn(*args)`` for every task, in this process (``jobs=1``) or in a
joblib/loky pool of ``jobs`` processes with one BLAS thread each, and yields each task's key
and result as it completes. When a worker process dies (killed, segfault, out of memory), loky
loses every task in flight, so each worker marks the task it is running in a small file; after
the crash the marked tasks are rerun one by one, each in a fresh single-worker pool, and one
whose worker dies again is handed to ``on_death``; the others go back to a fresh pool. An
exception raised by ``fn`` itself is not a death: it propagates to the caller.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from descriptors.linalg.runtime import configure_process

log = logging.getLogger(__name__)

ONE_BLAS_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class WorkerDiedError(RuntimeError):
    """A task whose worker process died, in the shared pool and again alone."""


def _raise_death(key: str, detail: str) -> Any:
    raise WorkerDiedError(f"worker died while running task {key}: {detail}")


def _configured(fn: Callable, *args) -> Any:
    """``fn(*args)`` in a worker process tuned as the command line's own process is.

    A worker is a fresh process: without the tuning it would factorize on the reference BLAS
    and give results that differ from a serial run in the last bits.
    """
    configure_process()
    return fn(*args)


def _tracked(fn: Callable, key: str, args: tuple, marks: str) -> tuple[str, Any]:
    """Run ``fn(*args)`` in a tuned worker, marking the task as in flight in ``marks/<pid>``."""
    configure_process()
    mark = Path(marks) / str(os.getpid())
    mark.write_text(key, encoding="utf-8")
    res = fn(*args)
    mark.unlink(missing_ok=True)
    return key, res


def _in_flight(marks: Path) -> list[str]:
    keys = []
    for mark in sorted(marks.iterdir()):
        try:
            keys.append(mark.read_text(encoding="utf-8"))
        except OSError:
            pass
    return keys


def _isolated(
    fn: Callable, tasks: list[tuple[str, tuple]], on_death: Callable[[str, str], Any]
) -> list[tuple[str, Any]]:
    """Each task in its own fresh single-worker loky pool, so a worker death names its task."""
    from joblib.externals.loky.process_executor import ProcessPoolExecutor, TerminatedWorkerError

    pools = [ProcessPoolExecutor(max_workers=1, env=ONE_BLAS_THREAD) for _ in tasks]
    try:
        futures = [
            ex.submit(_configured, fn, *args) for ex, (_, args) in zip(pools, tasks, strict=True)
        ]
        out = []
        for fut, (key, _) in zip(futures, tasks, strict=True):
            try:
                out.append((key, fut.result()))
            except TerminatedWorkerError as exc:
                out.append((key, on_death(key, str(exc))))
        return out
    finally:
        for ex in pools:
            ex.shutdown(wait=True, kill_workers=True)


def _pooled(
    fn: Callable, tasks: Sequence[tuple[str, tuple]], jobs: int, on_death: Callable[[str, str], Any]
) -> Iterator[tuple[str, Any]]:
    from joblib import Parallel, delayed, parallel_config
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    remaining = dict(tasks)
    blind = 0  # consecutive worker deaths with no task in flight
    while remaining:
        marks = Path(tempfile.mkdtemp(prefix="bundledna-inflight-"))
        suspects: list[str] = []
        try:
            # inner_max_num_threads sets OPENBLAS/OMP/MKL_NUM_THREADS=1 in each loky worker
            with parallel_config(backend="loky", inner_max_num_threads=1):
                run = Parallel(n_jobs=jobs, return_as="generator_unordered")
                for key, res in run(
                    delayed(_tracked)(fn, k, args, str(marks))
                    for k, args in list(remaining.items())
                ):
                    remaining.pop(key, None)
                    yield key, res
            return
        except TerminatedWorkerError as exc:
            # loky lost every task in flight; the marks say which tasks were running
            suspects = [k for k in _in_flight(marks) if k in remaining]
            log.warning(
                "a worker process died (%s); %d task(s) were in flight, %d left",
                " ".join(str(exc).split())[:120],
                len(suspects),
                len(remaining),
            )
            if not suspects:
                blind += 1
                if blind >= 3:
                    raise RuntimeError(
                        "worker processes keep dying outside any task: "
                        f"{' '.join(str(exc).split())[:200]}"
                    ) from None
        finally:
            shutil.rmtree(marks, ignore_errors=True)
        if suspects:
            blind = 0
        # at most `jobs` suspects (one mark per worker): rerun them side by side, one per pool
        yield from _isolated(fn, [(k, remaining.pop(k)) for k in suspects], on_death)


def process_map(
    fn: Callable,
    tasks: Sequence[tuple[str, tuple]],
    jobs: int = 1,
    on_death: Callable[[str, str], Any] | None = None,
) -> Iterator[tuple[str, Any]]:
    """``(key, fn(*args))`` for every task, in the order the tasks complete.

    Parameters
    ----------
    fn : callable
        A module-level (picklable) function.
    tasks : sequence of (str, tuple)
        ``(key, args)``; the keys must be distinct.
    jobs : int
        1: in this process, in order. More, or -1 for all cores: in that many loky worker
        processes with one BLAS thread each.
    on_death : callable, optional
        ``on_death(key, detail)`` gives the result of a task whose worker died again when it
        ran alone (``detail``: the pool's message, with the exit code); by default
        :class:`WorkerDiedError` is raised.

    Yields
    ------
    (str, object)
        A task's key and its result.
    """
    on_death = on_death or _raise_death
    if jobs == 1:
        for key, args in tasks:
            yield key, fn(*args)
        return
    yield from _pooled(fn, tasks, jobs, on_death)
