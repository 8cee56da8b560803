"""Test-only references for the tests of descriptors.surfaces.

A small self-contained P1 bundle FEM on an abstract mesh given by faces and edge lengths (its
own gauge, holonomy and matrices, so the exact spectra are checked independently of
``descriptors``), and the signed volume of a closed mesh.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from descriptors.surfaces.seams import seam_edges


def sides(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per face side k (opposite corner k): sorted endpoint pair (m, 3, 2) and integer key."""
    n = F.max() + 1
    ends = np.stack([np.roll(F, -1, axis=1), np.roll(F, -2, axis=1)], axis=-1)
    ends = np.sort(ends, axis=-1)
    return ends, ends[..., 0] * n + ends[..., 1]


def edge_keys(E: np.ndarray, n: int) -> np.ndarray:
    """Integer key of each undirected edge (vertex pair) of a mesh with fewer than n vertices."""
    E = np.sort(np.asarray(E), axis=1)
    return E[:, 0] * n + E[:, 1]


def gauge(F: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Corner signs σ(f, i) for the transition set S (k, 2), by 2-colouring the fans.

    Corners of the same vertex in two faces sharing an edge get equal signs unless the edge is
    in S. Components of the doubled corner graph give a consistent colouring, or none at all
    when S is not a cocycle (then the assertion fails).
    """
    m = len(F)
    n = F.max() + 1
    _, key = sides(F)
    key = key.ravel()
    in_s = np.isin(key, edge_keys(S, n)) if len(S) else np.zeros(key.size, bool)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    first = np.flatnonzero(ks[:-1] == ks[1:])
    p, q = order[first], order[first + 1]  # pairs of sides (face*3 + corner)
    rows, cols, flips = [], [], []
    for shift in (1, 2):
        # Endpoint at corner (k + shift) % 3 of face f, matched by vertex id in face g.
        fp, kp = divmod(p, 3)
        fq, kq = divmod(q, 3)
        cp = (kp + shift) % 3
        v = F[fp, cp]
        cq = np.argmax(F[fq] == v[:, None], axis=1)
        rows.append(3 * fp + cp)
        cols.append(3 * fq + cq)
        flips.append(in_s[p].astype(int))
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    s = np.concatenate(flips)
    N = 3 * m
    A = sp.coo_matrix(
        (
            np.ones(4 * r.size),
            (
                np.concatenate([r, r + N, r, r + N]),
                np.concatenate([c + N * s, c + N * (1 - s), c + N * s, c + N * (1 - s)]),
            ),
        ),
        shape=(2 * N, 2 * N),
    )
    _, lab = connected_components(A, directed=False)
    assert np.all(lab[:N] != lab[N:]), "transition set is not a cocycle"
    return np.where(lab[:N] < lab[N:], 1.0, -1.0).reshape(m, 3)


def holonomy(F: np.ndarray, sigma: np.ndarray, loop: np.ndarray) -> int:
    """Holonomy bit of a closed vertex loop: product of σ(f,u)σ(f,v) over its edges."""
    n = F.max() + 1
    _, key = sides(F)
    key = key.ravel()
    order = np.argsort(key, kind="stable")
    u = np.asarray(loop)
    v = np.roll(u, -1)
    lk = edge_keys(np.column_stack([u, v]), n)
    pos = np.searchsorted(key[order], lk)
    assert np.all(key[order][np.minimum(pos, key.size - 1)] == lk), "loop uses a non-edge"
    f = order[pos] // 3
    su = sigma[f, np.argmax(F[f] == u[:, None], axis=1)]
    sv = sigma[f, np.argmax(F[f] == v[:, None], axis=1)]
    return int(np.prod(su * sv) < 0)


def p1_matrices(F: np.ndarray, L: np.ndarray, sigma: np.ndarray) -> tuple[sp.csr_matrix, ...]:
    """Signed P1 stiffness (cotangent weights from lengths) and consistent mass."""
    l2 = L**2
    s = L.sum(axis=1) / 2
    area = np.sqrt(s * (s - L[:, 0]) * (s - L[:, 1]) * (s - L[:, 2]))
    cot = (np.roll(l2, -1, axis=1) + np.roll(l2, -2, axis=1) - l2) / (4 * area[:, None])
    K = np.zeros((len(F), 3, 3))
    for k in range(3):  # corner k's angle weighs the opposite edge (k+1, k+2)
        i, j = (k + 1) % 3, (k + 2) % 3
        K[:, i, j] = K[:, j, i] = -cot[:, k] / 2
    K[:, range(3), range(3)] = -K.sum(axis=2)
    M = area[:, None, None] / 12 * (np.ones((3, 3)) + np.eye(3))
    ss = sigma[:, :, None] * sigma[:, None, :]
    r = np.broadcast_to(F[:, :, None], K.shape).ravel()
    c = np.broadcast_to(F[:, None, :], K.shape).ravel()
    n = F.max() + 1
    A = sp.csr_matrix(((ss * K).ravel(), (r, c)), shape=(n, n))
    B = sp.csr_matrix(((ss * M).ravel(), (r, c)), shape=(n, n))
    return A, B


def boundary_vertices(F: np.ndarray) -> np.ndarray:
    """Vertices on an edge that has a single face."""
    E, counts = np.unique(np.sort(sides(F)[0].reshape(-1, 2), axis=1), axis=0, return_counts=True)
    return np.unique(E[counts == 1])


def bundle_eigs(F, L, S, k, dirichlet=False):
    """First k P1 eigenvalues of the bundle with transition set S, and its corner signs."""
    sigma = gauge(F, S)
    A, B = p1_matrices(F, L, sigma)
    keep = np.ones(A.shape[0], bool)
    if dirichlet:
        keep[boundary_vertices(F)] = False
    A = A[keep][:, keep].tocsc()
    B = B[keep][:, keep].tocsc()
    vals = spla.eigsh(A, k=k, M=B, sigma=-1.0, which="LM", return_eigenvectors=False)
    return np.sort(vals), sigma


def transition_set(kind, nx, ny, chi):
    """Transition set (k, 2) of the bundle χ of a flat shape: XOR of its label bits' seams."""
    sets = seam_edges(kind, nx, ny)
    n = 10 * (nx + 1) * (ny + 1)
    keys = [edge_keys(s, n) for s, c in zip(sets, chi, strict=True) if c]
    if not keys:
        return np.zeros((0, 2), dtype=np.int64)
    allk, cnt = np.unique(np.concatenate(keys), return_counts=True)
    odd = allk[cnt % 2 == 1]
    return np.column_stack([odd // n, odd % n])


def signed_volume(V, F):
    """Volume enclosed by a closed mesh, positive for outward-oriented faces."""
    P = V[F]
    return np.einsum("ij,ij->", P[:, 0], np.cross(P[:, 1], P[:, 2])) / 6
