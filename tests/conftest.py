"""Shared fixtures: the real meshes of ``data/meshes`` (or of ``$BUNDLEDNA_MESHES``)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from experiments.data import MESHES

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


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
