"""CHOLMOD's C interface inside cholespy's extension module: layouts, signatures, loading.

cholespy carries CHOLMOD 3.0 (SuiteSparse) in its extension and exports its C functions, but
its Python class analyses the matrix again for every factorization. Calling the C functions
directly (:mod:`descriptors.linalg.cholmod`) needs the C structs, copied here from CHOLMOD 3.0's
``cholmod_core.h``: a copied layout is only as good as the library it meets, so :func:`probe`
checks it against the defaults ``cholmod_start`` writes and refuses the library if any differs
(the factorization then goes through cholespy's class, with a warning).
"""

from __future__ import annotations

import ctypes as ct
import functools
import glob
import os
from importlib import metadata

# CHOLMOD constants (cholmod_core.h)
REAL, INT, DOUBLE = 1, 0, 0
COMPLEX = 2  # interleaved real and imaginary parts, numpy's complex128
GIVEN, AMD, METIS = 1, 2, 3
SUPERNODAL = 2
SOLVE_A = 0
NOT_POSDEF = 1


class Method(ct.Structure):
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


class Common(ct.Structure):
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
        ("method", Method * 10),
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


class Sparse(ct.Structure):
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


class Dense(ct.Structure):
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


def _bind(lib) -> None:
    c = _P(Common)
    sigs = {
        "cholmod_start": (ct.c_int, [c]),
        "cholmod_finish": (ct.c_int, [c]),
        "cholmod_analyze": (ct.c_void_p, [_P(Sparse), c]),
        "cholmod_analyze_p": (
            ct.c_void_p,
            [_P(Sparse), ct.c_void_p, ct.c_void_p, ct.c_size_t, c],
        ),
        "cholmod_factorize": (ct.c_int, [_P(Sparse), ct.c_void_p, c]),
        "cholmod_copy_factor": (ct.c_void_p, [ct.c_void_p, c]),
        "cholmod_free_factor": (ct.c_int, [_P(ct.c_void_p), c]),
        "cholmod_solve2": (
            ct.c_int,
            [
                ct.c_int,
                ct.c_void_p,
                _P(Dense),
                ct.c_void_p,
                _P(_P(Dense)),
                ct.c_void_p,
                _P(_P(Dense)),
                _P(_P(Dense)),
                c,
            ],
        ),
        "cholmod_free_dense": (ct.c_int, [_P(_P(Dense)), c]),
    }
    for name, (res, args) in sigs.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args


def layout_ok(lib) -> bool:
    """Whether ``cholmod_start`` writes its documented defaults where this module reads them."""
    c = Common()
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


@functools.cache
def probe() -> tuple[ct.CDLL | None, str | None]:
    """CHOLMOD's library inside cholespy and None, or None and why it cannot be used.

    Loaded once per process. Importing cholespy binds its BLAS calls, so a process that wants
    them on an optimized BLAS loads that first
    (:func:`descriptors.linalg.runtime.configure_process`).
    """
    try:
        import cholespy  # heavy, and it fixes CHOLMOD's BLAS: imported only when used
    except ImportError:
        return None, "cholespy is not installed"
    where = os.path.dirname(cholespy.__file__)
    paths = glob.glob(os.path.join(where, "_cholespy_core*.so"))
    if not paths:
        return None, f"cholespy {_version()} has no extension library to call CHOLMOD in"
    try:
        lib = ct.CDLL(paths[0])
        _bind(lib)
    except (OSError, AttributeError) as exc:
        return None, f"cholespy {_version()} does not export CHOLMOD's C functions ({exc})"
    if not layout_ok(lib):
        return None, (
            f"the CHOLMOD in cholespy {_version()} does not have the cholmod_common layout of "
            "CHOLMOD 3.0 that its C interface is called with"
        )
    return lib, None


def load() -> ct.CDLL | None:
    """The CHOLMOD library inside cholespy, or None if it cannot be used this way."""
    return probe()[0]


def _version() -> str:
    try:
        return metadata.version("cholespy")
    except metadata.PackageNotFoundError:
        return "(unknown version)"
