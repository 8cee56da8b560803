"""Shared fixtures: the real meshes of ../shared (tests using them skip when absent)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# ../shared next to the checkout, or wherever BUNDLEDNA_MESHES points
MESHES = Path(
    os.environ.get(
        "BUNDLEDNA_MESHES", Path(__file__).resolve().parents[2] / "shared" / "data" / "meshes"
    )
)


@pytest.fixture(scope="session")
def meshes_dir() -> Path:
    """Folder of the shared real meshes; skips the test when it is not there."""
    if not MESHES.is_dir():
        pytest.skip("shared meshes not present")
    return MESHES


def shared_mesh(name: str) -> Path:
    """Path of one shared mesh, skipping the calling test when it is absent."""
    path = MESHES / name
    if not path.is_file():
        pytest.skip(f"shared mesh {name} not present")
    return path
