"""The import paths the README documents keep working and name the implementation's objects."""

from __future__ import annotations

import importlib

import pytest

PUBLIC = {
    "descriptors.spectra": (
        (
            "descriptors.bundles.problem",
            "descriptors.bundles.selection",
            "descriptors.bundles.solve",
        ),
        ["load_mesh", "bundle_spectra", "prepare", "solve_bundles"],
    ),
    "descriptors.holonomy": (
        ("descriptors.bundles.holonomy", "descriptors.discretization.generator_phases"),
        ["holonomy_spectrum", "node_phases"],
    ),
    "descriptors.shape_dna": ("descriptors.signatures.shape_dna", ["shape_dna"]),
    "descriptors.heat": ("descriptors.signatures.heat", ["heat_kernel_signature", "auto_times"]),
    "descriptors.nodal": (
        ("descriptors.signatures.zero_sets", "descriptors.signatures.geometry_aware"),
        ["zero_set", "geometry_aware_generators"],
    ),
    "descriptors.lowest_bundles": ("descriptors.signatures.lowest_bundles", ["lowest_bundles"]),
}


@pytest.mark.parametrize("public", sorted(PUBLIC))
def test_public_path_re_exports_the_implementation(public):
    impl, names = PUBLIC[public]
    face = importlib.import_module(public)
    modules = [importlib.import_module(m) for m in ((impl,) if isinstance(impl, str) else impl)]
    for name in names:
        assert any(getattr(face, name) is getattr(m, name, None) for m in modules)
    assert set(face.__all__) <= set().union(*(dir(m) for m in modules))
