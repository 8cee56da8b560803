"""Files that appear whole or not at all: a temporary in the target's folder, then a rename.

A reader never sees a half-written result and a killed writer leaves the previous version in
place (plus a hidden ``.NAME.*.tmp`` temporary that :func:`temporary_pattern` matches).
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np


def temporary_pattern(name: str) -> str:
    """Glob pattern of the temporaries :func:`atomic_write` makes for a file called ``name``."""
    return f".{name}.*.tmp"


def atomic_write(
    path: str | os.PathLike, write: Callable[[Path], None], durable: bool = False
) -> Path:
    """Call ``write(tmp)`` on a temporary file, then rename it onto ``path`` atomically.

    Parameters
    ----------
    path : path-like
        The file to write; its folder is created if missing.
    write : callable
        Writes the complete content to the path it is given.
    durable : bool, optional
        Flush the temporary to disk before the rename, so that the new version survives a
        power loss once it is visible (index files).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.chmod(tmp, _mode_for(path))
        if durable:
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _mode_for(path: Path) -> int:
    """The permissions ``path`` gets: those it has, or what the umask leaves of rw-rw-rw-
    (the temporary is created rw------- by :func:`tempfile.mkstemp`)."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        # the umask can only be read by setting it
        umask = os.umask(0o022)
        os.umask(umask)
        return 0o666 & ~umask


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write a text file atomically (see :func:`atomic_write`).

    Targets that exist and are not regular files (``/dev/null``, a FIFO, ``/dev/stdout``) are
    written in place: renaming over them would replace the device by a file.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
        return path
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_npz_atomic(path: str | os.PathLike, **arrays: np.ndarray) -> Path:
    """``np.savez`` of plain arrays (no objects, so no pickle on reading) written atomically."""

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)

    return atomic_write(path, write)


def plain(x):
    """JSON-compatible copy of numpy scalars and arrays inside nested containers.

    Non-finite floats become None (JSON has no NaN).
    """
    if isinstance(x, dict):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return plain(x.tolist())
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if np.isfinite(v) else None
    return x


def json_text(doc: dict) -> str:
    """``doc`` as indented JSON text with a final newline; NaN is refused."""
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"
