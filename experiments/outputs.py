"""The files every study writes next to its figures: JSON with provenance, Markdown tables.

:func:`write_json` adds the run's parameters, package versions and a UTC timestamp to every
raw-number file, so a figure can be regenerated and a number traced to how it was made.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from descriptors.common.files import json_text, plain, write_text_atomic
from descriptors.common.provenance import package_versions
from descriptors.provenance import provenance


def write_json(path: str | os.PathLike, doc: dict, params: dict | None = None) -> Path:
    """Write ``doc`` with ``params``, package versions and a UTC timestamp as JSON.

    Parameters
    ----------
    path : path-like
        Output file (parent folders are created).
    doc : dict
        The numbers.
    params : dict, optional
        Parameters of the run.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    full = {
        "params": plain(params or {}),
        "versions": package_versions(),
        "provenance": provenance(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        **plain(doc),
    }
    return write_text_atomic(path, json_text(full))


def markdown_table(df) -> str:
    """A pandas DataFrame as a GitHub-flavoured Markdown table (no extra dependency)."""
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for row in df.itertuples(index=False):
        cells = []
        for v in row:
            if isinstance(v, float):
                cells.append(f"{v:.3g}" if abs(v) < 1e-2 or abs(v) >= 1e4 else f"{v:.4f}")
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
