"""Public import path: spectra of a mesh's bundles: read, prepare, solve; surfaces and solids.

The implementation lives in :mod:`descriptors.bundles.problem` (reading and preparing a mesh),
:mod:`descriptors.bundles.selection` (which bundles) and :mod:`descriptors.bundles.solve`
(their spectra); for tetrahedral solids in :mod:`descriptors.mesh.solid_readers` (reading),
:mod:`descriptors.mesh.tetrahedralize` (filling a closed surface),
:mod:`descriptors.mesh.solid_writers` (keeping a fill),
:mod:`descriptors.bundles.solid_problem` (preparing) and :mod:`descriptors.bundles.solid_solve`
(their spectra, the same :class:`Spectra`). This module keeps the import path the README
documents.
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
from descriptors.bundles.solid_problem import (  # noqa: F401
    SolidProblem,
    prepare_solid,
    read_solid_problem,
)
from descriptors.bundles.solid_solve import (  # noqa: F401
    solid_bundle_spectra,
    solid_default_shift,
    solve_solid_bundle,
    solve_solid_bundles,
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
from descriptors.mesh.solid_readers import SOLID_FORMATS, is_solid_path, read_solid  # noqa: F401
from descriptors.mesh.solid_writers import write_solid  # noqa: F401
from descriptors.mesh.tetrahedralize import tetrahedralize  # noqa: F401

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
    "SOLID_FORMATS",
    "SolidProblem",
    "is_solid_path",
    "read_solid",
    "tetrahedralize",
    "write_solid",
    "read_solid_problem",
    "prepare_solid",
    "solid_default_shift",
    "solve_solid_bundle",
    "solve_solid_bundles",
    "solid_bundle_spectra",
]
