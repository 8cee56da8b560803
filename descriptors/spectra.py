"""Public import path: spectra of a mesh's bundles: read, prepare, solve.

The implementation lives in :mod:`descriptors.bundles.solve`;
this module keeps the import path the README
documents.
"""

from descriptors.bundles.solve import (  # noqa: F401
    BOUNDARY_CONDITIONS,
    MAX_ALL_BETA,
    BundleProblem,
    BundleSelectionError,
    BundleSpectrum,
    Spectra,
    bundle_spectra,
    default_shift,
    generator_signs,
    load_mesh,
    parse_boundary_condition,
    prepare,
    read_problem,
    select_bundles,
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
