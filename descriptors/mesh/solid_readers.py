"""Reading tetrahedral meshes: Gmsh, Medit, VTK and TetGen files through meshio.

The formats are meshio's (Gmsh ``.msh`` 2.2 and 4.1, ASCII and binary; Medit ``.mesh``; VTK
``.vtk`` and ``.vtu``; TetGen ``.node``/``.ele`` pairs); this module puts around it the guards
of the surface readers of :mod:`descriptors.mesh.readers`: the file is checked (present,
regular, not empty, small enough to parse in the available memory) before meshio sees it, so
are the counts its header declares (:mod:`descriptors.mesh.solid_headers`: meshio trusts them),
whatever meshio raises or prints becomes one :class:`~descriptors.mesh.errors.MeshError` line
naming the file, and the cells are checked against the vertex list. A file with both
triangles and tetrahedra is read as the solid (its tetrahedra); quadratic tetrahedra give their
corner vertices.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import warnings
from pathlib import Path

import numpy as np

from descriptors.common.machine import available_memory
from descriptors.mesh.errors import MeshError
from descriptors.mesh.isolated import run_limited
from descriptors.mesh.readers import display_path
from descriptors.mesh.solid_headers import (
    check_gmsh,
    check_medit,
    check_tetgen,
    check_vtk,
    check_vtu,
)

log = logging.getLogger(__name__)

SOLID_FORMATS = (".msh", ".mesh", ".vtk", ".vtu", ".node", ".ele")

_MESHIO_FORMATS = {
    ".msh": "gmsh",
    ".mesh": "medit",
    ".vtk": "vtk",
    ".vtu": "vtu",
    ".node": "tetgen",
    ".ele": "tetgen",
}

# meshio's cell types whose first four nodes are a tetrahedron's corners
_TETRAHEDRA = ("tetra", "tetra10")

# meshio parses text into lists and arrays: about this many bytes per byte of file; the parse
# runs under this budget (at least the minimum), so a compressed .vtu that expands further, or
# counts and tags no header check sees, end in a MeshError instead of exhausting the memory
_PARSE_BYTES_PER_FILE_BYTE = 16
_MIN_PARSE_MEMORY = 2 * 2**30

# CPU time the parse may take: meshio reads ASCII meshes at several MB/s
_MIN_PARSE_SECONDS = 2
_PARSE_SECONDS_PER_BYTE = 4 / 2**20

_HEADER_CHECKS = {"gmsh": check_gmsh, "medit": check_medit, "vtk": check_vtk, "vtu": check_vtu}


def is_solid_path(path: str | bytes | os.PathLike) -> bool:
    """Whether a path names a tetrahedral mesh format (by its extension)."""
    return Path(os.fsdecode(path)).suffix.lower() in SOLID_FORMATS


def _load(path: Path, name: str) -> bytes:
    """The bytes of a mesh file, after refusing what cannot be read."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise MeshError(f"{name}: no such file") from None
    except OSError as exc:
        raise MeshError(f"{name}: cannot access ({exc.strerror})") from None
    if path.is_dir():
        raise MeshError(f"{name}: is a directory, not a mesh file")
    if not path.is_file():
        raise MeshError(f"{name}: not a regular file")
    if st.st_size == 0:
        raise MeshError(f"{name}: file is empty")
    avail = available_memory()
    need = st.st_size * _PARSE_BYTES_PER_FILE_BYTE
    if avail is not None and need > avail:
        raise MeshError(
            f"{name}: {st.st_size / 2**30:.1f} GiB file needs about {need / 2**30:.0f} GiB to "
            f"parse, {avail / 2**30:.1f} GiB available"
        )
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise MeshError(f"{name}: cannot read ({exc.strerror})") from None


def _parse(path: Path, fmt: str, name: str) -> tuple[np.ndarray, np.ndarray, str]:
    """meshio's points and tetrahedra of a file, and what it printed; one MeshError otherwise."""
    import meshio  # imported by read_solid already, before the parse is forked

    chatter = io.StringIO()
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(chatter):
            warnings.simplefilter("ignore")
            with contextlib.redirect_stderr(chatter):
                mesh = meshio.read(os.fspath(path), file_format=fmt)
        V, T = _arrays(mesh, name)
    except MeshError:
        raise
    except (MemoryError, RecursionError):
        raise MeshError(f"{name}: too large to parse in the available memory") from None
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - a parser failure is the file's
        # meshio prints the reason of a failed read and exits; other failures raise
        detail = str(exc).strip().splitlines() if isinstance(exc, Exception) else []
        said = [ln.strip() for ln in chatter.getvalue().splitlines() if ln.strip()]
        why = (detail or said or [type(exc).__name__])[0][:200]
        raise MeshError(f"{name}: malformed {_label(path)} file ({why})") from None
    return V, T, " ".join(chatter.getvalue().split())


def _label(path: Path) -> str:
    return {"gmsh": "Gmsh", "medit": "Medit", "vtk": "VTK", "vtu": "VTU", "tetgen": "TetGen"}[
        _MESHIO_FORMATS[path.suffix.lower()]
    ]


def _parts(path: Path) -> list[Path]:
    """The files of a mesh: a TetGen pair's ``.node`` and ``.ele``, else the file itself."""
    if _MESHIO_FORMATS[path.suffix.lower()] == "tetgen":
        return [path.with_suffix(".node"), path.with_suffix(".ele")]
    return [path]


def _arrays(mesh, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Points and tetrahedra of a meshio mesh as float64 and int64 arrays."""
    V = np.asarray(mesh.points)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"{name}: points must be 3-D for a solid, got shape {V.shape}")
    blocks = [np.asarray(c.data) for c in mesh.cells if c.type in _TETRAHEDRA]
    if sum(len(b) for b in blocks) == 0:
        found = sorted({f"{c.type} ({len(c.data)})" for c in mesh.cells}) or ["no cells"]
        raise MeshError(f"{name}: no tetrahedra in the file (it holds {', '.join(found)})")
    others = sorted({c.type for c in mesh.cells if c.type not in _TETRAHEDRA})
    if others:
        log.info("%s: reading the tetrahedra, ignoring the %s cells", name, ", ".join(others))
    T = np.concatenate([b.reshape(len(b), -1)[:, :4] for b in blocks])
    if not np.issubdtype(T.dtype, np.integer):
        raise MeshError(f"{name}: tetrahedra must be given by integer vertex indices")
    return np.ascontiguousarray(V, dtype=np.float64), T.astype(np.int64)


def read_solid(path: str | bytes | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a tetrahedral mesh from a Gmsh, Medit, VTK or TetGen file.

    The format is taken from the extension (one of :data:`SOLID_FORMATS`); a TetGen mesh is
    the pair ``NAME.node`` and ``NAME.ele``, either of which may be given. Cells other than
    tetrahedra (boundary triangles, lines, points) are ignored. Nothing else is validated here:
    use :func:`descriptors.mesh.solid_validate.validate_solid`.

    Parameters
    ----------
    path : path-like or bytes

    Returns
    -------
    V : (n, 3) float64 array
    T : (m, 4) int64 array

    Raises
    ------
    MeshError
        Missing, empty, truncated, unsupported or malformed file, a file without tetrahedra,
        or cells indexing outside the vertex list; the one-line message names the file and
        the problem.
    """
    path = Path(os.fsdecode(path))
    name = display_path(path)
    ext = path.suffix.lower()
    if ext not in SOLID_FORMATS:
        raise MeshError(
            f"{name}: unsupported format {display_path(ext) or '(no extension)'!r}; "
            f"supported for tetrahedral meshes: {', '.join(SOLID_FORMATS)}"
        )
    fmt = _MESHIO_FORMATS[ext]
    if fmt == "tetgen":
        for part, fields in zip(_parts(path), (4, 3), strict=True):
            part_name = display_path(part)
            check_tetgen(_load(part, part_name), part_name, fields)
    else:
        _HEADER_CHECKS[fmt](_load(path, name), name)
    size = sum(p.stat().st_size for p in _parts(path))
    avail = available_memory()
    memory = max(_MIN_PARSE_MEMORY, _PARSE_BYTES_PER_FILE_BYTE * size)
    if avail is not None:
        memory = min(memory, avail)
    seconds = _MIN_PARSE_SECONDS + int(size * _PARSE_SECONDS_PER_BYTE)
    # imported here, on the first solid (the surface readers do without it), and before the
    # parse is forked, so that the forked process need not import it again
    import meshio  # noqa: F401

    V, T, said = run_limited(_parse, (path, fmt, name), name, memory, seconds)
    if said:
        log.info("%s: meshio says: %s", name, said[:500])
    bad = np.flatnonzero(((T < 0) | (T >= len(V))).any(axis=1))
    if bad.size:
        c = int(bad[0])
        raise MeshError(
            f"{name}: tetrahedron {c} indexes vertex {int(T[c][(T[c] < 0) | (T[c] >= len(V))][0])}"
            f", out of range for {len(V)} vertices ({bad.size} such tetrahedra)"
        )
    return V, np.ascontiguousarray(T)
