"""Public import path: heat kernel signatures and heat traces on bundles.

The implementation lives in :mod:`descriptors.signatures.heat`;
this module keeps the import path the README
documents.
"""

from descriptors.signatures.heat import (  # noqa: F401
    SAFETY,
    SOG,
    ZERO_TOL,
    HeatKernelSignature,
    ScaleInvariantHKS,
    auto_times,
    heat_kernel_signature,
    heat_trace,
    hks_values,
    nonzero_eigenvalues,
    problem_measure,
    scale_invariant_hks,
    spectra_hks,
    weyl_tail,
)

__all__ = [
    "ZERO_TOL",
    "SAFETY",
    "SOG",
    "HeatKernelSignature",
    "ScaleInvariantHKS",
    "nonzero_eigenvalues",
    "auto_times",
    "heat_trace",
    "weyl_tail",
    "hks_values",
    "heat_kernel_signature",
    "problem_measure",
    "spectra_hks",
    "scale_invariant_hks",
]
