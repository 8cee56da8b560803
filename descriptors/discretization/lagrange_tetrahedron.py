"""The Lagrange P1 and P2 reference element on a tetrahedron.

Local matrices come from each cell's six edge lengths only (the intrinsic metric), using exact
integration of polynomials in barycentric coordinates ``(λ_0, λ_1, λ_2, λ_3)``:
``∫ λ^α dV = 6 V α! / (|α| + 3)!``.

Local nodes, in this order (the order of every per-cell array of the discretization): the four
corners; for P2 one node per edge, edge ``k`` joining the corners ``LOCAL_EDGES[k]`` of
:mod:`descriptors.topology.tetrahedra`. P1 basis ``λ_i``; P2 ``λ_i (2 λ_i − 1)`` at the corners
and ``4 λ_a λ_b`` on the edges.
"""

from __future__ import annotations

from functools import cache
from math import factorial

import numpy as np

from descriptors.mesh.solid_measure import volumes_from_lengths
from descriptors.topology.tetrahedra import LOCAL_EDGES

ORDERS = (1, 2)


def check_order(order: int) -> None:
    """Refuse an element order this element does not have (``ValueError``)."""
    if order not in ORDERS:
        raise ValueError(f"tetrahedral element order must be one of {ORDERS}, got {order}")


def n_local_nodes(order: int) -> int:
    """Number of local nodes of the element of ``order``: 4 (P1) or 10 (P2)."""
    return (order + 1) * (order + 2) * (order + 3) // 6


def _unit(a: int) -> tuple[int, int, int, int]:
    e = [0, 0, 0, 0]
    e[a] = 1
    return tuple(e)


def _poly_mul(p: dict, q: dict) -> dict:
    out: dict = {}
    for ea, ca in p.items():
        for eb, cb in q.items():
            e = tuple(x + y for x, y in zip(ea, eb, strict=True))
            out[e] = out.get(e, 0.0) + ca * cb
    return out


def _poly_diff(p: dict, a: int) -> dict:
    out: dict = {}
    for e, c in p.items():
        if e[a]:
            f = list(e)
            f[a] -= 1
            out[tuple(f)] = out.get(tuple(f), 0.0) + c * e[a]
    return out


def _poly_integral(p: dict) -> float:
    """``∫_T p(λ) dV / V(T)``, exact."""
    total = 0.0
    for e, c in p.items():
        num = 6.0
        for x in e:
            num *= factorial(x)
        total += c * num / factorial(sum(e) + 3)
    return total


def lagrange_basis(order: int) -> list[dict]:
    """The basis polynomials in local node order, as dicts ``exponents -> coefficient``."""
    check_order(order)
    if order == 1:
        return [{_unit(a): 1.0} for a in range(4)]
    corners = [{tuple(2 * x for x in _unit(a)): 2.0, _unit(a): -1.0} for a in range(4)]
    edges = [{tuple(np.add(_unit(a), _unit(b)).tolist()): 4.0} for a, b in LOCAL_EDGES]
    return corners + edges


@cache
def reference_tensors(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Geometry-free parts of the local matrices.

    Returns
    -------
    R : (4, 4, nl, nl) array
        ``R[a, b, p, q] = ∫ ∂_a φ_p ∂_b φ_q dV / V``, derivatives in barycentric λ_a.
    Mref : (nl, nl) array
        ``∫ φ_p φ_q dV / V``.
    """
    basis = lagrange_basis(order)
    nl = len(basis)
    d = [[_poly_diff(phi, a) for a in range(4)] for phi in basis]
    R = np.zeros((4, 4, nl, nl))
    Mref = np.zeros((nl, nl))
    for p in range(nl):
        for q in range(nl):
            Mref[p, q] = _poly_integral(_poly_mul(basis[p], basis[q]))
            for a in range(4):
                for b in range(4):
                    R[a, b, p, q] = _poly_integral(_poly_mul(d[p][a], d[q][b]))
    R.setflags(write=False)
    Mref.setflags(write=False)
    return R, Mref


def metric_entries(L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct entries of :func:`barycentric_metric`: its diagonal and its six others.

    The inverse of the Gram matrix of the edge vectors from corner 0
    (:func:`~descriptors.mesh.solid_measure.cell_gram`) is its adjugate over its determinant,
    written out for a symmetric 3 × 3 matrix: exactly symmetric, and without a batched LAPACK
    call per cell.

    Returns
    -------
    diagonal : (m, 4) float64 array
        ``∇λ_a · ∇λ_a``.
    off : (m, 6) float64 array
        ``∇λ_a · ∇λ_b`` for the corners ``(a, b) = LOCAL_EDGES[k]`` of column ``k``.
    """
    l2 = np.asarray(L, dtype=np.float64) ** 2
    g00, g11, g22 = l2[:, 0], l2[:, 1], l2[:, 2]  # |v1 − v0|², |v2 − v0|², |v3 − v0|²
    g01 = 0.5 * (g00 + g11 - l2[:, 3])
    g02 = 0.5 * (g00 + g22 - l2[:, 4])
    g12 = 0.5 * (g11 + g22 - l2[:, 5])
    a00, a11, a22 = g11 * g22 - g12 * g12, g00 * g22 - g02 * g02, g00 * g11 - g01 * g01
    a01, a02, a12 = g02 * g12 - g01 * g22, g01 * g12 - g02 * g11, g01 * g02 - g00 * g12
    inv_det = 1.0 / (g00 * a00 + g01 * a01 + g02 * a02)
    i00, i11, i22 = a00 * inv_det, a11 * inv_det, a22 * inv_det
    i01, i02, i12 = a01 * inv_det, a02 * inv_det, a12 * inv_det
    # ∇λ_0 = −Σ_i ∇λ_i
    r1, r2, r3 = i00 + i01 + i02, i01 + i11 + i12, i02 + i12 + i22
    diagonal = np.column_stack([r1 + r2 + r3, i00, i11, i22])
    off = np.column_stack([-r1, -r2, -r3, i01, i02, i12])
    return diagonal, off


def barycentric_metric(L: np.ndarray) -> np.ndarray:
    """``W[c, a, b] = ∇λ_a · ∇λ_b`` in every cell, from its edge lengths.

    The gradients of ``λ_1, λ_2, λ_3`` are the dual basis of the edge vectors from corner 0,
    so their dot products are the inverse of those vectors' Gram matrix
    (:func:`~descriptors.mesh.solid_measure.cell_gram`); ``∇λ_0 = −Σ_i ∇λ_i``.

    Returns
    -------
    (m, 4, 4) float64 array
    """
    diagonal, off = metric_entries(L)
    W = np.empty((len(diagonal), 4, 4))
    idx = np.arange(4)
    W[:, idx, idx] = diagonal
    W[:, LOCAL_EDGES[:, 0], LOCAL_EDGES[:, 1]] = off
    W[:, LOCAL_EDGES[:, 1], LOCAL_EDGES[:, 0]] = off
    return W


def local_matrices(
    L: np.ndarray, order: int, volume: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and mass matrices of every cell from its edge lengths.

    Parameters
    ----------
    L : (m, 6) array
        Edge lengths, ``L[c, k]`` of the edge joining corners ``LOCAL_EDGES[k]``.
    order : {1, 2}
    volume : (m,) array, optional
        Cell volumes, when already computed from ``L``.

    Returns
    -------
    K, M : (m, nl, nl) arrays
    """
    check_order(order)
    if volume is None:
        volume = volumes_from_lengths(L)
    W = volume[:, None, None] * barycentric_metric(L)
    R, Mref = reference_tensors(order)
    # P1: ∂_a λ_p = δ_ap, so the stiffness is the scaled metric itself
    K = W if order == 1 else np.einsum("cab,abpq->cpq", W, R, optimize=True)
    M = volume[:, None, None] * Mref[None]
    return K, M


def node_gauge(T: np.ndarray, corner: np.ndarray, order: int) -> np.ndarray:
    """A gauge on every local node from one at the corners.

    An edge node takes the value at the edge's end of lower vertex index: across a triangle
    both ends of an edge on it change by the same factor, so the edge's nodes then change with
    them, and the choice of the same end in every cell keeps the factor between two nodes a
    function of the nodes alone.

    Parameters
    ----------
    T : (m, 4) int array
    corner : (m, 4) array
        Value at the corner nodes.
    order : {1, 2}

    Returns
    -------
    (m, nl) array, of the dtype of ``corner``
    """
    if order == 1:
        return corner
    a, b = LOCAL_EDGES[:, 0], LOCAL_EDGES[:, 1]
    lower = np.where(T[:, a] < T[:, b], a, b)
    return np.hstack([corner, np.take_along_axis(corner, lower, axis=1)])
