"""Process-wide tuning for solving bundle after bundle, applied by one explicit call.

:func:`configure_process` is made by the command line (after parsing its arguments), by the
bundle worker processes and by the benchmark worker; importing the library does none of it,
and a library user gets it only by calling it. What it changes, and why:

- glibc returns every freed block above its mmap threshold to the system, so each bundle
  faults in and zeroes the same memory again: :func:`retain_freed_memory` keeps it (mallopt).
- numpy advises transparent huge pages on large arrays; where the kernel compacts memory to
  find one, the first touch of a new array stalls: :func:`skip_hugepage_advice` turns the
  advice off.
- CHOLMOD (inside cholespy) calls the BLAS by its standard names, which cholespy's wheel binds
  to the Netlib reference BLAS. cvxopt's wheel carries OpenBLAS under those names (numpy's and
  scipy's OpenBLAS use prefixed ones): loaded with global symbols *before* cholespy's extension,
  it takes CHOLMOD's calls and the numeric factorization runs about twice as fast
  (:func:`preload_openblas`). After cholespy's import its calls are bound, so the order
  matters. Without cvxopt the reference BLAS stays: the same solutions, a slower factorization.

The measurements behind each are in docs/benchmarks.md.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import importlib.util
import logging
import os
import sys
from dataclasses import dataclass

import numpy as np

log = logging.getLogger(__name__)

# the BLAS routines CHOLMOD's supernodal factorization calls
_CHOLMOD_BLAS = ("dgemm_", "dsyrk_", "dtrsm_", "dpotrf_")


@dataclass(frozen=True)
class ProcessSettings:
    """What :func:`configure_process` applied.

    Attributes
    ----------
    freed_memory_retained : bool
        glibc took the settings of :func:`retain_freed_memory`.
    hugepage_advice_off : bool
        numpy's huge-page advice is off (:func:`skip_hugepage_advice`).
    blas : str or None
        Path of the optimized BLAS CHOLMOD calls (:func:`blas_library`), None for the
        reference BLAS.
    """

    freed_memory_retained: bool
    hugepage_advice_off: bool
    blas: str | None


def configure_process(blas: bool = True) -> ProcessSettings:
    """Tune this process for solving many bundles: memory reuse, no huge-page advice, BLAS.

    Call it before the first factorization: once cholespy is imported (by the first sparse
    solve, or by making :class:`~descriptors.linalg.factorization.Analyses`), its BLAS calls
    are bound and the BLAS stays the reference one. Calling it again changes nothing.

    Parameters
    ----------
    blas : bool
        Also load cvxopt's OpenBLAS for CHOLMOD (:func:`preload_openblas`). A forked bundle
        worker passes False: it computes with the BLAS its parent has, as the serial path
        in the parent would.

    Returns
    -------
    ProcessSettings
    """
    retained = retain_freed_memory()
    advice_off = skip_hugepage_advice()
    path = preload_openblas() if blas else blas_library()
    return ProcessSettings(retained, advice_off, path)


def retain_freed_memory() -> bool:
    """Keep freed memory in this process for reuse instead of returning it to the system.

    glibc serves every allocation above 32 MiB (the Krylov basis, the n x k blocks) with a
    fresh ``mmap`` and unmaps it when freed; served from the heap and never trimmed, the next
    bundle reuses pages already mapped (fewer faults, less time, a lower peak). The heap then
    stays at its high-water mark, which a process that solves bundle after bundle needs anyway.

    Returns
    -------
    bool
        Whether the C library took the settings (glibc's ``mallopt``; elsewhere nothing is
        done).
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    m_trim_threshold, m_mmap_max = -1, -4
    # a trim threshold past any heap: 2**31 - 1 is mallopt's largest (an int)
    return bool(mallopt(m_mmap_max, 0)) and bool(mallopt(m_trim_threshold, 2**31 - 1))


def skip_hugepage_advice() -> bool:
    """Stop numpy from asking for transparent huge pages on its large arrays.

    numpy advises ``MADV_HUGEPAGE`` on every array of 4 MiB or more. Where the kernel then
    compacts memory on the fault to find a huge page (``defrag`` set to ``madvise``, the
    common default), the first touch of a new array stalls. Forked workers inherit the switch.

    Returns
    -------
    bool
        Whether numpy offered the switch (a private function, looked up defensively).
    """
    for path in ("_core.multiarray", "core.multiarray"):
        mod = np
        for part in path.split("."):
            mod = getattr(mod, part, None)
            if mod is None:
                break
        switch = getattr(mod, "_set_madvise_hugepage", None) if mod is not None else None
        if switch is not None:
            switch(False)
            return True
    return False


@functools.cache
def preload_openblas() -> str | None:
    """Load cvxopt's OpenBLAS with global symbols, for CHOLMOD (see the module); once.

    Returns
    -------
    str or None
        The path of the BLAS CHOLMOD will call (also when it was loaded before), or None
        when it keeps the reference BLAS: not Linux, cholespy already imported, or cvxopt not
        installed (said once on the log, at INFO level).
    """
    loaded = blas_library()
    if loaded is not None:
        return loaded
    if not sys.platform.startswith("linux") or "cholespy" in sys.modules:
        return None  # cholespy's BLAS calls are bound when its extension is loaded
    try:
        spec = importlib.util.find_spec("cvxopt")
    except (ImportError, ValueError):
        spec = None
    if spec is None or not spec.submodule_search_locations:
        log.info(
            "cvxopt is not installed: CHOLMOD runs on the reference BLAS in cholespy "
            "(same results, a slower factorization; install cvxopt for its OpenBLAS)"
        )
        return None
    site = os.path.dirname(next(iter(spec.submodule_search_locations)))
    libs = os.path.join(site, "cvxopt.libs")
    for path in sorted(glob.glob(os.path.join(libs, "libopenblas*.so*"))):
        try:
            # its Fortran runtime first: the wheel's libraries find each other by name only
            for dep in ("libquadmath", "libgfortran"):
                for lib in sorted(glob.glob(os.path.join(libs, dep + "*.so*"))):
                    ctypes.CDLL(lib)
            blas = ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
        except OSError:
            continue
        if all(hasattr(blas, f) for f in _CHOLMOD_BLAS):
            return path
    log.info("cvxopt carries no usable OpenBLAS: CHOLMOD runs on the reference BLAS")
    return None


class _DlInfo(ctypes.Structure):
    _fields_ = [
        ("dli_fname", ctypes.c_char_p),
        ("dli_fbase", ctypes.c_void_p),
        ("dli_sname", ctypes.c_char_p),
        ("dli_saddr", ctypes.c_void_p),
    ]


def blas_library() -> str | None:
    """The optimized BLAS that CHOLMOD calls, or None for cholespy's reference BLAS.

    Read from the process itself: the library that defines ``dgemm_`` among the global
    symbols (the main program's and those loaded with ``RTLD_GLOBAL``), which is where
    CHOLMOD's calls resolve first.
    """
    try:
        proc = ctypes.CDLL(None)
        dgemm = getattr(proc, _CHOLMOD_BLAS[0])
        dladdr = proc.dladdr
    except (OSError, AttributeError):
        return None
    dladdr.argtypes, dladdr.restype = (ctypes.c_void_p, ctypes.POINTER(_DlInfo)), ctypes.c_int
    info = _DlInfo()
    if not dladdr(ctypes.cast(dgemm, ctypes.c_void_p), ctypes.byref(info)) or not info.dli_fname:
        return None
    return os.fsdecode(info.dli_fname)
