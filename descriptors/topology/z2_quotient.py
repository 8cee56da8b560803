"""The quotient of a Z2 vector space by sparse relations: a light basis and every coordinate.

:func:`quotient_basis` takes relations "these few coordinates sum to zero" on ``Z2^n`` and
returns a basis of ``Z2^n / span(relations)`` made of coordinate vectors, chosen light for a
given weight, and the class of every coordinate vector in that basis. On a tetrahedral mesh
the coordinates are the edges outside a spanning tree and the relations are the triangles
(:mod:`descriptors.topology.solid_generators`); the basis is then a basis of H_1(M; Z2).

The relations are resolved in two stages. Relations with one unknown left say it is zero,
relations with two that both are equal: a union–find over the coordinates with one extra node
for zero resolves all of them in one pass of connected components, and the relations with
three or more are rewritten on the merged classes and looked at again, until nothing merges.
On a mesh this leaves a handful of classes and relations; Gaussian elimination over Z2 on bit
rows solves what is left, taking pivots in order of decreasing weight so that the unknowns
left free, the basis, are the lightest.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

# The dense stage is quadratic in the classes the merging leaves; above this many the relations
# are far from what a mesh gives, and solving them would take minutes.
MAX_DENSE_CLASSES = 20000


class QuotientError(RuntimeError):
    """Relations whose dense remainder is too large to solve."""


def pack_bits(bits: np.ndarray) -> np.ndarray:
    """Rows of booleans as rows of 64-bit words: bit ``i`` in word ``i // 64``, place ``i % 64``.

    Parameters
    ----------
    bits : (n, b) bool array

    Returns
    -------
    (n, max(1, ceil(b / 64))) uint64 array
    """
    bits = np.asarray(bits, dtype=bool)
    n, b = bits.shape
    words = max(1, -(-b // 64))
    packed = np.zeros((n, 8 * words), dtype=np.uint8)
    if b:
        packed[:, : -(-b // 8)] = np.packbits(bits, axis=1, bitorder="little")
    return packed.view("<u8").astype(np.uint64)


def unpack_bits(words: np.ndarray, b: int) -> np.ndarray:
    """Inverse of :func:`pack_bits`: the first ``b`` bits of every row, as booleans."""
    words = np.ascontiguousarray(words, dtype="<u8")
    if len(words) == 0:
        return np.zeros((0, b), dtype=bool)
    as_bytes = words.view(np.uint8).reshape(len(words), -1)
    return np.unpackbits(as_bytes, axis=1, count=b, bitorder="little").astype(bool)


def _cancel_pairs(R: np.ndarray, zero: int) -> np.ndarray:
    """Rows with every value occurring an even number of times removed (set to ``zero``).

    ``R`` is sorted along its rows; equal neighbours cancel left to right, so a run of equal
    values keeps one copy when its length is odd.
    """
    for j in range(R.shape[1] - 1):
        same = (R[:, j] == R[:, j + 1]) & (R[:, j] != zero)
        R[same, j] = zero
        R[same, j + 1] = zero
    R.sort(axis=1)
    return R


def _merge(root: np.ndarray, u: np.ndarray, w: np.ndarray, zero: int) -> np.ndarray:
    """``root`` after declaring the classes ``u[i]`` and ``w[i]`` equal.

    A merged class is named by its smallest member, or by ``zero`` when it holds zero.
    """
    ids, inv = np.unique(np.concatenate([u, w]), return_inverse=True)
    k = len(u)
    G = sp.coo_matrix((np.ones(k, np.int8), (inv[:k], inv[k:])), shape=(len(ids),) * 2)
    _, comp = connected_components(G, directed=False)
    # ids are ascending and zero is the largest node: the first id of a component is its
    # smallest, and a component holds zero iff its last id is zero
    rep = np.full(comp.max() + 1, -1, dtype=np.int64)
    np.maximum.at(rep, comp, ids)
    has_zero = rep == zero
    smallest = np.full(comp.max() + 1, zero + 1, dtype=np.int64)
    np.minimum.at(smallest, comp, ids)
    name = np.where(has_zero, zero, smallest)
    remap = np.arange(len(root), dtype=np.int64)
    remap[ids] = name[comp]
    return remap[root]


def _eliminate(rows: np.ndarray, order: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Reduced row echelon form over Z2 of relations on ``k`` classes, pivots heaviest first.

    Parameters
    ----------
    rows : (r, w) int array
        Class indices (``k``: absent) of each relation.
    order : (k,) int array
        Classes from the heaviest to the lightest: the pivot preference.
    k : int

    Returns
    -------
    pivots : (p,) int array
        Pivot classes.
    reduced : (p, k) bool array
        Row of each pivot: the pivot and the free classes it equals.
    """
    position = np.empty(k, dtype=np.int64)
    position[order] = np.arange(k)
    bits = np.zeros((len(rows), k + 1), dtype=bool)
    r = np.repeat(np.arange(len(rows)), rows.shape[1])
    c = rows.ravel()
    bits[r, np.where(c < k, position[np.minimum(c, k - 1)], k)] = True
    A = pack_bits(bits[:, :k])
    used = np.zeros(len(A), dtype=bool)
    pivots, pivot_rows = [], []
    for p in range(k):  # over the classes left, a handful on a mesh
        word, bit = divmod(p, 64)
        has = (A[:, word] >> np.uint64(bit)) & np.uint64(1) != 0
        cand = np.flatnonzero(has & ~used)
        if not cand.size:
            continue
        i = int(cand[0])
        used[i] = True
        others = np.flatnonzero(has)
        others = others[others != i]
        A[others] ^= A[i]
        pivots.append(p)
        pivot_rows.append(i)
    reduced = unpack_bits(A[pivot_rows], k)[:, position] if pivots else np.zeros((0, k), bool)
    return order[np.array(pivots, dtype=np.int64)], reduced


def quotient_basis(
    relations: np.ndarray, n: int, weight: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A light basis of ``Z2^n / span(relations)`` and the class of every coordinate vector.

    Parameters
    ----------
    relations : (r, w) int array
        Each row lists coordinates (``-1``: none) whose sum is zero; a coordinate listed twice
        cancels.
    n : int
        Number of coordinates.
    weight : (n,) float array
        Cost of each coordinate: the basis is the lightest one made of coordinate vectors
        (by the greedy choice of a matroid basis).

    Returns
    -------
    basis : (beta,) int array
        Coordinates whose vectors form the basis, lightest first.
    classes : (n, W) uint64 array
        Bit ``i`` (packed as by :func:`pack_bits`) of row ``j``: coordinate ``j``'s vector has
        component ``i`` in the basis.

    Raises
    ------
    QuotientError
        When the relations leave more than :data:`MAX_DENSE_CLASSES` classes to eliminate.
    """
    zero = n
    root = np.arange(n + 1, dtype=np.int64)
    rows = np.where(relations >= 0, relations, zero).astype(np.int64)
    while len(rows):
        R = _cancel_pairs(np.sort(root[rows], axis=1), zero)
        live = (R != zero).sum(axis=1)
        one, two = live == 1, live == 2
        if not (one.any() or two.any()):
            rows = R[live >= 3]
            break
        u = np.concatenate([R[one, 0], R[two, 0]])
        w = np.concatenate([np.full(int(one.sum()), zero), R[two, 1]])
        root = _merge(root, u, w, zero)
        rows = R[live >= 3]
    # the classes left, and the lightest coordinate of each
    col_root = root[:n]
    alive = col_root != zero
    names, cls = np.unique(col_root[alive], return_inverse=True)
    k = len(names)
    if k > MAX_DENSE_CLASSES:
        raise QuotientError(f"{k} classes left after merging, more than {MAX_DENSE_CLASSES}")
    cols = np.flatnonzero(alive)
    by_weight = np.lexsort((cols, weight[cols], cls))
    first = np.ones(len(by_weight), dtype=bool)
    first[1:] = cls[by_weight[1:]] != cls[by_weight[:-1]]
    lightest = cols[by_weight[first]]  # per class, in class order
    class_weight = weight[lightest]
    rows = np.where(rows == zero, k, np.searchsorted(names, np.minimum(rows, names.max(initial=0))))
    heavy_first = np.lexsort((-lightest, -class_weight))
    pivots, reduced = _eliminate(rows, heavy_first, k) if k else (np.zeros(0, np.int64), None)
    free = np.ones(k, dtype=bool)
    free[pivots] = False
    free_cls = np.flatnonzero(free)
    free_cls = free_cls[np.lexsort((lightest[free_cls], class_weight[free_cls]))]
    beta = len(free_cls)
    coords = np.zeros((k, beta), dtype=bool)
    coords[free_cls, np.arange(beta)] = True
    if len(pivots):
        coords[pivots] = reduced[:, free_cls]
    classes = np.zeros((n, max(1, -(-beta // 64))), dtype=np.uint64)
    classes[cols] = pack_bits(coords)[cls]
    return lightest[free_cls], classes
