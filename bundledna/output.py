"""Writing command results: JSON to a file or stdout, atomically, with their provenance."""

from __future__ import annotations

import sys
from pathlib import Path

from descriptors.common.files import json_text, write_text_atomic
from descriptors.provenance import provenance


def write_json(doc: dict, target: str) -> None:
    """Write ``doc`` as JSON to ``target`` (``-`` for stdout), replacing a file atomically.

    A ``"provenance"`` key (:func:`descriptors.provenance.provenance`: package versions, the
    factorization backend and its BLAS) is added after the document's own keys.
    """
    text = json_text({**doc, "provenance": provenance()})
    if target == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    write_text_atomic(Path(target), text)
