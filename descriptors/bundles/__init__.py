"""Bundle spectra of a prepared mesh: the problem, the selection of bundles, the solves.

:mod:`~descriptors.bundles.problem` validates a mesh and builds what all its bundles share
(topology, generators, finite element space, boundary conditions);
:mod:`~descriptors.bundles.selection` names the bundles to solve; :mod:`~descriptors.bundles.solve`
computes the real bundles' spectra, in forked worker processes
(:mod:`~descriptors.bundles.workers`) after a memory check (:mod:`~descriptors.bundles.memory`);
:mod:`~descriptors.bundles.holonomy` computes the flat U(1) bundles' spectra.
"""
