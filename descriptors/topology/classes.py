"""Bundle classes as χ strings, and the homology class of a relative Z2 cycle.

A real line bundle is named by a χ string: character ``i`` is ``'1'`` when a section changes
sign across generator ``i`` of :mod:`descriptors.topology.generators`.
"""

from __future__ import annotations

import numpy as np

from descriptors.topology.generators import Generators


def parse_chi(chi: str, beta: int) -> np.ndarray:
    """Bit vector of a χ string ('0'/'1' of length beta; character i for generator i)."""
    if len(chi) != beta or any(c not in "01" for c in chi):
        raise ValueError(
            f"bundle {chi!r}: expected a string of {beta} characters '0'/'1' "
            f"(one per generator; this mesh has beta = {beta})"
        )
    return np.array([c == "1" for c in chi], dtype=np.int8)


def format_chi(bits) -> str:
    """χ string of a bit vector."""
    return "".join("1" if int(b) % 2 else "0" for b in bits)


def transition_set(gens: Generators, chi: str | np.ndarray) -> np.ndarray:
    """Edges where a section of bundle χ changes sign: the XOR of the active generators' edges.

    Returns
    -------
    (ne,) bool array
    """
    bits = parse_chi(chi, gens.beta) if isinstance(chi, str) else np.asarray(chi, np.int8)
    if gens.beta == 0:
        return np.zeros(gens.edge_sets.shape[1], dtype=bool)
    return (np.asarray(gens.edge_sets.T @ bits.astype(np.int64)).ravel() % 2).astype(bool)


def homology_class(gens: Generators, chain: np.ndarray) -> np.ndarray:
    """Class of a relative Z2 1-cycle (edge indicator) in the basis of ``gens``.

    Computed from mod-2 intersection numbers with the dual loops.
    """
    chain = np.asarray(chain).astype(np.int64)
    if gens.beta == 0:
        return np.zeros(0, dtype=np.int8)
    return (np.asarray(gens.dual_cycles.T @ chain).ravel() % 2).astype(np.int8)


def all_chis(beta: int) -> list[str]:
    """All 2**beta χ strings, trivial first, in binary counting order of generator 0 first."""
    return [format_chi([(c >> i) & 1 for i in range(beta)]) for c in range(2**beta)]
