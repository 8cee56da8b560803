"""Bundles solved in forked worker processes that share the prepared problem.

The workers inherit the parent's memory at fork (copy-on-write): the mesh, the matrices and
the generators' gauges are never pickled; each worker returns its bundles' results. Each
worker keeps one BLAS thread, ignores Ctrl-C (the parent handles it and stops the workers),
and dies with its parent.
"""

from __future__ import annotations

import logging
import os
import time
from contextlib import contextmanager

import numpy as np

from descriptors.common.machine import available_cores
from descriptors.linalg.runtime import configure_process

log = logging.getLogger(__name__)


class BundleWorkerError(RuntimeError):
    """A worker process solving bundles died (killed, e.g. out of memory, or crashed)."""


def check_workers(workers: int | None, n_bundles: int) -> int:
    """Worker processes for ``n_bundles`` bundles.

    Parameters
    ----------
    workers : int or None
        Requested processes; ``None``: all available cores when more than one bundle is
        solved, 1 otherwise.
    n_bundles : int

    Returns
    -------
    int
        ``min(workers, n_bundles)``, at least 1.

    Raises
    ------
    ValueError
        If ``workers`` is not a positive integer or None.
    """
    if workers is None:
        workers = available_cores() if n_bundles > 1 else 1
    elif isinstance(workers, bool) or not isinstance(workers, (int, np.integer)):
        raise ValueError(f"workers must be a positive integer or None, got {workers!r}")
    elif workers < 1:
        raise ValueError(f"workers must be a positive integer or None, got {workers}")
    return int(max(1, min(workers, n_bundles)))


# What a bundle worker process solves with, set by _init_worker. Workers are forked, so this
# is the parent's own memory, shared copy-on-write: the mesh and matrices are never pickled.
_WORKER_STATE: dict | None = None


def _die_with_parent(parent: int | None) -> None:
    """Have the kernel kill this worker when its parent dies (Linux ``PR_SET_PDEATHSIG``).

    A parent killed outright (SIGKILL, the out-of-memory killer) cannot stop its workers; they
    would wait for work forever and keep its output pipes open.
    """
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if parent is not None and os.getppid() != parent:  # it died before the call above
        os._exit(1)


def _init_worker(state: dict) -> None:
    import signal

    global _WORKER_STATE
    _WORKER_STATE = state
    # Ctrl-C reaches the whole process group: the parent handles it and terminates the
    # workers; and a SIGTERM handler inherited from the parent (``index`` installs one) must
    # not keep a worker alive when the parent stops it
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(state.get("parent"))
    # memory reuse from bundle to bundle; the BLAS stays the parent's, as the serial path has it
    configure_process(blas=False)
    from threadpoolctl import threadpool_limits

    # one BLAS thread per process: several workers on few cores would oversubscribe them
    # (ARPACK ran 3-10x slower with 2 BLAS threads on 2 busy cores)
    threadpool_limits(1)


def _worker_solve(chi: str):
    if _WORKER_STATE is None:  # pragma: no cover - only reachable when misused outside the pool
        raise RuntimeError("bundle worker used without its initializer")
    return _WORKER_STATE["solve_one"](_WORKER_STATE, chi)


def fork_context() -> tuple[object | None, str | None]:
    """The fork multiprocessing context and None, or None and why fork cannot be used."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        return None, "the fork start method is not available on this platform"
    if mp.current_process().daemon:
        return None, "this is a daemonic process, which may not have children"
    return mp.get_context("fork"), None


def _describe_deaths(processes) -> str:
    """How the pool's processes ended, e.g. ``" (SIGKILL)"``; empty when none failed."""
    import signal

    codes = set()
    for proc in processes:
        proc.join(timeout=1.0)
        # the pool's manager thread may be reaping the same process: its exit status then
        # reaches this Process object a moment later, and until then it reads None
        deadline = time.monotonic() + 1.0
        while proc.exitcode is None and time.monotonic() < deadline:
            time.sleep(0.01)
        code = proc.exitcode
        if code is None or code == 0:
            continue
        if code < 0:
            try:
                codes.add(signal.Signals(-code).name)
            except ValueError:
                codes.add(f"signal {-code}")
        else:
            codes.add(f"exit code {code}")
    if len(codes) > 1:
        # the pool terminates the survivors of a broken pool: their SIGTERM is not the cause
        codes.discard("SIGTERM")
    return f" ({', '.join(sorted(codes))})" if codes else ""


@contextmanager
def _interrupt_deferred():
    """A Ctrl-C during the block is held back and delivered when the block ends.

    Blocking SIGINT in this thread would not do: the kernel hands a process-directed signal to
    any other thread (the pool's), and Python raises it here all the same. A handler that only
    records it does.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread receives Python's signal handlers
        return
    caught: list[int] = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        if caught:
            signal.raise_signal(signal.SIGINT)


def solve_parallel(chis: list[str], workers: int, ctx, state: dict, progress) -> list:
    """Bundles in a pool of forked processes; results in the order of ``chis``.

    ``state["solve_one"](state, chi)`` solves one bundle in a worker. The state is passed
    through the pool's initializer, so with fork nothing in it is pickled.
    """
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    out: list = [None] * len(chis)
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(state,)
    )
    processes: list = []
    pending: dict = {}
    ok = False
    try:
        # A Ctrl-C arriving while the processes are forked would be swallowed by the at-fork
        # handlers (logging's) and the run would go on; one arriving between a process's start
        # and its registration in the pool would leave a worker nobody stops, and the exit
        # would wait for it forever. Hold it back until the pool is complete and fed.
        with _interrupt_deferred():
            for i, chi in enumerate(chis):
                pending[pool.submit(_worker_solve, chi)] = i  # raises once the pool broke
            # with fork the pool starts all its processes at the first submit; keep them to
            # report how one died and to stop the others on an error
            processes = list((getattr(pool, "_processes", None) or {}).values())
        done = 0
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                i = pending.pop(fut)
                out[i] = fut.result()  # a worker's exception is raised here
                if progress is not None:
                    progress(done, len(chis), chis[i])
                done += 1
        ok = True
    except BrokenProcessPool:
        lost = [i for i, b in enumerate(out) if b is None]
        names = ", ".join(chis[j] or "(trivial)" for j in lost[:8])
        more = f" and {len(lost) - 8} more" if len(lost) > 8 else ""
        raise BundleWorkerError(
            f"a bundle worker process died{_describe_deaths(processes)}, killed "
            f"(e.g. out of memory) or crashed, with {len(lost)} bundle(s) unsolved "
            f"({names}{more}); {workers} processes were solving at once: fewer "
            "workers (1: serial, in this process) need less memory"
        ) from None
    finally:
        if ok:
            pool.shutdown(wait=True)
        else:
            # an error or an interrupt: do not wait for bundles nobody will read. The workers
            # hold nothing worth saving, so they are killed; the pool's manager thread sees
            # them end, and shutdown waits for it. The futures are left to the pool: one
            # cancelled here would make its manager thread fail on it (InvalidStateError).
            current = list((getattr(pool, "_processes", None) or {}).values())
            for proc in {id(p): p for p in processes + current}.values():
                if proc.exitcode is None:
                    proc.kill()
                proc.join(timeout=5.0)
            # A worker killed while it wrote a result leaves part of it in the result pipe,
            # and the manager thread would wait for the rest forever: this process holds the
            # pipe's other end (seen once in 40 interrupted runs under load). With that end
            # closed too, the manager reads the end of the pipe, takes the pool as broken and
            # stops, and shutdown can wait for it.
            writer = getattr(getattr(pool, "_result_queue", None), "_writer", None)
            if writer is not None:
                writer.close()
            pool.shutdown(wait=True, cancel_futures=True)
    return out  # type: ignore[return-value]


def run_bundles(
    chis: list[str], n_workers: int, requested: int | None, state: dict, progress
) -> list:
    """``state["solve_one"](state, chi)`` for every bundle: serially, or in forked workers.

    ``n_workers`` comes from :func:`check_workers` (``requested`` is what the caller asked
    for: without fork, falling back to a serial run warns only when processes were asked for).
    Results are in the order of ``chis``; ``progress(i, n, chi)`` is called once per bundle.
    """
    ctx = None
    if n_workers > 1:
        ctx, why = fork_context()
        if ctx is None:
            level = logging.INFO if requested is None else logging.WARNING
            log.log(level, "solving %d bundles serially: %s", len(chis), why)
    if ctx is None:
        out = []
        for i, chi in enumerate(chis):
            if progress is not None:
                progress(i, len(chis), chi)
            out.append(state["solve_one"](state, chi))
        return out
    log.info("solving %d bundles in %d processes", len(chis), n_workers)
    return solve_parallel(chis, n_workers, ctx, state, progress)
