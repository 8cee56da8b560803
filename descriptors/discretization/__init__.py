"""Finite element spaces on a triangle mesh and a line bundle's matrices on them.

The reference element (:mod:`~descriptors.discretization.lagrange_triangle`, Lagrange P1–P3:
nodes, basis, local matrices from edge lengths), the global numbering of its nodes
(:mod:`~descriptors.discretization.dofs`), the assembly of the trivial matrices once per mesh
(:mod:`~descriptors.discretization.assembly`), and a bundle's transport as one unit scalar per
face and local node (:mod:`~descriptors.discretization.transport`), built for real bundles from a
transition set (:mod:`~descriptors.discretization.transition_signs`) and for flat U(1) bundles
from phases per generator (:mod:`~descriptors.discretization.generator_phases`). A new element
(e.g. tetrahedra) is a module beside ``lagrange_triangle``; a new bundle type (e.g. a connection
with curvature) is a module beside ``generator_phases`` that builds the same representation.
"""
