"""The topology layer, combinatorics of a triangle mesh without geometry beyond edge lengths: its
undirected edges, boundary loops and orientation (``edges``), the relative tree–cotree generators
of H_1(M, ∂M; Z2) with their dual loops (``generators``), and the naming of real line bundles as
χ strings over those generators, with the homology class of a Z2 cycle (``classes``).
"""
