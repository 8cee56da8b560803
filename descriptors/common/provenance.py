"""Package versions recorded next to every stored number, so a result can be traced."""

from __future__ import annotations

import platform
from importlib import metadata

# The packages whose versions can change the numbers bundledna writes.
VERSIONED_PACKAGES = (
    "bundledna",
    "numpy",
    "scipy",
    "libigl",
    "cholespy",
    "scikit-learn",
    "pandas",
    "pyarrow",
    "matplotlib",
    "scikit-image",
    "plotly",
)


def package_versions(names: tuple[str, ...] = VERSIONED_PACKAGES) -> dict:
    """Installed versions of ``names`` (None when absent) and Python's, under ``"python"``."""
    out: dict = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    out["python"] = platform.python_version()
    return out
