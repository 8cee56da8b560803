"""The mesh layer: reading triangle meshes from OBJ, OFF, PLY and STL files (``readers`` picks
the format, one module per format does the parsing, ``tokens`` holds what the text formats share),
welding vertices that should coincide (``weld``), measuring edge lengths, areas and angles
(``measure``) and validating that a mesh is one the FEM can take (``validate``); every refusal is
a :class:`~descriptors.mesh.errors.MeshError` (``errors``). A new file format is one new module
here and one entry in ``readers``.
"""
