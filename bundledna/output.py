"""Writing command results: JSON to a file or stdout, atomically."""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path


def write_json(doc: dict, target: str) -> None:
    """Write ``doc`` as JSON to ``target`` (``-`` for stdout), replacing a file atomically."""
    text = json.dumps(doc, indent=1, allow_nan=False)
    if target == "-":
        sys.stdout.write(text + "\n")
        sys.stdout.flush()
        return
    write_text_atomic(Path(target), text + "\n")


def write_text_atomic(path: Path, text: str) -> None:
    """Write a text file through a temporary file in the same folder and an atomic rename.

    Targets that exist and are not regular files (``/dev/null``, a FIFO, ``/dev/stdout``) are
    written in place: renaming over them would replace the device by a file.
    """
    if path.exists() and not path.is_file():
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
