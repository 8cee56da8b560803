"""The double cover of a tetrahedral mesh along a set of cut triangles, as a mesh of its own.

A real line bundle with transition set ``S`` (interior triangles where a section changes sign)
has a double cover: two sheets of the cells, glued sheet to sheet across the triangles not in
``S`` and crosswise across those in ``S``. The Laplacian of the cover's trivial bundle commutes
with the swap of the sheets, so its spectrum is the union of the even functions' (the solid's
trivial bundle) and the odd functions' (the bundle of ``S``): a check of a bundle's spectrum
that needs no bundle machinery, only a scalar solver on the cover.

The gluing is built here from the cells' faces alone, by unordered vertex triples, without the
topology or the generators of :mod:`descriptors.topology`: the cover's vertices are the classes
of the (cell, corner, sheet) slots under the gluing. Each vertex must get exactly two lifts,
which holds exactly when ``S`` is a cocycle around every vertex (a Z2 relative 2-cycle), so the
construction also checks the transition set.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

__all__ = ["solid_double_cover"]

# the corners of the face opposite each corner of a cell
_FACES = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])


def solid_double_cover(
    V: np.ndarray, T: np.ndarray, cut: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int]:
    """The double cover of the solid ``(V, T)`` that changes sheet across the ``cut`` triangles.

    Parameters
    ----------
    V : (n, 3) array
    T : (m, 4) int array
        A manifold tetrahedral mesh (every face in one or two cells).
    cut : (p, 3) int array
        Interior triangles as vertex triples (any order within a row): a transition set.

    Returns
    -------
    Vc : (2n, 3) array
        Each vertex twice (the two lifts coincide in space).
    Tc : (2m, 4) int64 array
        Cells ``c`` (sheet 0) and ``m + c`` (sheet 1), corners in the order of ``T``.
    components : int
        Connected components of the cover: 1 when the bundle of ``cut`` is nontrivial, 2 when
        it is trivial (the cover is two copies of the solid).

    Raises
    ------
    ValueError
        When a cut triangle is no interior face, or the cut is no cocycle (some vertex would
        get other than two lifts).
    """
    V = np.asarray(V, dtype=np.float64)
    T = np.asarray(T, dtype=np.int64)
    m, n = len(T), len(V)
    # every face slot (cell, opposite corner) keyed by its sorted vertex triple
    faces = np.sort(T[:, _FACES], axis=2).reshape(-1, 3)
    keys, inverse, counts = np.unique(faces, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    if counts.max() > 2:
        raise ValueError("a face lies in more than two cells: not a manifold")
    cut_keys = np.unique(np.sort(np.asarray(cut, dtype=np.int64).reshape(-1, 3), axis=1), axis=0)
    found = _rows_in(cut_keys, keys)
    if not found.all() or (counts[_row_index(cut_keys, keys)] != 2).any():
        raise ValueError("a cut triangle is not an interior face of the mesh")
    crossing = np.zeros(len(keys), dtype=bool)
    crossing[_row_index(cut_keys, keys)] = True
    # the two slots of each interior face
    order = np.argsort(inverse, kind="stable")
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    interior = np.flatnonzero(counts == 2)
    a, b = order[start[interior]], order[start[interior] + 1]
    ca, ka = np.divmod(a, 4)
    cb = b // 4
    flip = crossing[interior].astype(np.int64)
    # glue corner slots (cell, corner, sheet) -> node (sheet m + cell) 4 + corner
    rows, cols = [], []
    for sheet in (0, 1):
        for j in range(3):
            # corners of the shared face, matched by vertex between the two cells
            qa = _FACES[ka, j]
            v = T[ca, qa]
            qb = np.argmax(T[cb] == v[:, None], axis=1)
            rows.append((sheet * m + ca) * 4 + qa)
            cols.append(((sheet ^ flip) * m + cb) * 4 + qb)
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    slots = 8 * m
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(slots, slots))
    n_classes, label = connected_components(graph, directed=False)
    base = np.tile(T.ravel(), 2)  # the vertex of each slot
    if n_classes != 2 * n or np.bincount(base[np.unique(label, return_index=True)[1]],
                                         minlength=n).max() != 2:  # fmt: skip
        raise ValueError(
            f"the cut is no cocycle: {n_classes} lifts of {n} vertices instead of {2 * n}"
        )
    Vc = np.empty((n_classes, 3))
    Vc[label] = V[base]
    Tc = label.reshape(2 * m, 4).astype(np.int64)
    cells = sp.coo_matrix(
        (np.ones(3 * 2 * m), (np.repeat(Tc[:, 0], 3), Tc[:, 1:].ravel())),
        shape=(n_classes, n_classes),
    )
    components = connected_components(cells, directed=False)[0]
    return Vc, Tc, int(components)


def _row_index(rows: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Index of each of ``rows`` in the lexicographically sorted unique ``table`` (clipped)."""
    n = int(max(rows.max(initial=0), table.max(initial=0))) + 1
    key = (table[:, 0] * n + table[:, 1]) * n + table[:, 2]
    q = (rows[:, 0] * n + rows[:, 1]) * n + rows[:, 2]
    return np.minimum(np.searchsorted(key, q), len(key) - 1)


def _rows_in(rows: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Whether each of ``rows`` is a row of the sorted unique ``table``."""
    if len(rows) == 0:
        return np.zeros(0, dtype=bool)
    return (table[_row_index(rows, table)] == rows).all(axis=1)
