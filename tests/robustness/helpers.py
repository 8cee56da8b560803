"""Shared helpers of the robustness tests: small meshes as files, and the CLI contract."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bundledna.cli import main

TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
SEEDS = Path(__file__).resolve().parent / "seeds"


def write_off(path: Path, V, F, vertex_tokens: list[str] | None = None) -> Path:
    """An ASCII OFF file (``repr`` of each float, so it is read back exactly)."""
    lines = ["OFF", f"{len(V)} {len(F)} 0"]
    if vertex_tokens is None:
        lines += [" ".join(repr(float(x)) for x in v) for v in np.asarray(V)]
    else:
        lines += vertex_tokens
    lines += ["3 " + " ".join(str(int(i)) for i in f) for f in np.asarray(F)]
    path.write_text("\n".join(lines) + "\n")
    return path


def grid(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """A unit-square grid of ``(nx+1)(ny+1)`` vertices (an open disk)."""
    x, y = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1), indexing="ij")
    V = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    v00 = (i * (ny + 1) + j).ravel()
    v10, v11, v01 = v00 + ny + 1, v00 + ny + 2, v00 + 1
    F = np.vstack([np.column_stack([v00, v10, v11]), np.column_stack([v00, v11, v01])])
    return V, F


def cli_error(args: list, capsys) -> str:
    """Run the CLI expecting a user error; return the ``error: …`` line (checks the contract)."""
    rc = main([str(a) if not isinstance(a, str) else a for a in args])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("error:"), err
    return last


def cli_ok(args: list, capsys) -> str:
    """Run the CLI expecting success; return stdout."""
    rc = main(list(args))
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    return cap.out
