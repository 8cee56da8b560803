"""Public import path: zero sets of eigenfunctions and geometry-aware generators.

The implementation lives in :mod:`descriptors.signatures.zero_sets` (zero sets) and
:mod:`descriptors.signatures.geometry_aware` (generator selection); this module keeps the import
path the README documents.
"""

from descriptors.signatures.geometry_aware import (  # noqa: F401
    MAX_BUNDLES,
    GeneratorSelection,
    geometry_aware_generators,
    independent_subset,
    nontrivial_chis,
)
from descriptors.signatures.zero_sets import (  # noqa: F401
    ZERO_EPS,
    ZeroComponent,
    ZeroSet,
    bundle_zero_set,
    zero_set,
)

__all__ = [
    "ZERO_EPS",
    "MAX_BUNDLES",
    "ZeroComponent",
    "ZeroSet",
    "GeneratorSelection",
    "zero_set",
    "bundle_zero_set",
    "nontrivial_chis",
    "independent_subset",
    "geometry_aware_generators",
]
