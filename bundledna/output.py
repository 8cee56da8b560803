"""Writing command results: JSON to a file or stdout, atomically."""

from __future__ import annotations

import sys
from pathlib import Path

from descriptors.common.files import json_text, write_text_atomic


def write_json(doc: dict, target: str) -> None:
    """Write ``doc`` as JSON to ``target`` (``-`` for stdout), replacing a file atomically."""
    text = json_text(doc)
    if target == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    write_text_atomic(Path(target), text)
