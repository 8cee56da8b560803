"""CHOLMOD through its C interface, with one symbolic analysis shared by many factorizations.

cholespy carries CHOLMOD (SuiteSparse, CHOLMOD 3.0) in its extension module and exports its C
functions, but its Python class analyzes the matrix again for every factorization: a METIS
ordering and a simplicial numeric factorization, 0.72 s on the 89k genus-2 mesh. All bundles of
a mesh share one sparsity pattern, so this module calls CHOLMOD directly (ctypes) with:

- one analysis per pattern: METIS ordering and supernodal symbolic factorization (0.45 s at
  89k), reused by every factorization with that pattern (:class:`Analysis`). METIS is
  called directly, with one refinement iteration per level instead of ten: 13 % faster on
  the 100k sphere (0.48 vs 0.55 s) for 0.6 % more fill (:func:`metis_order`);
- per matrix, a supernodal numeric factorization converted to a simplicial LL' factor with
  the zeros of relaxed amalgamation removed (0.16 s at 89k, 0.26 s with the reference BLAS;
  see below): supernodal because it runs in dense blocks, simplicial afterwards because
  CHOLMOD solves a few right-hand sides faster with a simplicial factor (the supernodal solve
  works through the BLAS on small blocks; per column in blocks of 4, measured 3.9 vs 10 ms
  with the reference BLAS, 4.6 vs 7.9 ms with OpenBLAS on the 100k sphere).

The supernodal numeric factorization runs in CHOLMOD's calls to the BLAS (``dgemm_``,
``dsyrk_``, ``dtrsm_``, ``dpotrf_``), which cholespy's wheel binds to the Netlib reference
BLAS it carries. cvxopt's wheel carries OpenBLAS under those standard names (numpy's and
scipy's OpenBLAS use prefixed names that CHOLMOD cannot find): loaded for the whole process
before cholespy's extension, it takes those calls, and the numeric factorization of the 100k
sphere went from 0.42 to 0.20 s (one thread; 1.03 GFlop, measured). Without cvxopt, or when
cholespy was imported first, the reference BLAS stays (:func:`blas_library` tells which).

The ``cholmod_common`` layout is that of CHOLMOD 3.0; :func:`load` checks it against the
defaults ``cholmod_start`` writes and gives up (callers then use cholespy's class) if any
differs.
"""

from __future__ import annotations

import ctypes as ct
import glob
import importlib.util
import os
import sys

import numpy as np
import scipy.sparse as sp

# CHOLMOD constants (cholmod_core.h)
_REAL, _INT, _DOUBLE = 1, 0, 0
_GIVEN, _METIS = 1, 3
_SUPERNODAL = 2
_SOLVE_A = 0
_NOT_POSDEF = 1


class _Method(ct.Structure):
    _fields_ = [
        ("lnz", ct.c_double),
        ("fl", ct.c_double),
        ("prune_dense", ct.c_double),
        ("prune_dense2", ct.c_double),
        ("nd_oksep", ct.c_double),
        ("other_1", ct.c_double * 4),
        ("nd_small", ct.c_size_t),
        ("other_2", ct.c_size_t * 4),
        ("aggressive", ct.c_int),
        ("order_for_lu", ct.c_int),
        ("nd_compress", ct.c_int),
        ("nd_camd", ct.c_int),
        ("nd_components", ct.c_int),
        ("ordering", ct.c_int),
        ("other_3", ct.c_size_t * 4),
    ]


class _Common(ct.Structure):
    # the leading fields of cholmod_common (CHOLMOD 3.0), then room for the rest
    _fields_ = [
        ("dbound", ct.c_double),
        ("grow0", ct.c_double),
        ("grow1", ct.c_double),
        ("grow2", ct.c_size_t),
        ("maxrank", ct.c_size_t),
        ("supernodal_switch", ct.c_double),
        ("supernodal", ct.c_int),
        ("final_asis", ct.c_int),
        ("final_super", ct.c_int),
        ("final_ll", ct.c_int),
        ("final_pack", ct.c_int),
        ("final_monotonic", ct.c_int),
        ("final_resymbol", ct.c_int),
        ("zrelax", ct.c_double * 3),
        ("nrelax", ct.c_size_t * 3),
        ("prefer_zomplex", ct.c_int),
        ("prefer_upper", ct.c_int),
        ("quick_return_if_not_posdef", ct.c_int),
        ("prefer_binary", ct.c_int),
        ("print", ct.c_int),
        ("precise", ct.c_int),
        ("try_catch", ct.c_int),
        ("error_handler", ct.c_void_p),
        ("nmethods", ct.c_int),
        ("current", ct.c_int),
        ("selected", ct.c_int),
        ("method", _Method * 10),
        ("postorder", ct.c_int),
        ("default_nesdis", ct.c_int),
        ("metis_memory", ct.c_double),
        ("metis_dswitch", ct.c_double),
        ("metis_nswitch", ct.c_size_t),
        ("nrow", ct.c_size_t),
        ("mark", ct.c_long),
        ("iworksize", ct.c_size_t),
        ("xworksize", ct.c_size_t),
        ("Flag", ct.c_void_p),
        ("Head", ct.c_void_p),
        ("Xwork", ct.c_void_p),
        ("Iwork", ct.c_void_p),
        ("itype", ct.c_int),
        ("dtype", ct.c_int),
        ("no_workspace_reallocate", ct.c_int),
        ("status", ct.c_int),
        ("fl", ct.c_double),
        ("lnz", ct.c_double),
        ("anz", ct.c_double),
        ("_rest", ct.c_char * 16384),
    ]


class _Sparse(ct.Structure):
    _fields_ = [
        ("nrow", ct.c_size_t),
        ("ncol", ct.c_size_t),
        ("nzmax", ct.c_size_t),
        ("p", ct.c_void_p),
        ("i", ct.c_void_p),
        ("nz", ct.c_void_p),
        ("x", ct.c_void_p),
        ("z", ct.c_void_p),
        ("stype", ct.c_int),
        ("itype", ct.c_int),
        ("xtype", ct.c_int),
        ("dtype", ct.c_int),
        ("sorted", ct.c_int),
        ("packed", ct.c_int),
    ]


class _Dense(ct.Structure):
    _fields_ = [
        ("nrow", ct.c_size_t),
        ("ncol", ct.c_size_t),
        ("nzmax", ct.c_size_t),
        ("d", ct.c_size_t),
        ("x", ct.c_void_p),
        ("z", ct.c_void_p),
        ("xtype", ct.c_int),
        ("dtype", ct.c_int),
    ]


_P = ct.POINTER
# METIS 5 options (metis.h): their count and the index of the refinement iterations. One
# iteration instead of METIS' default ten: the ordering takes 0.48 instead of 0.55 s on the
# 100k sphere and its factor has 0.6 % more entries (4.695M vs 4.668M; 4.83M with the
# balance also relaxed, which is no longer worth it), measured.
_METIS_NOPTIONS, _METIS_NITER = 40, 6
_METIS_ITERATIONS = 1
_LIB: list = []  # the loaded library, or None once loading failed (at most one element)
_BLAS: list = []  # the optimized BLAS loaded for CHOLMOD (its path), or None (at most one)


def _bind(lib) -> None:
    c = _P(_Common)
    sigs = {
        "cholmod_start": (ct.c_int, [c]),
        "cholmod_finish": (ct.c_int, [c]),
        "cholmod_analyze": (ct.c_void_p, [_P(_Sparse), c]),
        "cholmod_factorize": (ct.c_int, [_P(_Sparse), ct.c_void_p, c]),
        "cholmod_copy_factor": (ct.c_void_p, [ct.c_void_p, c]),
        "cholmod_free_factor": (ct.c_int, [_P(ct.c_void_p), c]),
        "cholmod_solve2": (
            ct.c_int,
            [
                ct.c_int,
                ct.c_void_p,
                _P(_Dense),
                ct.c_void_p,
                _P(_P(_Dense)),
                ct.c_void_p,
                _P(_P(_Dense)),
                _P(_P(_Dense)),
                c,
            ],
        ),
        "cholmod_free_dense": (ct.c_int, [_P(_P(_Dense)), c]),
    }
    for name, (res, args) in sigs.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args
    lib.cholmod_analyze_p.restype = ct.c_void_p
    lib.cholmod_analyze_p.argtypes = [_P(_Sparse), ct.c_void_p, ct.c_void_p, ct.c_size_t, c]
    lib.metis_ok = _metis_ok(lib)


def _node_nd(lib, xadj: np.ndarray, adjncy: np.ndarray, options: np.ndarray) -> np.ndarray | None:
    """``METIS_NodeND`` on a graph in 64-bit CSR form; the elimination order (CHOLMOD's Perm)."""
    n = xadj.size - 1
    nv = np.array([n], dtype=np.int64)
    # METIS' first output ("perm") lists the vertices in elimination order: CHOLMOD's Perm
    order, inverse = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    ok = lib.METIS_NodeND(
        *(a.ctypes.data_as(ct.c_void_p) for a in (nv, xadj, adjncy)), None,
        *(a.ctypes.data_as(ct.c_void_p) for a in (options, order, inverse)),
    )  # fmt: skip
    return order if ok == 1 else None


def _metis_ok(lib) -> bool:
    """Whether the library's METIS takes 64-bit indices (SuiteSparse builds it so): a path."""
    if not hasattr(lib, "METIS_NodeND"):
        return False
    lib.METIS_NodeND.restype = ct.c_int
    xadj = np.array([0, 1, 3, 5, 7, 8], dtype=np.int64)
    adjncy = np.array([1, 0, 2, 1, 3, 2, 4, 3], dtype=np.int64)
    order = _node_nd(lib, xadj, adjncy, np.full(_METIS_NOPTIONS, -1, dtype=np.int64))
    return order is not None and np.array_equal(np.sort(order), np.arange(5))


def metis_order(low: Lower, lib=None) -> np.ndarray | None:
    """METIS nested dissection of the graph of a :class:`Lower` pattern, as CHOLMOD's Perm.

    ``None`` when the library's METIS cannot be called this way (CHOLMOD then orders).
    """
    lib = lib or load()
    if lib is None or not getattr(lib, "metis_ok", False) or low.n < 3:
        return None
    n, indptr, rows = low.n, low.indptr, low.indices
    cols = np.repeat(np.arange(n, dtype=np.int32), np.diff(indptr))
    strict = rows != cols
    r = rows[strict]  # the strict lower triangle, column by column
    below = np.bincount(cols[strict], minlength=n)
    lower = sp.csc_matrix(
        (np.ones(r.size, dtype=np.int8), r, np.concatenate([[0], np.cumsum(below)])), shape=(n, n)
    ).tocsr()
    above = np.diff(lower.indptr)
    # row i of the graph: its neighbours above the diagonal (row i of the strict lower
    # triangle), then those below it (column i)
    xadj = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(above + below, out=xadj[1:])
    adjncy = np.empty(xadj[-1], dtype=np.int64)
    pos = np.repeat(xadj[:-1] - lower.indptr[:-1], above) + np.arange(lower.indices.size)
    adjncy[pos] = lower.indices
    col_start = np.concatenate([[0], np.cumsum(below)[:-1]])
    pos = np.repeat(xadj[:-1] + above - col_start, below) + np.arange(r.size)
    adjncy[pos] = r
    options = np.full(_METIS_NOPTIONS, -1, dtype=np.int64)
    options[_METIS_NITER] = _METIS_ITERATIONS
    return _node_nd(lib, xadj, adjncy, options)


def _layout_ok(lib) -> bool:
    """Whether ``cholmod_start`` writes its documented defaults where this module reads them."""
    c = _Common()
    if not lib.cholmod_start(ct.byref(c)):
        return False
    try:
        got = (
            c.grow0, c.grow1, c.grow2, c.maxrank, c.supernodal_switch, c.supernodal,
            c.final_asis, c.final_super, c.final_ll, c.final_pack, c.final_monotonic,
            tuple(c.zrelax), tuple(c.nrelax), c.prefer_upper, c.print, c.nmethods,
            c.method[0].ordering, c.method[1].ordering, c.method[2].ordering,
            c.method[0].nd_small, c.postorder, c.status,
        )  # fmt: skip
        want = (
            1.2, 1.2, 5, 8, 40.0, 1, 1, 1, 0, 1, 1, (0.8, 0.1, 0.05), (4, 16, 48), 1, 3, 0,
            1, 2, 3, 200, 1, 0,
        )  # fmt: skip
        return got == want
    finally:
        lib.cholmod_finish(ct.byref(c))


def _optimized_blas() -> str | None:
    """Load cvxopt's OpenBLAS for the whole process (see the module); its path, or None."""
    if not sys.platform.startswith("linux") or "cholespy" in sys.modules:
        return None  # cholespy's BLAS calls are bound when its extension is loaded
    try:
        spec = importlib.util.find_spec("cvxopt")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    libs = os.path.join(os.path.dirname(next(iter(spec.submodule_search_locations))), "cvxopt.libs")
    for path in sorted(glob.glob(os.path.join(libs, "libopenblas*.so*"))):
        try:
            # its Fortran runtime first: the wheel's libraries find each other by name only
            for dep in ("libquadmath", "libgfortran"):
                for lib in sorted(glob.glob(os.path.join(libs, dep + "*.so*"))):
                    ct.CDLL(lib)
            blas = ct.CDLL(path, mode=ct.RTLD_GLOBAL)
        except OSError:
            continue
        if all(hasattr(blas, f) for f in ("dgemm_", "dsyrk_", "dtrsm_", "dpotrf_")):
            return path
    return None


def blas_library() -> str | None:
    """The optimized BLAS that CHOLMOD calls, or ``None`` for cholespy's reference BLAS."""
    load()  # the BLAS is looked for first, whether or not the C interface is usable
    return _BLAS[0]


def load():
    """The CHOLMOD library inside cholespy, or ``None`` if it cannot be used this way."""
    if not _LIB:
        lib = None
        if not _BLAS:
            _BLAS.append(_optimized_blas())
        try:
            import cholespy

            where = os.path.dirname(cholespy.__file__)
            paths = glob.glob(os.path.join(where, "_cholespy_core*.so"))
            if paths:
                lib = ct.CDLL(paths[0])
                _bind(lib)
                if not _layout_ok(lib):
                    lib = None
        except (ImportError, OSError, AttributeError):
            lib = None
        _LIB.append(lib)
    return _LIB[0]


class _Session:
    """A ``cholmod_common`` of its own: CHOLMOD keeps workspace in it between calls."""

    def __init__(self, lib):
        self.lib = lib
        self.c = _Common()
        lib.cholmod_start(ct.byref(self.c))
        c = self.c
        c.print = 0  # errors are read from status, not printed
        c.nmethods = 1
        c.method[0].ordering = _METIS
        c.supernodal = _SUPERNODAL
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

    Made once per matrix and handed to :class:`Analyses`, :class:`Analysis` and
    :class:`Factor`, which all accept it in place of the matrix.

    Parameters
    ----------
    C : sparse (n, n)
    """

    def __init__(self, C: sp.spmatrix):
        L = sp.tril(C, format="csc")
        L.sort_indices()
        self.n = L.shape[0]
        self.shape = L.shape
        self.indptr = np.ascontiguousarray(L.indptr, dtype=np.int32)
        self.indices = np.ascontiguousarray(L.indices, dtype=np.int32)
        self.data = np.ascontiguousarray(L.data, dtype=np.float64)
        n = self.n
        p, i, x = (a.ctypes.data for a in (self.indptr, self.indices, self.data))
        # points into the arrays above, which live as long as this object
        self.sparse = _Sparse(n, n, L.nnz, p, i, None, x, None, -1, _INT, _REAL, _DOUBLE, 1, 1)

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
        From :func:`load` (loaded when not given).

    Raises
    ------
    ImportError
        If CHOLMOD cannot be used through this module.
    ValueError
        If CHOLMOD refuses the matrix.
    """

    def __init__(self, C: sp.spmatrix, lib=None):
        lib = lib or load()
        if lib is None:
            raise ImportError("CHOLMOD is not usable through cholespy's library")
        self.lib = lib
        self.session = _Session(lib)
        self.pattern = _as_lower(C)
        order = metis_order(self.pattern, lib)
        c = ct.byref(self.session.c)
        if order is None:
            self.symbolic = lib.cholmod_analyze(ct.byref(self.pattern.sparse), c)
        else:
            self.session.c.method[0].ordering = _GIVEN  # postordered, as CHOLMOD's own METIS
            perm = order.astype(np.int32)
            self.symbolic = lib.cholmod_analyze_p(
                ct.byref(self.pattern.sparse), perm.ctypes.data_as(ct.c_void_p), None, 0, c
            )
        if not self.symbolic or self.session.c.status < 0:
            raise ValueError(f"CHOLMOD analysis failed (status {self.session.c.status})")
        self.lnz = float(self.session.c.lnz)

    def matches(self, C) -> bool:
        """Whether the lower triangle of ``C`` (sparse or :class:`Lower`) has this pattern."""
        return self.pattern.same_pattern(_as_lower(C))

    def __del__(self):
        lib, session = getattr(self, "lib", None), getattr(self, "session", None)
        if lib is not None and session is not None and session.c is not None:
            if getattr(self, "symbolic", None):
                p = ct.c_void_p(self.symbolic)
                lib.cholmod_free_factor(ct.byref(p), ct.byref(session.c))
                self.symbolic = None
            session.close()


class Analyses:
    """The analyses of the patterns seen so far, for matrices factorized one after another.

    Every bundle of a mesh has the pattern of the trivial bundle, so one analysis serves
    all of them; a matrix with another pattern (a different mesh, the real embedding of a
    complex problem) gets its own.
    """

    def __init__(self):
        self._known: list[Analysis] = []

    def __len__(self) -> int:
        return len(self._known)

    def of(self, C) -> Analysis:
        """The analysis of the pattern of ``C`` (sparse or :class:`Lower`), made on first use."""
        low = _as_lower(C)
        for a in self._known:
            if a.matches(low):
                return a
        a = Analysis(low)
        self._known.append(a)
        return a


class Factor:
    """Numeric Cholesky factor of a symmetric positive definite matrix.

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
        c = ct.byref(self.session.c)
        self.factor = lib.cholmod_copy_factor(analysis.symbolic, c)
        if not self.factor:
            raise ValueError("CHOLMOD could not copy the symbolic factor (out of memory?)")
        lib.cholmod_factorize(ct.byref(low.sparse), self.factor, c)
        status = self.session.c.status
        if status == _NOT_POSDEF:
            raise ValueError("Matrix is not positive definite")
        if status < 0:
            raise ValueError(f"CHOLMOD factorization failed (status {status})")
        self._X, self._Y, self._E = _P(_Dense)(), _P(_Dense)(), _P(_Dense)()

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``C⁻¹ b`` for a vector or an (n, m) block (returned C-ordered)."""
        one = b.ndim == 1
        Bf = np.asfortranarray(b.reshape(self.n, -1), dtype=np.float64)
        m = Bf.shape[1]
        B = _Dense(self.n, m, self.n * m, self.n, Bf.ctypes.data, None, _REAL, _DOUBLE)
        c = ct.byref(self.session.c)
        ok = self.lib.cholmod_solve2(
            _SOLVE_A, self.factor, ct.byref(B), None, ct.byref(self._X), None,
            ct.byref(self._Y), ct.byref(self._E), c,
        )  # fmt: skip
        if not ok:
            raise RuntimeError(f"CHOLMOD solve failed (status {self.session.c.status})")
        X = np.ctypeslib.as_array(ct.cast(self._X.contents.x, _P(ct.c_double)), shape=(m, self.n))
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
