"""Reading tetrahedral meshes (Gmsh, Medit, VTK, TetGen) through meshio, and its hardening:
every file meshio writes reads back exactly; a malformed, truncated, huge or degenerate file
gives one MeshError line, within a time limit, never a crash or a hang."""

from __future__ import annotations

import time
from pathlib import Path

import meshio
import numpy as np
import pytest

from descriptors.mesh.errors import MeshError
from descriptors.mesh.isolated import run_limited
from descriptors.mesh.solid_readers import is_solid_path, read_solid
from descriptors.mesh.solid_validate import validate_solid
from descriptors.surfaces.solids import solid_torus

ROOT = Path(__file__).resolve().parents[1]

# (file name, meshio format, binary)
FORMATS = [
    ("ascii22.msh", "gmsh22", False),
    ("binary22.msh", "gmsh22", True),
    ("ascii41.msh", "gmsh", False),
    ("binary41.msh", "gmsh", True),
    ("medit.mesh", "medit", None),
    ("ascii.vtk", "vtk", False),
    ("binary.vtk", "vtk", True),
    ("ascii.vtu", "vtu", False),
    ("binary.vtu", "vtu", True),
    ("tetgen.node", "tetgen", None),
]


def _solid():
    return solid_torus(1.0, 0.4, 6, 1)


def _write(path: Path, fmt: str, binary, V, T, triangles=None) -> Path:
    cells = [("tetra", T)] + ([("triangle", triangles)] if triangles is not None else [])
    mesh = meshio.Mesh(V, cells)
    kwargs = {} if binary is None else {"binary": binary}
    meshio.write(str(path), mesh, file_format=fmt, **kwargs)
    return path


@pytest.mark.parametrize("name, fmt, binary", FORMATS, ids=[f[0] for f in FORMATS])
def test_every_format_reads_back(tmp_path, name, fmt, binary):
    V, T = _solid()
    path = _write(tmp_path / name, fmt, binary, V, T)
    assert is_solid_path(path)
    V2, T2 = read_solid(path)
    assert V2.dtype == np.float64 and T2.dtype == np.int64
    assert T2.shape == T.shape and np.array_equal(T2, T)
    np.testing.assert_allclose(V2, V, rtol=0, atol=1e-10)  # ASCII VTU keeps 12 digits
    validate_solid(V2, T2)


def test_tetgen_pair_read_from_either_file(tmp_path):
    V, T = _solid()
    _write(tmp_path / "m.node", "tetgen", None, V, T)
    a, b = read_solid(tmp_path / "m.node"), read_solid(tmp_path / "m.ele")
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[0], b[0])


def test_triangles_and_tetrahedra_read_as_the_solid(tmp_path):
    V, T = _solid()
    tri = np.array([[0, 1, 2], [1, 2, 3]])
    V2, T2 = read_solid(_write(tmp_path / "mixed.msh", "gmsh22", False, V, T, tri))
    assert np.array_equal(T2, T)


def test_a_surface_file_is_not_a_solid(tmp_path):
    V = np.eye(3)
    path = _write_surface(tmp_path / "tri.vtk", V)
    with pytest.raises(MeshError, match="no tetrahedra"):
        read_solid(path)


def _write_surface(path: Path, V) -> Path:
    meshio.write(str(path), meshio.Mesh(V, [("triangle", np.array([[0, 1, 2]]))]))
    return path


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", "file is empty"),
        (b"# only a comment\n\n# and another\n", "no TetGen header"),
        (b"1000000000000 3 0 0\n0 0 0 0\n", "header claims"),
        (b"x y z\n", "malformed TetGen header"),
    ],
)
def test_tetgen_headers_are_checked_before_meshio(tmp_path, content, message):
    V, T = _solid()
    _write(tmp_path / "m.node", "tetgen", None, V, T)
    (tmp_path / "m.node").write_bytes(content)
    with pytest.raises(MeshError, match=message):
        read_solid(tmp_path / "m.ele")


def test_missing_and_unsupported(tmp_path):
    with pytest.raises(MeshError, match="no such file"):
        read_solid(tmp_path / "nothing.msh")
    (tmp_path / "m.ele").write_text("1 4 0\n0 0 1 2 3\n")
    with pytest.raises(MeshError, match="no such file"):
        read_solid(tmp_path / "m.ele")  # its .node is missing
    with pytest.raises(MeshError, match="unsupported format"):
        read_solid(tmp_path / "mesh.xyz")


@pytest.mark.parametrize("name, fmt, binary", FORMATS, ids=[f[0] for f in FORMATS])
def test_truncated_files_give_one_line(tmp_path, name, fmt, binary):
    V, T = _solid()
    data = _write(tmp_path / name, fmt, binary, V, T).read_bytes()
    for cut in (0.1, 0.5, 0.9):
        target = tmp_path / name
        target.write_bytes(data[: max(1, int(cut * len(data)))])
        try:
            V2, T2 = read_solid(target)
        except MeshError as exc:
            assert "\n" not in str(exc) and str(exc).startswith(str(target))
        else:  # a cut that drops only trailing sections may leave a readable mesh
            assert T2.shape[1] == 4


# --------------------------------------------------------------------------------------------
def _spin():
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 30:  # bounded, should the limit not hold
        pass


def _allocate():
    return np.ones(2**31)  # 16 GiB, touched


def _crash():
    import os
    import signal

    os.kill(os.getpid(), signal.SIGSEGV)


@pytest.mark.parametrize(
    "fn, message",
    [(_spin, "longer than 1 s"), (_allocate, "more than 0.5 GiB"), (_crash, "crashed")],
)
def test_parse_runs_under_limits(fn, message):
    """The parser's process is limited: a hang, a memory blow-up and a crash are one line."""
    with pytest.raises(MeshError, match=message):
        run_limited(fn, (), "f.msh", 2**29, 1)


@pytest.mark.parametrize("name, fmt, binary", FORMATS[:4], ids=[f[0] for f in FORMATS[:4]])
def test_huge_gmsh_counts_are_refused_before_meshio(tmp_path, name, fmt, binary):
    V, T = _solid()
    path = _write(tmp_path / name, fmt, binary, V, T)
    data = path.read_bytes()
    start = data.index(b"$Nodes") + len(b"$Nodes\n")
    if fmt == "gmsh" and binary:  # four size_t: blocks, nodes, min tag, max tag
        head = np.frombuffer(data[start : start + 32], "<u8").copy()
        head[1] = 10**9
        data = data[:start] + head.tobytes() + data[start + 32 :]
    else:
        end = data.index(b"\n", start)
        fields = data[start:end].split()
        fields[1 if fmt == "gmsh" else 0] = b"1000000000"
        data = data[:start] + b" ".join(fields) + data[end:]
    path.write_bytes(data)
    t0 = time.perf_counter()
    with pytest.raises(MeshError, match="header claims 1000000000 nodes"):
        read_solid(path)
    assert time.perf_counter() - t0 < 1.0
