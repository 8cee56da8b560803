"""The Lagrange P1–P3 reference element on a triangle.

Local matrices come from each face's three edge lengths only (the intrinsic metric), using
exact integration of polynomials in barycentric coordinates ``(λ_0, λ_1, λ_2)``.

Local nodes, in this order (the order of every per-face array of the discretization):
the three corners; for P2 one node per edge, edge ``k`` opposite corner ``k``; for P3 two
nodes per edge (edge ``k`` between corners ``p = k + 1`` and ``q = k + 2``, the node nearer
``p`` first), then one interior (bubble) node.

Another element (e.g. P1/P2 on tetrahedra) is a sibling module with the same functions:
its lattice nodes, basis, reference tensors, local matrices from the cell's edge lengths,
and :func:`node_gauge` for its own node layout.
"""

from __future__ import annotations

from functools import cache
from math import factorial

import numpy as np

from descriptors.mesh.measure import face_areas_from_lengths

ORDERS = (1, 2, 3)


def check_order(order: int) -> None:
    """Refuse an element order this element does not have (``ValueError``)."""
    if order not in ORDERS:
        raise ValueError(f"element order must be one of {ORDERS}, got {order}")


def n_local_nodes(order: int) -> int:
    """Number of local nodes of the element of ``order``: ``(order + 1)(order + 2) / 2``."""
    return (order + 1) * (order + 2) // 2


def _lattice_nodes(order: int) -> list[tuple[int, int, int]]:
    """Barycentric multi-indices of the local nodes in the local order."""
    n = order
    nodes = [(n, 0, 0), (0, n, 0), (0, 0, n)]
    if n == 2:
        nodes += [(0, 1, 1), (1, 0, 1), (1, 1, 0)]  # edge k is opposite corner k
    elif n == 3:
        for k in range(3):
            p, q = (k + 1) % 3, (k + 2) % 3
            for near_p in (True, False):  # node nearer corner p first
                a = [0, 0, 0]
                a[p], a[q] = (2, 1) if near_p else (1, 2)
                nodes.append(tuple(a))
        nodes.append((1, 1, 1))
    return nodes


def node_barycentrics(order: int) -> np.ndarray:
    """Barycentric coordinates of the local nodes of ``order``, (nl, 3), in the local order."""
    check_order(order)
    return np.array(_lattice_nodes(order), dtype=np.float64) / order


def _poly_mul(p: dict, q: dict) -> dict:
    out: dict = {}
    for ea, ca in p.items():
        for eb, cb in q.items():
            e = (ea[0] + eb[0], ea[1] + eb[1], ea[2] + eb[2])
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
    """∫_T p(λ) dA / area(T), exact: ∫ λ^α dA = 2A α! / (|α| + 2)!."""
    return sum(
        c * 2.0 * factorial(e[0]) * factorial(e[1]) * factorial(e[2]) / factorial(sum(e) + 2)
        for e, c in p.items()
    )


def lagrange_basis(order: int) -> list[dict]:
    """Lagrange basis of ``order`` in the local node order, as polynomials in barycentrics.

    Each polynomial is a dict mapping exponents ``(i, j, k)`` of ``(λ_0, λ_1, λ_2)`` to
    coefficients.
    """
    basis = []
    for alpha in _lattice_nodes(order):
        phi = {(0, 0, 0): 1.0}
        for a in range(3):
            for j in range(alpha[a]):
                e = [0, 0, 0]
                e[a] = 1
                # factor (order λ_a − j) / (j + 1)
                phi = _poly_mul(phi, {tuple(e): order / (j + 1), (0, 0, 0): -j / (j + 1)})
        basis.append(phi)
    return basis


@cache
def reference_tensors(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Geometry-free parts of the local matrices.

    Returns
    -------
    R : (3, 3, nl, nl) array
        ``R[a, b, p, q] = ∫ ∂_a φ_p ∂_b φ_q dA / area``, derivatives in barycentric λ_a.
    Mref : (nl, nl) array
        ``∫ φ_p φ_q dA / area``.
    """
    check_order(order)
    basis = lagrange_basis(order)
    nl = len(basis)
    d = [[_poly_diff(phi, a) for a in range(3)] for phi in basis]
    R = np.zeros((3, 3, nl, nl))
    Mref = np.zeros((nl, nl))
    for p in range(nl):
        for q in range(nl):
            Mref[p, q] = _poly_integral(_poly_mul(basis[p], basis[q]))
            for a in range(3):
                for b in range(3):
                    R[a, b, p, q] = _poly_integral(_poly_mul(d[p][a], d[q][b]))
    R.setflags(write=False)
    Mref.setflags(write=False)
    return R, Mref


def local_matrices(
    L: np.ndarray, order: int, area: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and mass matrices of every face from its edge lengths.

    With barycentric gradients, area·∇λ_a·∇λ_a = l_a²/(4A) and, for a ≠ b with c the third
    index, area·∇λ_a·∇λ_b = (l_c² − l_a² − l_b²)/(8A).

    Parameters
    ----------
    L : (m, 3) array
        Edge lengths, ``L[f, i]`` opposite corner ``i``.
    order : {1, 2, 3}
    area : (m,) array, optional
        Face areas, when already computed from ``L`` by
        :func:`~descriptors.mesh.measure.face_areas_from_lengths`.

    Returns
    -------
    K, M : (m, nl, nl) arrays
    """
    R, Mref = reference_tensors(order)
    if area is None:
        area = face_areas_from_lengths(L)
    l2 = L**2
    G = np.empty((len(L), 3, 3))
    for a in range(3):
        G[:, a, a] = l2[:, a] / (4 * area)
        b, c = (a + 1) % 3, (a + 2) % 3
        G[:, a, b] = G[:, b, a] = (l2[:, c] - l2[:, a] - l2[:, b]) / (8 * area)
    K = np.einsum("fab,abpq->fpq", G, R, optimize=True)
    M = area[:, None, None] * Mref[None]
    return K, M


def node_gauge(corner: np.ndarray, edge: np.ndarray | None, order: int) -> np.ndarray:
    """A gauge on every local node from one at the corners and one per edge.

    Each of an edge's nodes takes the edge's value; the bubble node, which lies in one face
    only, takes 1.

    Parameters
    ----------
    corner : (m, 3) array
        Value at the vertex nodes, ``corner[f, i]`` at corner ``i`` of face ``f``.
    edge : (m, 3) array or None
        Value at the nodes of the edge opposite corner ``i``; unused (may be ``None``) for P1.
    order : {1, 2, 3}

    Returns
    -------
    (m, nl) array, of the dtype of ``corner`` and ``edge``
    """
    if order == 1:
        return corner
    if order == 2:
        return np.hstack([corner, edge])
    return np.hstack([corner, np.repeat(edge, 2, axis=1), np.ones((len(corner), 1))])
