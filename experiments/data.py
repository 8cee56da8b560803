"""Where the real meshes are: ``data/meshes`` of the repository, or ``$BUNDLEDNA_MESHES``.

The repository ships a subset of a curated collection of public meshes (``data/meshes``, with
``SOURCES.md`` and the licence files); the tests, the demo and the experiments read them from
here. Setting ``BUNDLEDNA_MESHES`` to a folder with the same file names (e.g. the full
collection) uses that folder instead.
"""

from __future__ import annotations

import os
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parents[1]
DEFAULT_MESHES = REPOSITORY / "data" / "meshes"


def meshes_folder() -> Path:
    """The folder of real meshes: ``$BUNDLEDNA_MESHES`` when set, else ``data/meshes``."""
    env = os.environ.get("BUNDLEDNA_MESHES")
    return Path(env) if env else DEFAULT_MESHES


MESHES = meshes_folder()


def real_mesh(name: str) -> Path:
    """Path of one real mesh by file name (e.g. ``"kitten.off"``); raises when it is absent.

    Raises
    ------
    FileNotFoundError
        Naming the folder searched and how to change it.
    """
    path = MESHES / name
    if not path.is_file():
        raise FileNotFoundError(
            f"real mesh {name} not found in {MESHES} (data/meshes of the repository, or the "
            "folder BUNDLEDNA_MESHES names)"
        )
    return path
