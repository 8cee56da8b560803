"""How far apart two spectra sets of one surface are, whatever the bundles' labels.

Bundle labels χ depend on the generators, hence on the vertex numbering: the same surface read
from a renumbered, welded or re-exported file can give each spectrum another label. The
comparison therefore pairs the bundles by their spectra, not by their labels.
"""

from __future__ import annotations

import numpy as np

from descriptors.bundles.solve import Spectra

__all__ = ["max_relative_difference"]


def max_relative_difference(spectra: Spectra, reference: Spectra) -> float:
    """Largest relative eigenvalue difference between two spectra sets of one surface.

    Each bundle of ``reference``, in its order, is paired with the not yet paired bundle of
    ``spectra`` whose eigenvalues are closest to its own; the trivial bundle's λ_0 (zero up to
    rounding) is compared relative to its λ_1.

    Parameters
    ----------
    spectra : Spectra
        Spectra to check, with at least as many bundles as ``reference`` and the same ``k``.
    reference : Spectra
        Spectra of the same surface to compare with.

    Returns
    -------
    float
        The largest ``|λ − λ_ref| / |λ_ref|`` over all paired bundles and eigenvalues.
    """
    worst = 0.0
    left = list(spectra.bundles)
    for b in reference.bundles:
        ref = np.asarray(b.eigenvalues)
        scale = np.maximum(np.abs(ref), ref[1] if b.trivial else 0.0)
        errs = [float(np.max(np.abs(np.asarray(a.eigenvalues) - ref) / scale)) for a in left]
        j = int(np.argmin(errs))
        worst = max(worst, errs[j])
        left.pop(j)
    return worst
