"""The one error type of the mesh layer.

Readers, validation and welding raise :class:`MeshError`; the command line turns it into a
one-line ``error: ...`` and exit status 1. It sits below every other module of the layer, so
each of them imports it at the top.
"""

from __future__ import annotations


class MeshError(ValueError):
    """A mesh the mathematics cannot take, with a one-line message naming the problem."""
