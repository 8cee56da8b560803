"""Header checks of tetrahedral mesh files, before meshio reads them.

meshio trusts the counts a file declares: a Gmsh 2.2 binary file claiming 10^9 nodes makes it
compare the few it read with a list of 10^9 tags (minutes, gigabytes), a Medit keyword it skips
with a count of 10^12 makes it read that many lines past the end of the file, a VTK structured
grid of huge dimensions makes it fill arrays of that size, and a TetGen file without a header
line makes it loop forever. Each check here reads the declared counts and refuses one larger
than the file could hold (each item needs at least a few bytes), or a file shape that cannot
hold tetrahedra, with one :class:`~descriptors.mesh.errors.MeshError` line naming the file.
"""

from __future__ import annotations

import re

import numpy as np

from descriptors.mesh.errors import MeshError

# The fewest bytes an item can take in a file: a node or element of ASCII Gmsh ("1 0 0 0\n"),
# a binary Gmsh 2.2 node (an int and three doubles), a number in an ASCII list (digit, space).
_ASCII_ITEM = 8
_BINARY_NODE_22 = 28
_ASCII_NUMBER = 2

# Medit keywords whose next line is not an item count
_MEDIT_NO_COUNT = {b"MeshVersionFormatted", b"Dimension", b"End", b"Identifier", b"Geometry"}


def _too_many(name: str, what: str, count: int, size: int) -> MeshError:
    return MeshError(f"{name}: header claims {count} {what}, more than the {size}-byte file holds")


def _check_count(name: str, what: str, count: int, per_item: int, size: int) -> None:
    if count < 0:
        raise MeshError(f"{name}: negative count of {what} ({count})")
    if count * per_item > size:
        raise _too_many(name, what, count, size)


def check_gmsh(data: bytes, name: str) -> None:
    """Refuse a Gmsh file whose ``$Nodes``/``$Elements`` counts exceed what it holds."""
    size = len(data)
    fmt = re.search(rb"\$MeshFormat[ \t]*\r?\n[ \t]*(\S+)[ \t]+(\S+)[ \t]+(\S+)", data[:4096])
    if fmt is None:
        raise MeshError(f"{name}: not a Gmsh file (no $MeshFormat header)")
    try:
        version = float(fmt.group(1))
        binary = int(fmt.group(2)) == 1
        data_size = int(fmt.group(3))
    except ValueError:
        raise MeshError(f"{name}: malformed Gmsh $MeshFormat header") from None
    if data_size not in (4, 8):
        raise MeshError(f"{name}: unsupported Gmsh data size {data_size}")
    for section, what in ((rb"\$Nodes", "nodes"), (rb"\$Elements", "elements")):
        for m in re.finditer(rb"(?m)^" + section + rb"[ \t]*\r?\n", data):
            start = m.end()
            if version >= 4 and binary:
                raw = data[start : start + 4 * data_size]
                head = np.frombuffer(raw[: len(raw) // data_size * data_size], f"<u{data_size}")
                counts = [int(x) for x in head[:2]]
            else:
                line = data[start : start + 256].split(b"\n", 1)[0].split()
                try:
                    counts = [int(t) for t in line[: 2 if version >= 4 else 1]]
                except ValueError:
                    raise MeshError(f"{name}: malformed Gmsh ${what.capitalize()} count") from None
            if version >= 4:  # entity blocks, then items
                if len(counts) < 2:
                    raise MeshError(f"{name}: malformed Gmsh ${what.capitalize()} header")
                _check_count(name, f"{what[:-1]} blocks", counts[0], _ASCII_ITEM, size)
                counts = counts[1:]
            if not counts:
                raise MeshError(f"{name}: malformed Gmsh ${what.capitalize()} count")
            per = _BINARY_NODE_22 if binary and what == "nodes" else _ASCII_ITEM
            _check_count(name, what, counts[0], per, size)


def check_medit(data: bytes, name: str) -> None:
    """Refuse a Medit file with a keyword's item count larger than the file could hold."""
    size = len(data)
    for m in re.finditer(rb"(?m)^[ \t]*([A-Za-z]+)[ \t]*\r?\n[ \t\r\n]*([-+]?\d+)", data):
        if m.group(1) in _MEDIT_NO_COUNT:
            continue
        _check_count(name, f"{m.group(1).decode()} items", int(m.group(2)), _ASCII_NUMBER, size)


def check_vtk(data: bytes, name: str) -> None:
    """Refuse a legacy VTK file that is no unstructured grid or whose counts exceed its size."""
    size = len(data)
    head = data[:1024].split(b"\n", 4)
    if len(head) < 4 or not head[0].startswith(b"# vtk DataFile"):
        raise MeshError(f"{name}: not a legacy VTK file (no '# vtk DataFile' header)")
    binary = head[2].strip().upper() == b"BINARY"
    dataset = re.search(rb"DATASET[ \t]+(\w+)", data[:4096])
    if dataset is None or dataset.group(1).upper() != b"UNSTRUCTURED_GRID":
        kind = dataset.group(1).decode(errors="replace") if dataset else "none"
        raise MeshError(
            f"{name}: VTK dataset {kind!r} holds no tetrahedra (an UNSTRUCTURED_GRID does)"
        )
    per_point = 12 if binary else 3 * _ASCII_NUMBER
    per_int = 4 if binary else _ASCII_NUMBER
    for m in re.finditer(rb"(?m)^[ \t]*POINTS[ \t]+(\d+)", data):
        _check_count(name, "points", int(m.group(1)), per_point, size)
    for m in re.finditer(rb"(?m)^[ \t]*CELLS[ \t]+(\d+)[ \t]+(\d+)", data):
        _check_count(name, "cells", int(m.group(1)), per_int, size)
        _check_count(name, "cell entries", int(m.group(2)), per_int, size)
    for m in re.finditer(rb"(?m)^[ \t]*(CELL_TYPES|POINT_DATA|CELL_DATA)[ \t]+(\d+)", data):
        _check_count(name, m.group(1).decode().lower(), int(m.group(2)), 1, size)


def check_vtu(data: bytes, name: str) -> None:
    """Refuse an XML VTK file that is no unstructured grid."""
    head = data[:4096]
    if b"<VTKFile" not in head:
        raise MeshError(f"{name}: not a VTK XML file (no <VTKFile> element)")
    kind = re.search(rb"<VTKFile[^>]*\btype=[\"']([^\"']*)", head)
    if kind is None or kind.group(1) != b"UnstructuredGrid":
        found = kind.group(1).decode(errors="replace") if kind else "none"
        raise MeshError(f"{name}: VTK file type {found!r} holds no tetrahedra (an "
                        "UnstructuredGrid does)")  # fmt: skip


def check_tetgen(data: bytes, name: str, fields: int) -> None:
    """Refuse a TetGen file whose header line is missing or claims more than the file holds.

    ``fields`` is the number of leading header integers (4 in ``.node``, 3 in ``.ele``); the
    first is the item count.
    """
    for raw in data.splitlines():
        line = raw.strip()
        if not line or line.startswith(b"#"):
            continue
        tokens = line.split(b"#", 1)[0].split()
        try:
            counts = [int(t) for t in tokens[:fields]]
        except ValueError:
            raise MeshError(f"{name}: malformed TetGen header {line[:60]!r}") from None
        if len(counts) < fields or min(counts) < 0:
            raise MeshError(f"{name}: malformed TetGen header {line[:60]!r}")
        _check_count(name, "items", counts[0], 2 * _ASCII_NUMBER, len(data))
        return
    raise MeshError(f"{name}: no TetGen header line (only blank lines and comments)")
