"""Memory checks before expensive steps: parsing a file, factorizing A − σB.

The size of CHOLMOD's factorization of an ``n × n`` FE matrix with ``nnz`` stored entries is
estimated as ``FILL_PER_NLOGN · n log2 n + BYTES_PER_NNZ · nnz`` bytes (nested-dissection fill
of a 2-D mesh graph grows like n log n; the second term is CHOLMOD's copy of the matrix and
its workspace); a complex Hermitian matrix, factorized in complex arithmetic with the same
pattern and kept supernodal, takes :data:`COMPLEX_FACTOR` times the bytes (1.51× on a 200k torus's
tangent bundle: 245 vs 163 MiB). The constants are a least-squares fit of cholespy's measured
peak-RSS increase on ten matrices (P1–P3, 10k–270k unknowns, spheres, tori and the scanned
hand.off): the estimate was within −16 % … +38 % of the measurement on every one
(docs/robustness.md), so :func:`check_memory` refuses only when the estimate times
:data:`SAFETY` exceeds ``MemAvailable`` of ``/proc/meminfo``.
"""

from __future__ import annotations

import logging

import numpy as np

from descriptors.common.machine import available_memory
from descriptors.linalg.krylov import DEFAULT_BLOCK

log = logging.getLogger(__name__)

# A relative least-squares fit of the peak-RSS increase of descriptors.linalg.cholmod.Factor (METIS
# analysis, supernodal numeric factorization converted to a simplicial factor) on 12 matrices
# of P1-P3 meshes, 10k-480k unknowns (docs/robustness.md).
FILL_PER_NLOGN = 61.2
BYTES_PER_NNZ = 22.4
# a complex supernodal factor against a real one converted to simplicial, same pattern
COMPLEX_FACTOR = 1.5
# The estimate underestimated the measured peak by up to 21 %; refuse at 1.5x to be safe.
SAFETY = 1.5


class ResourceError(ValueError):
    """A computation that will not fit in the available memory (a user error: too large)."""


def format_bytes(b: float) -> str:
    """``b`` bytes as ``"512 B"``, ``"3.4 MiB"``, ``"12.0 GiB"``."""
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if b >= size:
            return f"{b / size:.1f} {unit}"
    return f"{int(b)} B"


def estimate_factor_memory(A) -> int:
    """Estimated peak bytes of a sparse Cholesky factorization of the ``(n, n)`` matrix ``A``.

    Parameters
    ----------
    A : sparse (n, n)
        The matrix to factorize (both triangles stored, as assembled), real or complex.

    Returns
    -------
    int
        Bytes; calibrated against cholespy (CHOLMOD, its default ordering) on FE Laplacians of
        triangle meshes, accurate to about −16 % … +38 %.
    """
    n = int(A.shape[0])
    words = COMPLEX_FACTOR if np.iscomplexobj(A.data) else 1.0
    return int(words * (FILL_PER_NLOGN * n * np.log2(max(n, 2)) + BYTES_PER_NNZ * int(A.nnz)))


def estimate_solver_memory(A, k: int = 0) -> int:
    """Factorization plus the Krylov workspace and ``k`` results.

    The workspace is the larger of ARPACK's basis of ``max(2k + 1, 20)`` vectors and the
    block method's: ``2k + 6b`` vectors (blocks of ``b = 4``) in double precision and again
    in single precision (twice the bytes for a complex matrix).
    """
    n = int(A.shape[0])
    if not k:
        return estimate_factor_memory(A)
    words = 2 if np.iscomplexobj(A.data) else 1
    arpack = 8 * max(2 * k + 1, 20)
    block = 12 * (2 * k + 6 * DEFAULT_BLOCK)
    return estimate_factor_memory(A) + words * n * (max(arpack, block) + 8 * k)


def check_memory(A, available: int | None = None, k: int = 0, what: str = "A - sigma B") -> int:
    """Refuse a factorization that will not fit in memory.

    Parameters
    ----------
    A : sparse (n, n)
        Matrix about to be factorized.
    available : int, optional
        Bytes available (default: ``MemAvailable`` of ``/proc/meminfo``; no check when that
        cannot be read).
    k : int
        Eigenpairs wanted (adds the Krylov workspace).
    what : str
        Name of the matrix in the message.

    Returns
    -------
    int
        The estimate in bytes.

    Raises
    ------
    ResourceError
        When ``SAFETY ×`` the estimate exceeds ``available``.
    """
    need = estimate_solver_memory(A, k)
    avail = available_memory() if available is None else int(available)
    if avail is not None and SAFETY * need > avail:
        raise ResourceError(
            f"not enough memory: factorizing {what} ({A.shape[0]} unknowns, {A.nnz} nonzeros) "
            f"needs about {format_bytes(need)} (x{SAFETY:g} margin), "
            f"{format_bytes(avail)} available; use a lower --order or a coarser mesh"
        )
    log.debug(
        "factorization estimate %.0f MiB of %s available",
        need / 2**20,
        "?" if avail is None else f"{avail / 2**20:.0f} MiB",
    )
    return need
