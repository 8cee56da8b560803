"""One interface to the sparse factorizations the eigensolver solves with, and their choice.

A *backend* is a module that factors a real symmetric matrix: ``factor(C, analyses)`` returns
an object whose ``solve(b)`` gives ``C⁻¹ b`` for a vector or a block, and ``NAME``,
``LIBRARY`` and ``DESCRIPTION`` say what it is; one with ``COMPLEX_NATIVE = True`` factors
complex Hermitian matrices too. :class:`Factorization` puts one to use: it factorizes a real
symmetric matrix, or a complex Hermitian one (natively, or through its real embedding,
:mod:`descriptors.linalg.hermitian`), and counts and times the solves. The backends:

- ``"cholmod"`` (:mod:`descriptors.linalg.cholmod`): CHOLMOD's C interface in cholespy's
  library, one ordering and symbolic analysis per sparsity pattern kept in :class:`Analyses`,
  complex Hermitian matrices in complex arithmetic;
- ``"cholespy"`` (:mod:`descriptors.linalg.cholespy_solver`): cholespy's class, when that C
  interface cannot be used;
- ``"superlu"`` (:mod:`descriptors.linalg.superlu`): without cholespy, for matrices CHOLMOD
  refuses as not positive definite, or when asked for.

The choice is made here, once per process (:func:`cholmod_backend`); each fallback from the
fastest backend says why, once, on the log (stderr).
"""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Callable
from typing import Protocol

import numpy as np
import scipy.sparse as sp

from descriptors.linalg import cholespy_solver, cholmod, cholmod_library, metis, superlu
from descriptors.linalg.hermitian import real_embedding
from descriptors.linalg.runtime import blas_library

log = logging.getLogger(__name__)

SPARSE_FACTORIZATIONS = ("auto", "cholmod", "superlu")


class RealFactor(Protocol):
    """A numeric factor of a real matrix."""

    def solve(self, b: np.ndarray) -> np.ndarray: ...


class Backend(Protocol):
    """A factorization backend (implemented by a module)."""

    NAME: str
    LIBRARY: str
    DESCRIPTION: str

    def factor(self, C: sp.spmatrix, analyses: Analyses | None = None) -> RealFactor: ...


class FactorizationError(RuntimeError):
    """The matrix could not be factorized as asked."""


class SingularMatrixError(FactorizationError):
    """The matrix is exactly singular (SuperLU found a zero pivot)."""


class Analyses:
    """Symbolic analyses of the sparsity patterns seen so far, for matrices factorized in turn.

    Every bundle of a mesh has the pattern of the trivial bundle, so one analysis serves all
    of them; a matrix with another pattern (a different mesh, the real embedding of a complex
    problem) gets its own. The backend is chosen when the analyses are made, in the process
    that makes them: worker processes forked from it inherit the choice (and its one warning).

    Parameters
    ----------
    factorizations : int
        How many matrices of one pattern are to be factorized (the bundles of a solve, however
        they are shared out among workers, so that the order and the numbers do not depend on
        the workers): an analysis for one factorization orders more cheaply than one that
        serves many (:class:`descriptors.linalg.cholmod.Analysis`).

    Attributes
    ----------
    backend : Backend
        What ``factorization="auto"`` uses in this process (:func:`auto_backend`).
    factorizations : int
    """

    def __init__(self, factorizations: int = 1):
        self.backend = auto_backend()
        self.factorizations = max(1, int(factorizations))
        self._known: list = []

    def __len__(self) -> int:
        return len(self._known)

    def of(self, pattern, analyse: Callable):
        """The analysis matching ``pattern``, made by ``analyse(pattern)`` on first use.

        An analysis says whether a pattern is its own with ``matches(pattern)``.
        """
        for a in self._known:
            if a.matches(pattern):
                return a
        a = analyse(pattern)
        self._known.append(a)
        return a


@functools.cache
def cholmod_backend() -> Backend | None:
    """The backend that factorizes with CHOLMOD in this process, or None without cholespy.

    Chosen once per process. It is :mod:`~descriptors.linalg.cholmod` unless CHOLMOD's C
    interface cannot be called (then cholespy's class, slower); each fallback, and a METIS
    that cannot be called directly, is said once on the log as a warning.
    """
    if not cholespy_solver.available():
        log.warning(
            "cholespy is not installed: sparse matrices are factorized with SuperLU, "
            "which is slower (install cholespy for CHOLMOD)"
        )
        return None
    lib, why = cholmod_library.probe()
    if lib is None:
        log.warning(
            "%s: factorizing with cholespy's class instead, which orders and analyses every "
            "matrix again (slower)",
            why,
        )
        return cholespy_solver
    if not metis.takes_64_bit_indices(lib):
        log.warning(
            "the METIS in cholespy's library does not take 64-bit indices: CHOLMOD orders "
            "with its own METIS call (a slower ordering)"
        )
    return cholmod


def auto_backend() -> Backend:
    """What ``factorization="auto"`` uses for a positive definite matrix in this process."""
    return cholmod_backend() or superlu


def backend_info() -> dict:
    """The active factorization backend and the BLAS CHOLMOD runs on, for provenance records.

    Returns
    -------
    dict
        ``factorization``: the name of :func:`auto_backend` (``"cholmod"``, ``"cholespy"`` or
        ``"superlu"``); ``description``: what it does; ``blas``: the path of the optimized
        BLAS CHOLMOD calls, ``"reference"`` for the reference BLAS in cholespy, None when
        CHOLMOD is not used.
    """
    backend = auto_backend()
    blas = None
    if backend.LIBRARY == "cholmod":
        blas = blas_library() or "reference"
    return {"factorization": backend.NAME, "description": backend.DESCRIPTION, "blas": blas}


class Factorization:
    """Solves with a matrix factorized once, counting the solves (columns) and their time.

    A complex Hermitian ``C`` is factorized by the backend itself when it can
    (``COMPLEX_NATIVE``), else through its real embedding; ``solve`` then takes and returns
    complex arrays.

    Parameters
    ----------
    C : sparse (n, n)
        Real symmetric or complex Hermitian.
    backend : Backend
    analyses : Analyses, optional

    Attributes
    ----------
    backend, description : str
        The backend's name and what it does.
    kind : str
        The library that factorized: ``"cholmod"`` or ``"superlu"``.
    embedded : bool
        Whether a complex ``C`` went through its real embedding.
    solves : int
    seconds, factor_seconds : float
        Time in solves, and in the factorization (with the embedding).
    """

    def __init__(self, C: sp.spmatrix, backend: Backend, analyses: Analyses | None = None):
        t0 = time.perf_counter()
        self.n = C.shape[0]
        self.solves = 0
        self.seconds = 0.0
        self.backend = backend.NAME
        self.description = backend.DESCRIPTION
        self.kind = backend.LIBRARY
        native = getattr(backend, "COMPLEX_NATIVE", False)
        self.embedded = np.iscomplexobj(C) and not native
        if self.embedded:
            C = real_embedding(C)
        self._factor = backend.factor(C, analyses)
        self.factor_seconds = time.perf_counter() - t0

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``C⁻¹ b`` for a vector or an (n, m) block."""
        t0 = time.perf_counter()
        self.solves += 1 if b.ndim == 1 else b.shape[1]
        if self.embedded:
            b = np.concatenate([b.real, b.imag])
        x = self._factor.solve(b)
        if self.embedded:
            z = np.empty(x[: self.n].shape, dtype=np.complex128)
            z.real, z.imag = x[: self.n], x[self.n :]
            x = z
        self.seconds += time.perf_counter() - t0
        return x


def factorize(
    C: sp.spmatrix, factorization: str = "auto", analyses: Analyses | None = None
) -> Factorization:
    """Factorize the shifted matrix ``C = A − σB`` of an eigenproblem.

    Parameters
    ----------
    C : sparse (n, n)
        Real symmetric or complex Hermitian.
    factorization : {"auto", "cholmod", "superlu"}
        ``"auto"``: CHOLMOD (:func:`cholmod_backend`), else SuperLU, also for a matrix
        CHOLMOD refuses as not positive definite; ``"cholmod"``: CHOLMOD or an error.
    analyses : Analyses, optional
        Kept between calls (CHOLMOD skips the analysis of a pattern seen before).

    Raises
    ------
    FactorizationError
        cholespy missing or CHOLMOD failing when ``"cholmod"`` was asked for.
    SingularMatrixError
        If SuperLU finds ``C`` exactly singular.
    """
    if factorization not in SPARSE_FACTORIZATIONS:
        raise ValueError(f"factorization must be one of {SPARSE_FACTORIZATIONS}")
    if factorization in ("auto", "cholmod"):
        backend = cholmod_backend()
        if backend is None:
            if factorization == "cholmod":
                raise FactorizationError("cholespy is not installed; use factorization='superlu'")
        else:
            try:
                return Factorization(C, backend, analyses)
            except ValueError as exc:
                if factorization == "cholmod":
                    raise FactorizationError(f"CHOLMOD failed: {exc}") from None
                log.info("CHOLMOD refused A - sigma B (%s); falling back to SuperLU", exc)
    try:
        return Factorization(C, superlu)
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        raise SingularMatrixError(str(exc)) from None
