"""CHOLMOD through its C interface, with one symbolic analysis shared by many factorizations.

The factorization backend ``"cholmod"`` (:mod:`descriptors.linalg.factorization`). cholespy's
own class orders and analyses the matrix again for every factorization; all bundles of a mesh
share one sparsity pattern, so this module calls CHOLMOD directly (ctypes, through
:mod:`descriptors.linalg.cholmod_library`, whose layout check guards the calls) with:

- one analysis per pattern (:class:`Analysis`): a fill-reducing ordering (CHOLMOD's AMD or
  METIS nested dissection, :func:`descriptors.linalg.metis.metis_order`, chosen by how many
  matrices the analysis serves and by AMD's fill) and a supernodal symbolic factorization,
  reused by every factorization with that pattern;
- per matrix (:class:`Factor`), a supernodal numeric factorization, which runs in dense
  blocks through the BLAS. A real factor is converted to a simplicial LL' factor with the
  zeros of relaxed amalgamation removed: CHOLMOD solves a few real right-hand sides faster
  with a simplicial factor than with a supernodal one, whose solve works through the BLAS on
  small blocks. A complex Hermitian matrix is factorized as it is, in complex arithmetic, and
  kept supernodal: its complex simplicial solve is the slow one, while the supernodal solve
  runs in complex BLAS and beats the real embedding of twice the size, whose factor holds
  twice the numbers (docs/benchmarks.md).

The BLAS that CHOLMOD's calls reach depends on what was loaded before cholespy
(:mod:`descriptors.linalg.runtime`). Measurements: docs/benchmarks.md.
"""

from __future__ import annotations

import ctypes as ct

import numpy as np
import scipy.sparse as sp

from descriptors.linalg.cholmod_library import (
    AMD,
    COMPLEX,
    DOUBLE,
    GIVEN,
    INT,
    METIS,
    NOT_POSDEF,
    REAL,
    SOLVE_A,
    SUPERNODAL,
    Common,
    Dense,
    Sparse,
    load,
)
from descriptors.linalg.metis import metis_order

NAME = "cholmod"
LIBRARY = "cholmod"
DESCRIPTION = (
    "CHOLMOD (in cholespy) through its C interface: AMD or METIS ordering and symbolic analysis "
    "once per sparsity pattern, supernodal numeric factorization, simplicial solves "
    "(supernodal for complex Hermitian matrices)"
)

# the backend factorizes complex Hermitian matrices itself (no real embedding)
COMPLEX_NATIVE = True

# The order of a real pattern factorized once (one bundle: classic Shape-DNA, what index pays
# per shape) is AMD's: METIS costs four to eight times AMD's order and, with CHOLMOD on the
# optimized BLAS, saves less than that in the factorization and some fifty block solves:
# ordering, factorization and solves with AMD 0.65-1.00x METIS' on surfaces from 10k to 640k
# vertices (P1, P2, P3) -- unless AMD's factor holds more than AMD_FILL_PER_LEVEL x log2(n)
# entries per entry of the lower triangle: 0.53-0.98 on those surfaces (1.06 on the 640k
# kitten, a tie), 0.37 on the P2 handlebody (AMD 0.65x), 1.7-3.1 on solid tori, where METIS
# is 1.10-1.32x faster (a 3-D graph's nested dissection gains more). An analysis that serves
# several factorizations (the bundles of a solve) pays METIS' order once for its smaller
# fill in every factor and solve, and a complex factor's arithmetic is four times the work
# on the same fill: both get METIS.
# docs/benchmarks.md, "Fill-reducing order by size".
AMD_FILL_PER_LEVEL = 1.0

_P = ct.POINTER


class _Session:
    """A ``cholmod_common`` of its own: CHOLMOD keeps workspace in it between calls."""

    def __init__(self, lib):
        self.lib = lib
        self.c = Common()
        lib.cholmod_start(ct.byref(self.c))
        c = self.c
        c.print = 0  # errors are read from status, not printed
        c.nmethods = 1
        c.method[0].ordering = METIS
        c.supernodal = SUPERNODAL
        c.final_asis = 0
        c.final_super = 0
        c.final_ll = 1
        c.final_resymbol = 1

    def close(self) -> None:
        if self.c is not None:
            self.lib.cholmod_finish(ct.byref(self.c))
            self.c = None


class Lower:
    """The lower triangle of a symmetric sparse matrix as CHOLMOD reads it (CSC, sorted).

    Made once per matrix and handed to :class:`Analysis` and :class:`Factor`, which accept it
    in place of the matrix.

    Parameters
    ----------
    C : sparse (n, n)
        Real symmetric or complex Hermitian.
    """

    def __init__(self, C: sp.spmatrix):
        L = sp.tril(C, format="csc")
        L.sort_indices()
        self.n = L.shape[0]
        self.shape = L.shape
        self.complex = np.iscomplexobj(L.data)
        self.indptr = np.ascontiguousarray(L.indptr, dtype=np.int32)
        self.indices = np.ascontiguousarray(L.indices, dtype=np.int32)
        dtype = np.complex128 if self.complex else np.float64
        self.data = np.ascontiguousarray(L.data, dtype=dtype)
        n = self.n
        p, i, x = (a.ctypes.data for a in (self.indptr, self.indices, self.data))
        xtype = COMPLEX if self.complex else REAL
        # points into the arrays above, which live as long as this object
        self.sparse = Sparse(n, n, L.nnz, p, i, None, x, None, -1, INT, xtype, DOUBLE, 1, 1)

    def same_pattern(self, other: Lower) -> bool:
        return np.array_equal(self.indptr, other.indptr) and np.array_equal(
            self.indices, other.indices
        )


def _as_lower(C) -> Lower:
    return C if isinstance(C, Lower) else Lower(C)


class Analysis:
    """Fill-reducing ordering and symbolic factorization of one sparsity pattern.

    Parameters
    ----------
    C : sparse (n, n) or Lower
        Symmetric; its lower triangle's pattern is analyzed.
    lib : optional
        From :func:`descriptors.linalg.cholmod_library.load` (loaded when not given).
    ordering : {None, "amd", "metis"}
        Fill-reducing ordering. None chooses AMD for a real pattern factorized once, then
        METIS when AMD's fill is that of a 3-D graph (:data:`AMD_FILL_PER_LEVEL`); METIS for
        several ``factorizations`` and for a complex pattern.
    factorizations : int
        How many matrices of this pattern are to be factorized (the bundles of a solve), for
        the choice of ``ordering``.

    Raises
    ------
    ImportError
        If CHOLMOD cannot be used through this module.
    ValueError
        If CHOLMOD refuses the matrix, or for an unknown ``ordering``.
    """

    def __init__(
        self, C: sp.spmatrix, lib=None, ordering: str | None = None, factorizations: int = 1
    ):
        if ordering not in (None, "amd", "metis"):
            raise ValueError(f"ordering must be None, 'amd' or 'metis', got {ordering!r}")
        lib = lib or load()
        if lib is None:
            raise ImportError("CHOLMOD is not usable through cholespy's library")
        self.lib = lib
        self.session = _Session(lib)
        self.pattern = _as_lower(C)
        low = self.pattern
        chosen = ordering is None
        if chosen:
            ordering = "amd" if factorizations <= 1 and not low.complex else "metis"
        self.symbolic = None
        self._analyse(ordering)
        limit = AMD_FILL_PER_LEVEL * np.log2(max(low.n, 2)) * low.indptr[-1]
        if chosen and ordering == "amd" and self.lnz > limit:
            # a solid's graph: nested dissection's smaller fill is worth its time
            self._free_symbolic()
            self._analyse("metis")

    def _analyse(self, ordering: str) -> None:
        """The symbolic factor with this ordering."""
        low, lib = self.pattern, self.lib
        self.ordering = ordering
        order = None
        if ordering == "amd":
            self.session.c.method[0].ordering = AMD
        else:
            self.session.c.method[0].ordering = METIS
            order = metis_order(low.n, low.indptr, low.indices, lib)
        c = ct.byref(self.session.c)
        if order is None:
            self.symbolic = lib.cholmod_analyze(ct.byref(low.sparse), c)
        else:
            self.session.c.method[0].ordering = GIVEN  # postordered, as CHOLMOD's own METIS
            perm = order.astype(np.int32)
            self.symbolic = lib.cholmod_analyze_p(
                ct.byref(low.sparse), perm.ctypes.data_as(ct.c_void_p), None, 0, c
            )
        if not self.symbolic or self.session.c.status < 0:
            raise ValueError(f"CHOLMOD analysis failed (status {self.session.c.status})")
        self.lnz = float(self.session.c.lnz)

    def _free_symbolic(self) -> None:
        if self.symbolic:
            p = ct.c_void_p(self.symbolic)
            self.lib.cholmod_free_factor(ct.byref(p), ct.byref(self.session.c))
            self.symbolic = None

    def matches(self, C) -> bool:
        """Whether the lower triangle of ``C`` (sparse or :class:`Lower`) has this pattern."""
        return self.pattern.same_pattern(_as_lower(C))

    def __del__(self):
        lib, session = getattr(self, "lib", None), getattr(self, "session", None)
        if lib is not None and session is not None and session.c is not None:
            if getattr(self, "symbolic", None):
                self._free_symbolic()
            session.close()


class Factor:
    """Numeric Cholesky factor of a real symmetric or complex Hermitian positive definite matrix.

    Parameters
    ----------
    C : sparse (n, n) or Lower
    analysis : Analysis, optional
        Of ``C``'s pattern (made here when not given).

    Raises
    ------
    ImportError
        If CHOLMOD cannot be used through this module.
    ValueError
        If ``C`` is not positive definite or CHOLMOD fails.
    """

    def __init__(self, C, analysis: Analysis | None = None):
        low = _as_lower(C)
        if analysis is None:
            analysis = Analysis(low)
        self.analysis = analysis  # keeps the library and the symbolic factor alive
        self.lib = lib = analysis.lib
        self.session = _Session(lib)
        self.n = low.n
        self.complex = low.complex
        if self.complex:  # stays supernodal (module docstring)
            self.session.c.final_super = 1
            self.session.c.final_resymbol = 0
        c = ct.byref(self.session.c)
        self.factor = lib.cholmod_copy_factor(analysis.symbolic, c)
        if not self.factor:
            raise ValueError("CHOLMOD could not copy the symbolic factor (out of memory?)")
        lib.cholmod_factorize(ct.byref(low.sparse), self.factor, c)
        status = self.session.c.status
        if status == NOT_POSDEF:
            raise ValueError("Matrix is not positive definite")
        if status < 0:
            raise ValueError(f"CHOLMOD factorization failed (status {status})")
        self._X, self._Y, self._E = _P(Dense)(), _P(Dense)(), _P(Dense)()

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``C⁻¹ b`` for a vector or an (n, m) block (returned C-ordered; complex for a complex
        factor)."""
        one = b.ndim == 1
        dtype = np.complex128 if self.complex else np.float64
        Bf = np.asfortranarray(b.reshape(self.n, -1), dtype=dtype)
        m = Bf.shape[1]
        xtype = COMPLEX if self.complex else REAL
        B = Dense(self.n, m, self.n * m, self.n, Bf.ctypes.data, None, xtype, DOUBLE)
        c = ct.byref(self.session.c)
        ok = self.lib.cholmod_solve2(
            SOLVE_A, self.factor, ct.byref(B), None, ct.byref(self._X), None,
            ct.byref(self._Y), ct.byref(self._E), c,
        )  # fmt: skip
        if not ok:
            raise RuntimeError(f"CHOLMOD solve failed (status {self.session.c.status})")
        parts = 2 if self.complex else 1
        X = np.ctypeslib.as_array(
            ct.cast(self._X.contents.x, _P(ct.c_double)), shape=(m, self.n * parts)
        ).view(dtype)
        return X[0].copy() if one else np.ascontiguousarray(X.T)

    def __del__(self):
        lib, session = getattr(self, "lib", None), getattr(self, "session", None)
        if lib is None or session is None or session.c is None:
            return
        c = ct.byref(session.c)
        for name in ("_X", "_Y", "_E"):
            d = getattr(self, name, None)
            if d:
                lib.cholmod_free_dense(ct.byref(d), c)
        if getattr(self, "factor", None):
            p = ct.c_void_p(self.factor)
            lib.cholmod_free_factor(ct.byref(p), c)
            self.factor = None
        session.close()


def factor(C: sp.spmatrix, analyses=None) -> Factor:
    """The numeric factor of a positive definite ``C`` (the backend's entry).

    Parameters
    ----------
    C : sparse (n, n)
        Real symmetric or complex Hermitian.
    analyses : descriptors.linalg.factorization.Analyses, optional
        Analyses kept between calls: a pattern seen before skips ordering and analysis.

    Raises
    ------
    ImportError, ValueError
        As :class:`Factor`.
    """
    low = Lower(C)  # one lower triangle for the pattern check and the factor
    if analyses is None:
        return Factor(low)
    uses = analyses.factorizations
    return Factor(low, analyses.of(low, lambda p: Analysis(p, factorizations=uses)))
