"""Provenance of a result: package versions, the factorization backend and the BLAS it ran on.

Written next to stored numbers (every JSON document of the command line, the index manifest,
the experiments' records) so that a result can be traced to what computed it.
"""

from __future__ import annotations

from descriptors.common.provenance import package_versions
from descriptors.linalg.factorization import backend_info


def provenance() -> dict:
    """:func:`~descriptors.common.provenance.package_versions` and the factorization in use.

    Returns
    -------
    dict
        The installed versions by package name and Python's (``"python"``), plus
        ``"factorization"``: the backend ``factorization="auto"`` uses in this process
        (``"cholmod"``, ``"cholespy"`` or ``"superlu"``), and ``"blas"``: the BLAS CHOLMOD
        runs on (a library path, ``"reference"``, or None without CHOLMOD); see
        :func:`descriptors.linalg.factorization.backend_info`.
    """
    info = backend_info()
    return {**package_versions(), "factorization": info["factorization"], "blas": info["blas"]}
