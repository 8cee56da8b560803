"""The import paths the README documents keep working and name the implementation's objects."""

from __future__ import annotations

import importlib

import pytest

PUBLIC = {
    "descriptors.spectra": (
        "descriptors.bundles.solve",
        ["load_mesh", "bundle_spectra", "prepare", "solve_bundles"],
    ),
    "descriptors.holonomy": ("descriptors.bundles.holonomy", ["holonomy_spectrum"]),
    "descriptors.shape_dna": ("descriptors.signatures.shape_dna", ["shape_dna"]),
    "descriptors.heat": ("descriptors.signatures.heat", ["heat_kernel_signature", "auto_times"]),
    "descriptors.nodal": ("descriptors.signatures.zero_sets", ["geometry_aware_generators"]),
    "descriptors.lowest_bundles": ("descriptors.signatures.lowest_bundles", ["lowest_bundles"]),
}


@pytest.mark.parametrize("public", sorted(PUBLIC))
def test_public_path_re_exports_the_implementation(public):
    impl, names = PUBLIC[public]
    face, module = importlib.import_module(public), importlib.import_module(impl)
    for name in names:
        assert getattr(face, name) is getattr(module, name)
    assert set(face.__all__) <= set(dir(module))
