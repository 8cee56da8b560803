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
            "descriptors.bundles.solid_problem",
            "descriptors.bundles.solid_solve",
            "descriptors.mesh.solid_readers",
            "descriptors.mesh.tetrahedralize",
            "descriptors.mesh.solid_writers",
        ),
        [
            "load_mesh",
            "bundle_spectra",
            "prepare",
            "solve_bundles",
            "read_solid",
            "tetrahedralize",
            "write_solid",
            "read_solid_problem",
            "prepare_solid",
            "solve_solid_bundles",
            "solid_bundle_spectra",
        ],
    ),
    "descriptors.holonomy": (
        ("descriptors.bundles.holonomy", "descriptors.discretization.generator_phases"),
        ["holonomy_spectrum", "node_phases"],
    ),
    "descriptors.shape_dna": (
        "descriptors.signatures.shape_dna",
        ["shape_dna", "normalize", "shape_kind"],
    ),
    "descriptors.heat": (
        "descriptors.signatures.heat",
        ["heat_kernel_signature", "auto_times", "problem_measure", "spectra_hks"],
    ),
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


def test_readme_solid_example_runs():
    """The README's Python example for solids, as written there, on a small solid torus."""
    import numpy as np

    from descriptors.heat import spectra_hks
    from descriptors.shape_dna import shape_dna
    from descriptors.spectra import solid_bundle_spectra
    from descriptors.surfaces.solids import solid_torus

    V, T = solid_torus(1.0, 0.4, 10, 1)
    spectra = solid_bundle_spectra(V, T, k=8, workers=1)
    assert [b.chi for b in spectra.bundles] == ["0", "1"]
    hks = spectra_hks(spectra, times=[0.5, 2.0])
    assert hks[0].values.shape == (len(V), 2)
    d = shape_dna(spectra, k=6, form="pooled")
    assert d.params.kind == "solid" and d.values.shape == (12,)
    # λ·V^(2/3): the scale-invariant normalization of a solid
    lam = spectra.bundles[0].eigenvalues[1:7]
    np.testing.assert_allclose(d.values[:6], lam * spectra.problem.info.volume ** (2 / 3))
