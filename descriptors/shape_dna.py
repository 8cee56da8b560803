"""Public import path: multi-bundle Shape-DNA descriptors.

The implementation lives in :mod:`descriptors.signatures.shape_dna`;
this module keeps the import path the README
documents.
"""

from descriptors.signatures.shape_dna import (  # noqa: F401
    FORMS,
    KINDS,
    METRICS,
    NORMALIZATIONS,
    DescriptorMismatch,
    DescriptorParams,
    ShapeDNA,
    check_compatible,
    distance,
    normalize,
    required_k,
    shape_dna,
    shape_kind,
    transform,
)

__all__ = [
    "FORMS",
    "NORMALIZATIONS",
    "METRICS",
    "KINDS",
    "DescriptorMismatch",
    "DescriptorParams",
    "ShapeDNA",
    "required_k",
    "shape_dna",
    "shape_kind",
    "normalize",
    "check_compatible",
    "transform",
    "distance",
]
