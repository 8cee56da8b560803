"""Public import path: multi-bundle Shape-DNA descriptors.

The implementation lives in :mod:`descriptors.signatures.shape_dna`;
this module keeps the import path the README
documents.
"""

from descriptors.signatures.shape_dna import (  # noqa: F401
    FORMS,
    METRICS,
    NORMALIZATIONS,
    DescriptorMismatch,
    DescriptorParams,
    ShapeDNA,
    check_compatible,
    distance,
    required_k,
    shape_dna,
    transform,
)

__all__ = [
    "FORMS",
    "NORMALIZATIONS",
    "METRICS",
    "DescriptorMismatch",
    "DescriptorParams",
    "ShapeDNA",
    "required_k",
    "shape_dna",
    "check_compatible",
    "transform",
    "distance",
]
