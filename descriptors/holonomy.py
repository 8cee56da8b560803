"""Public import path: flat U(1) bundles: phases per generator and their spectra.

The implementation lives in :mod:`descriptors.discretization.generator_phases` (the oriented
generators' data, the gauge of given phases and the Hermitian matrices) and
:mod:`descriptors.bundles.holonomy` (the phases and the spectra); this module keeps the import
path the README documents.
"""

from descriptors.bundles.holonomy import (  # noqa: F401
    REAL_PHASE_TOL,
    HolonomySpectrum,
    check_phases,
    holonomy_spectrum,
    parse_phases,
    problem_structure,
    real_chi,
)
from descriptors.discretization.generator_phases import (  # noqa: F401
    HolonomyError,
    HolonomyStructure,
    hermitian_matrices,
    holonomy_structure,
    loop_exponents,
    node_phases,
    oriented_faces,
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
