"""Surfaces with known spectra, and perturbations of them, for tests, experiments and docs.

Flat shapes given by intrinsic edge lengths (torus and cylinder in :mod:`.flat_orientable`, Klein
bottle and Möbius strip in :mod:`.flat_nonorientable`, their bundle labels in :mod:`.seams`) with
exact bundle spectra; embedded meshes (:mod:`.torus_of_revolution`, whose spectra
:mod:`.sturm_liouville` computes to any accuracy, :mod:`.sphere`, :mod:`.genus_surface`); and the
bends, noise, remeshings, rigid motions, triangle soups and seam splits of :mod:`.perturbations`.
Everything is deterministic (randomness only through a ``numpy.random.Generator`` seeded by the
caller) and needs no downloads; the package uses no layer above ``descriptors.mesh``.
"""
