"""Exact spectra indexed by an integer lattice, and the bundle labels they take.

The eigenvalues of the flat shapes are values of a quadratic form on a (shifted) integer
lattice; :func:`first_k` lists the smallest of them without knowing in advance how large an
index box holds them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["first_k", "chi_bits"]


def first_k(k: int, spectrum: Callable[[int], tuple[np.ndarray, np.ndarray, float]]) -> np.ndarray:
    """First k values of a lattice spectrum, enlarging the index box until it is complete.

    ``spectrum(M)`` returns (values, multiplicities, bound) for indices up to M, where every
    eigenvalue left out of the box is >= bound.
    """
    M = 4
    while True:
        vals, mult, bound = spectrum(M)
        full = np.sort(np.repeat(vals, mult))
        if full.size >= k and full[k - 1] <= bound:
            return full[:k]
        M *= 2


def chi_bits(chi: int | tuple[int, ...] | list[int], n: int) -> tuple[int, ...]:
    """A bundle label as a tuple of ``n`` bits; ``ValueError`` if it is not one."""
    c = (chi,) if np.isscalar(chi) else tuple(chi)
    if len(c) != n or any(int(x) not in (0, 1) for x in c):
        raise ValueError(f"chi must be {n} bits (0/1), got {chi!r}")
    return tuple(int(x) for x in c)
