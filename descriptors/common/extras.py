"""Optional dependencies: imported where a feature needs them, with a one-line error if absent.

``pip install bundledna`` gives spectra, descriptors and the index; the experiments, the demo
report and distributed indexing need extras (``pip install 'bundledna[experiments]'``, see
``pyproject.toml``), which ``make`` installs.
"""

from __future__ import annotations

import importlib
from types import ModuleType


class MissingExtraError(ModuleNotFoundError):
    """An optional package a feature needs is not installed (a user error: install the extra)."""


def require(module: str, extra: str, feature: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtraError` naming the extra to install.

    Parameters
    ----------
    module : str
        The module to import, e.g. ``"plotly"``.
    extra : str
        The extra of bundledna that provides it, e.g. ``"experiments"``.
    feature : str
        What needs it, for the message, e.g. ``"the interactive 3-D view"``.

    Returns
    -------
    module
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        top = module.split(".")[0]
        if exc.name is not None and exc.name.split(".")[0] != top:
            raise  # the package is there but one of its own dependencies is broken
        raise MissingExtraError(
            f"{feature} needs the optional package '{top}', which is not installed: "
            f"pip install 'bundledna[{extra}]'",
            name=top,
        ) from None
