"""Running a parser on an untrusted file in a forked process with memory and time limits.

A third-party parser trusts what a file declares in places no header check can reach (node
tags used as array sizes, compressed blocks, loops over declared counts): :func:`run_limited`
runs it in a child forked from this process (which shares the imported modules, so the start
costs milliseconds), under an address-space limit and a CPU-time limit, and hands back its
result or its :class:`~descriptors.mesh.errors.MeshError`. A child that runs out of memory,
exceeds its time or crashes becomes one MeshError line. Without fork (not on Windows) the parser
runs in this process.
"""

from __future__ import annotations

import os
import pickle
import selectors
import signal
import time

from descriptors.mesh.errors import MeshError


def _can_fork() -> bool:
    # with other threads running, the child holds copies of their locks: it touches none of
    # those a parse needs (it imports nothing, logs nothing and writes only to its pipe)
    return hasattr(os, "fork")


def _virtual_size() -> int | None:
    """This process's address space in bytes (Linux), or None."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def _limit(memory: int, seconds: int) -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    vm = _virtual_size()
    if vm is not None:
        _, hard = resource.getrlimit(resource.RLIMIT_AS)
        soft = vm + memory if hard == resource.RLIM_INFINITY else min(vm + memory, hard)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    _, hard = resource.getrlimit(resource.RLIMIT_CPU)
    soft = seconds if hard == resource.RLIM_INFINITY else min(seconds, hard)
    resource.setrlimit(resource.RLIMIT_CPU, (soft, hard))


def _child(fn, args, memory: int, seconds: int, w: int) -> None:
    """The forked process: run ``fn(*args)`` under the limits, send the outcome, exit."""
    code = 0
    try:
        import faulthandler

        faulthandler.disable()  # a crash is reported by the parent, in one line
        _limit(memory, seconds)
        try:
            payload = ("ok", fn(*args))
        except MeshError as exc:
            payload = ("error", str(exc))
        except MemoryError:
            payload = ("memory", None)
        data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
        view = memoryview(data)
        while view:
            view = view[os.write(w, view) :]
    except BaseException:  # noqa: BLE001 - the parent reads the exit status
        code = 3
    finally:
        os._exit(code)


def run_limited(fn, args: tuple, name: str, memory: int, seconds: int):
    """``fn(*args)`` in a forked process limited to ``memory`` more bytes and ``seconds`` of CPU.

    Parameters
    ----------
    fn : callable
        Returns a picklable result or raises MeshError.
    args : tuple
    name : str
        The file, for the messages.
    memory : int
        Address space the child may add to what it inherits.
    seconds : int
        CPU time of the child; the parent waits at most about twice as long in real time.

    Returns
    -------
    The result of ``fn``.

    Raises
    ------
    MeshError
        Raised by ``fn``, or when the child ran out of memory or time or crashed.
    """
    if not _can_fork():
        return fn(*args)
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child's coverage is not collected
        os.close(r)
        _child(fn, args, memory, seconds, w)
    os.close(w)
    chunks, timed_out = [], False
    deadline = time.monotonic() + 2 * seconds + 2
    with selectors.DefaultSelector() as sel:
        sel.register(r, selectors.EVENT_READ)
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not sel.select(left):
                timed_out = True
                os.kill(pid, signal.SIGKILL)
                break
            chunk = os.read(r, 1 << 20)
            if not chunk:
                break
            chunks.append(chunk)
    os.close(r)
    _, status = os.waitpid(pid, 0)
    if timed_out or (os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGXCPU):
        raise MeshError(f"{name}: reading it took longer than {seconds} s of CPU time")
    if os.WIFSIGNALED(status):
        sig = signal.Signals(os.WTERMSIG(status)).name
        raise MeshError(f"{name}: the reader crashed on this file ({sig})")
    if os.WEXITSTATUS(status) != 0 or not chunks:
        raise MeshError(f"{name}: the reader failed on this file (exit status "
                        f"{os.WEXITSTATUS(status)})")  # fmt: skip
    kind, value = pickle.loads(b"".join(chunks))
    if kind == "error":
        raise MeshError(value)
    if kind == "memory":
        raise MeshError(f"{name}: reading it needs more than {memory / 2**30:.1f} GiB of memory")
    return value
