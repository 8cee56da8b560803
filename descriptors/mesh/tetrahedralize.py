"""Filling a closed surface with tetrahedra: fTetWild through the ``wildmeshing`` package.

fTetWild (MPL-2.0, used unmodified as a separate package, so this MIT project stays MIT) meshes
the inside of a triangle mesh robustly, also of meshes with small defects, within a tolerance
of the surface. The package is optional: ``pip install wildmeshing``.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import tempfile

import numpy as np

from descriptors.common.machine import available_memory
from descriptors.mesh.errors import MeshError
from descriptors.mesh.isolated import run_limited

# Target edge length as a fraction of the bounding-box diagonal (fTetWild's own default)
DEFAULT_EDGE = 0.05

# Envelope: how far the boundary of the solid may be from the surface, as a fraction of the
# bounding-box diagonal
EPSILON = 2e-3

# CPU time fTetWild may take (a 100k-vertex surface takes minutes)
_SECONDS = 3600


def _fill(wildmeshing, V, F, edge, quality, iterations, threads, folder):
    """fTetWild's tetrahedra of a surface, run in ``folder``."""
    os.chdir(folder)
    with _stdout_to_stderr():
        tz = wildmeshing.Tetrahedralizer(
            stop_quality=quality,
            max_its=iterations,
            max_threads=threads,
            epsilon=EPSILON,
            edge_length_r=edge,
        )
        tz.set_log_level(6)
        tz.set_mesh(np.ascontiguousarray(V, np.float64), np.ascontiguousarray(F, np.int32))
        tz.tetrahedralize()
        VT, TT = tz.get_tet_mesh(manifold_surface=True)[:2]
    return np.asarray(VT), np.asarray(TT)


@contextlib.contextmanager
def _stdout_to_stderr():
    """fTetWild prints its progress on the process's standard output, where the JSON goes."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        # what the C and C++ libraries still buffer would be written after the restore
        ctypes.CDLL(None).fflush(None)
        os.dup2(saved, 1)
        os.close(saved)


def tetrahedralize(
    V: np.ndarray,
    F: np.ndarray,
    edge: float = DEFAULT_EDGE,
    *,
    quality: float = 40.0,
    iterations: int = 8,
    threads: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """A tetrahedral mesh of the solid a closed triangle mesh bounds.

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
        A closed surface (validated, e.g. by :func:`descriptors.mesh.validate.validate_mesh`).
    edge : float
        Target edge length as a fraction of the bounding-box diagonal.
    quality : float
        fTetWild's stopping energy: lower gives better shaped cells, in more iterations.
    iterations : int
        Largest number of optimization passes.
    threads : int
        Threads fTetWild may use.

    Returns
    -------
    V : (p, 3) float64 array
    T : (q, 4) int64 array

    Raises
    ------
    MeshError
        Without the ``wildmeshing`` package, for a non-positive ``edge``, or when the result
        has no tetrahedra.
    """
    if not edge > 0:
        raise MeshError(f"tetrahedralize edge length must be positive, got {edge}")
    try:
        import wildmeshing
    except ImportError:
        raise MeshError(
            "tetrahedralizing needs the wildmeshing package (fTetWild, MPL-2.0): "
            "pip install wildmeshing"
        ) from None
    # fTetWild writes a file of its own into the working directory: it runs in a forked
    # process (which also turns a crash into one line) working in a temporary folder
    with tempfile.TemporaryDirectory() as folder:
        out = run_limited(
            _fill,
            (wildmeshing, V, F, edge, quality, iterations, threads, folder),
            "tetrahedralize",
            available_memory() or 2**40,
            _SECONDS,
        )
    VT = np.ascontiguousarray(out[0], dtype=np.float64)
    TT = np.ascontiguousarray(out[1], dtype=np.int64)
    if TT.ndim != 2 or TT.shape[1] != 4 or len(TT) == 0:
        raise MeshError("tetrahedralizing gave no tetrahedra: is the surface closed?")
    return VT, TT
