"""Descriptors computed from solved bundle spectra: the layer above ``descriptors.bundles``.

Multi-bundle Shape-DNA (:mod:`.shape_dna`), heat kernel signatures and heat traces
(:mod:`.heat`), zero sets of eigenfunctions with their Z2 homology classes (:mod:`.zero_sets`),
the shortest independent zero sets as geometry-aware homology generators
(:mod:`.geometry_aware`), and the nontrivial bundles of lowest first eigenvalue for surfaces too
large to solve every bundle (:mod:`.lowest_bundles`); :mod:`.spectra_comparison` measures how
far apart two spectra sets of one surface are. The README documents the descriptors through
the public paths ``descriptors.shape_dna``, ``descriptors.heat``, ``descriptors.nodal`` and
``descriptors.lowest_bundles``.
"""
