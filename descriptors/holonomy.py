"""Public import path: flat U(1) bundles: phases per generator and their spectra.

The implementation lives in :mod:`descriptors.bundles.holonomy`;
this module keeps the import path the README
documents.
"""

from descriptors.bundles.holonomy import (  # noqa: F401
    REAL_PHASE_TOL,
    HolonomyError,
    HolonomySpectrum,
    HolonomyStructure,
    check_phases,
    hermitian_matrices,
    holonomy_spectrum,
    holonomy_structure,
    loop_exponents,
    node_phases,
    oriented_faces,
    parse_phases,
    problem_structure,
    real_chi,
    vertex_defects,
)

__all__ = [
    "REAL_PHASE_TOL",
    "HolonomyError",
    "HolonomyStructure",
    "oriented_faces",
    "holonomy_structure",
    "parse_phases",
    "real_chi",
    "node_phases",
    "hermitian_matrices",
    "loop_exponents",
    "vertex_defects",
    "HolonomySpectrum",
    "problem_structure",
    "check_phases",
    "holonomy_spectrum",
]
