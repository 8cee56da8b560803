"""Public import path: spectra of a mesh's bundles: read, prepare, solve.

The implementation lives in :mod:`descriptors.bundles.problem` (reading and preparing a mesh),
:mod:`descriptors.bundles.selection` (which bundles) and :mod:`descriptors.bundles.solve`
(their spectra); this module keeps the import path the README documents.
"""

from descriptors.bundles.problem import (  # noqa: F401
    BOUNDARY_CONDITIONS,
    BundleProblem,
    load_mesh,
    parse_boundary_condition,
    prepare,
    read_problem,
)
from descriptors.bundles.selection import (  # noqa: F401
    MAX_ALL_BETA,
    BundleSelectionError,
    select_bundles,
)
from descriptors.bundles.solve import (  # noqa: F401
    BundleSpectrum,
    Spectra,
    bundle_spectra,
    default_shift,
    generator_signs,
    solve_bundle,
    solve_bundles,
)

__all__ = [
    "MAX_ALL_BETA",
    "BOUNDARY_CONDITIONS",
    "BundleSelectionError",
    "BundleProblem",
    "BundleSpectrum",
    "Spectra",
    "parse_boundary_condition",
    "load_mesh",
    "read_problem",
    "prepare",
    "select_bundles",
    "default_shift",
    "generator_signs",
    "solve_bundle",
    "solve_bundles",
    "bundle_spectra",
]
