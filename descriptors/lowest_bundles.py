"""Public import path: the nontrivial bundles of smallest first eigenvalue.

The implementation lives in :mod:`descriptors.signatures.lowest_bundles`;
this module keeps the import path the README
documents.
"""

from descriptors.signatures.lowest_bundles import (  # noqa: F401
    MAX_REPLACEMENTS_PER_GENERATOR,
    LowestBundles,
    evaluation_bound,
    lowest_bundles,
    lowest_descriptor,
    search_lowest,
)

__all__ = [
    "LowestBundles",
    "MAX_REPLACEMENTS_PER_GENERATOR",
    "evaluation_bound",
    "search_lowest",
    "lowest_bundles",
    "lowest_descriptor",
]
