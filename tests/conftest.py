"""Shared fixtures: the real meshes of ``data/meshes`` (or of ``$BUNDLEDNA_MESHES``)."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import igl
import pytest

from descriptors.surfaces.torus_of_revolution import torus_of_revolution

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

#: The real meshes shipped with the repository (with ``SOURCES.md`` and the licence files).
DEFAULT_MESHES = Path(__file__).resolve().parents[1] / "data" / "meshes"
#: Where the tests read real meshes: ``$BUNDLEDNA_MESHES`` when set (a folder with the same file
#: names), else :data:`DEFAULT_MESHES`. The rule of ``experiments.data``, kept here so that the
#: library's tests import nothing from experiments/.
MESHES = Path(os.environ.get("BUNDLEDNA_MESHES") or DEFAULT_MESHES)


@pytest.fixture(scope="session")
def meshes_dir() -> Path:
    """Folder of the real meshes (part of the repository, so never skipped)."""
    return MESHES


def shared_mesh(name: str) -> Path:
    """Path of one real mesh; fails the calling test when it is absent.

    The meshes are part of the repository, so a missing one is a broken checkout (or a
    ``BUNDLEDNA_MESHES`` folder without that file), never a reason to skip.
    """
    path = MESHES / name
    if not path.is_file():
        pytest.fail(f"real mesh {name} not found in {MESHES} (set BUNDLEDNA_MESHES to override)")
    return path


def torus_mesh_file(folder: Path, nu: int, nv: int) -> Path:
    """``folder/torus.off``: the torus of revolution R = 1, r = 0.4 on an ``nu × nv`` grid."""
    V, F = torus_of_revolution(1.0, 0.4, nu, nv)
    path = folder / "torus.off"
    igl.write_triangle_mesh(str(path), V, F)
    return path


def default_sigint() -> None:
    """``preexec_fn`` of a child that is to receive Ctrl-C.

    A shell's background job starts with SIGINT ignored, its children inherit that, and Python
    then installs no KeyboardInterrupt handler: the interrupt tests would test nothing.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture
def sigint_raises():
    """Ctrl-C raises KeyboardInterrupt in this process for the test, whatever it inherited."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)
