"""Package versions recorded next to every stored number, so a result can be traced."""

from __future__ import annotations

import os
import platform
import re
import sys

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

_SEPARATORS = re.compile(r"[-_.]+")


def _normalized(name: str) -> str:
    """A distribution name as the packaging specifications compare them."""
    return _SEPARATORS.sub("_", name).lower()


def _installed_versions() -> dict[str, str]:
    """Versions read off the ``NAME-VERSION.dist-info`` folders on ``sys.path``, first one wins.

    The folder names are what installers write (the binary distribution format names them so);
    reading them costs one directory listing per path entry, where ``importlib.metadata``
    would cost a command's start-up a few tens of milliseconds (importing it and parsing every
    package's metadata file).
    """
    found: dict[str, str] = {}
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for folder in names:
            if folder.endswith(".dist-info"):
                name, sep, ver = folder[: -len(".dist-info")].partition("-")
                if sep and ver:
                    found.setdefault(_normalized(name), ver)
    return found


def package_version(name: str) -> str | None:
    """The installed version of the distribution ``name``, or None when it is not installed."""
    return package_versions((name,))[name]


def package_versions(names: tuple[str, ...] = VERSIONED_PACKAGES) -> dict:
    """Installed versions of ``names`` (None when absent) and Python's, under ``"python"``."""
    installed = _installed_versions()
    out: dict = {}
    for name in names:
        out[name] = installed.get(_normalized(name))
        if out[name] is None:
            # an egg-info or other layout the folder names do not tell: ask the metadata
            from importlib import metadata

            try:
                out[name] = metadata.version(name)
            except metadata.PackageNotFoundError:
                out[name] = None
    out["python"] = platform.python_version()
    return out
