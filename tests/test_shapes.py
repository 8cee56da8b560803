"""Tests of descriptors.surfaces.shapes: topology of every generator, intrinsic lengths,
determinism,
and the analytic bundle spectra checked against a small self-contained P1 FEM."""

from __future__ import annotations

import igl
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from descriptors.surfaces import shapes
from descriptors.surfaces.sturm_liouville import torus_of_revolution_eigenvalues

# ------------------------------------------------------------------------------------------
# Test-only P1 bundle FEM on an abstract mesh given by faces and edge lengths.
# ------------------------------------------------------------------------------------------


def _sides(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per face side k (opposite corner k): sorted endpoint pair (m, 3, 2) and integer key."""
    n = F.max() + 1
    ends = np.stack([np.roll(F, -1, axis=1), np.roll(F, -2, axis=1)], axis=-1)
    ends = np.sort(ends, axis=-1)
    return ends, ends[..., 0] * n + ends[..., 1]


def _edge_keys(E: np.ndarray, n: int) -> np.ndarray:
    E = np.sort(np.asarray(E), axis=1)
    return E[:, 0] * n + E[:, 1]


def _gauge(F: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Corner signs σ(f, i) for the transition set S (k, 2), by 2-colouring the fans.

    Corners of the same vertex in two faces sharing an edge get equal signs unless the edge is
    in S. Components of the doubled corner graph give a consistent colouring, or none at all
    when S is not a cocycle (then the assertion fails).
    """
    m = len(F)
    n = F.max() + 1
    _, key = _sides(F)
    key = key.ravel()
    in_s = np.isin(key, _edge_keys(S, n)) if len(S) else np.zeros(key.size, bool)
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


def _holonomy(F: np.ndarray, sigma: np.ndarray, loop: np.ndarray) -> int:
    """Holonomy bit of a closed vertex loop: product of σ(f,u)σ(f,v) over its edges."""
    n = F.max() + 1
    _, key = _sides(F)
    key = key.ravel()
    order = np.argsort(key, kind="stable")
    u = np.asarray(loop)
    v = np.roll(u, -1)
    lk = _edge_keys(np.column_stack([u, v]), n)
    pos = np.searchsorted(key[order], lk)
    assert np.all(key[order][np.minimum(pos, key.size - 1)] == lk), "loop uses a non-edge"
    f = order[pos] // 3
    su = sigma[f, np.argmax(F[f] == u[:, None], axis=1)]
    sv = sigma[f, np.argmax(F[f] == v[:, None], axis=1)]
    return int(np.prod(su * sv) < 0)


def _p1_matrices(F: np.ndarray, L: np.ndarray, sigma: np.ndarray) -> tuple[sp.csr_matrix, ...]:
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


def _boundary_vertices(F: np.ndarray) -> np.ndarray:
    E, counts = np.unique(np.sort(_sides(F)[0].reshape(-1, 2), axis=1), axis=0, return_counts=True)
    return np.unique(E[counts == 1])


def _bundle_eigs(F, L, S, k, dirichlet=False):
    sigma = _gauge(F, S)
    A, B = _p1_matrices(F, L, sigma)
    keep = np.ones(A.shape[0], bool)
    if dirichlet:
        keep[_boundary_vertices(F)] = False
    A = A[keep][:, keep].tocsc()
    B = B[keep][:, keep].tocsc()
    vals = spla.eigsh(A, k=k, M=B, sigma=-1.0, which="LM", return_eigenvectors=False)
    return np.sort(vals), sigma


def _transition_set(kind, nx, ny, chi):
    sets = shapes.seam_edges(kind, nx, ny)
    # XOR of the active sets.
    n = 10 * (nx + 1) * (ny + 1)
    keys = [_edge_keys(s, n) for s, c in zip(sets, chi, strict=True) if c]
    if not keys:
        return np.zeros((0, 2), dtype=np.int64)
    allk, cnt = np.unique(np.concatenate(keys), return_counts=True)
    odd = allk[cnt % 2 == 1]
    return np.column_stack([odd // n, odd % n])


# ------------------------------------------------------------------------------------------
# Flat shapes: combinatorics and lengths
# ------------------------------------------------------------------------------------------

FLAT = {
    "torus": (shapes.flat_torus, 0, 0),
    "cylinder": (shapes.flat_cylinder, 0, 2),
    "klein": (shapes.flat_klein_bottle, 0, 0),
    "moebius": (shapes.flat_moebius_strip, 0, 1),
}


def _n_boundary_loops(F):
    E, counts = np.unique(np.sort(_sides(F)[0].reshape(-1, 2), axis=1), axis=0, return_counts=True)
    B = E[counts == 1]
    if len(B) == 0:
        return 0
    n = F.max() + 1
    G = sp.coo_matrix((np.ones(len(B)), (B[:, 0], B[:, 1])), shape=(n, n))
    ncomp, lab = connected_components(G, directed=False)
    return len(np.unique(lab[np.unique(B)]))


@pytest.mark.parametrize("kind", list(FLAT))
@pytest.mark.parametrize("nx,ny", [(3, 4), (4, 6), (7, 10), (5, 8)])
def test_flat_combinatorics_and_lengths(kind, nx, ny):
    make, euler, nbnd = FLAT[kind]
    V, F, L = make(1.3, 0.9, nx, ny)
    assert F.dtype == np.int64 and V.dtype == np.float64 and F.shape == L.shape
    rows = ny if kind in ("torus", "klein") else ny + 1
    assert len(V) == nx * rows == F.max() + 1 and len(F) == 2 * nx * ny
    assert len(np.unique(F.ravel())) == len(V)
    # No two faces on the same vertex triple, no repeated vertex inside a face.
    assert len(np.unique(np.sort(F, axis=1), axis=0)) == len(F)
    assert np.all((F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2]))
    assert igl.is_edge_manifold(F)[0] and np.all(igl.is_vertex_manifold(F))
    ends, key = _sides(F)
    _, cnt = np.unique(key, return_counts=True)
    assert cnt.max() == 2
    assert igl.euler_characteristic(F) == euler
    assert _n_boundary_loops(F) == nbnd
    # Every undirected edge gets a single length from all faces containing it.
    order = np.argsort(key.ravel())
    ks, ls = key.ravel()[order], L.ravel()[order]
    same = ks[1:] == ks[:-1]
    assert np.allclose(ls[1:][same], ls[:-1][same], rtol=0, atol=1e-12)
    assert np.all(L < np.roll(L, 1, axis=1) + np.roll(L, 2, axis=1) - 1e-9)
    # Display coordinates follow the documented index convention.
    i, j = 2, 1
    assert np.allclose(V[i * rows + j], [i * 1.3 / nx, j * 0.9 / ny, 0])


def test_flat_meshes_reject_bad_grids():
    with pytest.raises(ValueError):
        shapes.flat_torus(1, 1, 2, 5)
    with pytest.raises(ValueError):
        shapes.flat_klein_bottle(1, 1, 4, 5)
    with pytest.raises(ValueError):
        shapes.flat_moebius_strip(1, 1, 4, 7)


def test_klein_seam_lengths_unlike_display():
    # Across the flipped seam the display coordinates are wrong, the intrinsic lengths are not.
    V, F, L = shapes.flat_klein_bottle(1.0, 1.0, 4, 4)
    assert not np.allclose(igl.edge_lengths(V, F), L)
    assert np.allclose(np.sort(np.unique(np.round(L, 12))), [0.25, np.sqrt(2) / 4])


@pytest.mark.parametrize(
    "kind,chis",
    [
        ("torus", [(0, 0), (1, 0), (0, 1), (1, 1)]),
        ("cylinder", [(0,), (1,)]),
        ("klein", [(0, 0), (1, 0), (0, 1), (1, 1)]),
        ("moebius", [(0,), (1,)]),
    ],
)
def test_seam_loops_holonomy(kind, chis):
    nx, ny = 6, 8
    _, F, _ = FLAT[kind][0](1.0, 1.0, nx, ny)
    loops = shapes.seam_loops(kind, nx, ny)
    assert len(loops) == len(chis[0])
    for chi in chis:
        sigma = _gauge(F, _transition_set(kind, nx, ny, chi))
        assert [_holonomy(F, sigma, lp) for lp in loops] == list(chi)


def test_klein_other_core_loop_holonomy():
    nx, ny = 6, 8
    _, F, _ = shapes.flat_klein_bottle(1.0, 1.0, nx, ny)
    row0 = np.arange(nx) * ny
    for chi in [(0, 0), (1, 0), (0, 1), (1, 1)]:
        sigma = _gauge(F, _transition_set("klein", nx, ny, chi))
        assert _holonomy(F, sigma, row0) == (chi[0] + chi[1]) % 2


def test_gauge_rejects_non_cocycle():
    _, F, _ = shapes.flat_torus(1.0, 1.0, 5, 5)
    with pytest.raises(AssertionError):
        _gauge(F, np.array([[0, 1]]))


# ------------------------------------------------------------------------------------------
# Analytic spectra against the P1 FEM
# ------------------------------------------------------------------------------------------

K_EIG = 12
RTOL = 0.02


def _check(fem, exact, wrong_list):
    assert np.allclose(fem, exact, rtol=RTOL, atol=1e-6), (fem, exact)
    # P1 on a flat mesh converges from above.
    assert np.all(fem >= exact - 1e-6)
    for wrong in wrong_list:
        if not np.allclose(wrong, exact, rtol=1e-9):
            assert not np.allclose(fem, wrong, rtol=RTOL, atol=1e-6)


def test_flat_torus_spectra():
    a, b, nx, ny = 1.0, 0.7, 60, 42
    _, F, L = shapes.flat_torus(a, b, nx, ny)
    chis = [(0, 0), (1, 0), (0, 1), (1, 1)]
    exact = {c: shapes.flat_torus_eigenvalues(a, b, c, K_EIG) for c in chis}
    for c in chis:
        fem, _ = _bundle_eigs(F, L, _transition_set("torus", nx, ny, c), K_EIG)
        _check(fem, exact[c], [exact[d] for d in chis if d != c])


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_flat_cylinder_spectra(bc):
    a, h, nx, ny = 1.0, 0.6, 60, 36
    _, F, L = shapes.flat_cylinder(a, h, nx, ny)
    exact = {c: shapes.flat_cylinder_eigenvalues(a, h, c, K_EIG, bc) for c in (0, 1)}
    for c in (0, 1):
        fem, _ = _bundle_eigs(
            F, L, _transition_set("cylinder", nx, ny, (c,)), K_EIG, dirichlet=bc == "dirichlet"
        )
        _check(fem, exact[c], [exact[1 - c]])


def test_flat_klein_spectra():
    a, b, nx, ny = 1.0, 0.8, 60, 48
    _, F, L = shapes.flat_klein_bottle(a, b, nx, ny)
    chis = [(0, 0), (1, 0), (0, 1), (1, 1)]
    exact = {c: shapes.flat_klein_bottle_eigenvalues(a, b, c, K_EIG) for c in chis}
    for c in chis:
        fem, _ = _bundle_eigs(F, L, _transition_set("klein", nx, ny, c), K_EIG)
        _check(fem, exact[c], [exact[d] for d in chis if d != c])
    # Also against the naive (wrong) guess "torus spectrum with the same labels".
    assert not np.allclose(exact[(1, 0)], shapes.flat_torus_eigenvalues(a, b, (1, 0), K_EIG))


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_flat_moebius_spectra(bc):
    a, h, nx, ny = 1.5, 0.6, 75, 30
    _, F, L = shapes.flat_moebius_strip(a, h, nx, ny)
    exact = {c: shapes.flat_moebius_eigenvalues(a, h, c, K_EIG, bc) for c in (0, 1)}
    for c in (0, 1):
        fem, _ = _bundle_eigs(
            F, L, _transition_set("moebius", nx, ny, (c,)), K_EIG, dirichlet=bc == "dirichlet"
        )
        _check(fem, exact[c], [exact[1 - c]])


def test_double_cover_identities():
    # The bundles of the Klein bottle with chi[1] fixed together give the torus 2a x b spectrum,
    # the Möbius bundles together give the cylinder of circumference 2a.
    a, b, k = 1.0, 0.8, 40
    for c1 in (0, 1):
        merged = np.sort(
            np.concatenate(
                [shapes.flat_klein_bottle_eigenvalues(a, b, (c0, c1), k) for c0 in (0, 1)]
            )
        )[:k]
        assert np.allclose(merged, shapes.flat_torus_eigenvalues(2 * a, b, (0, c1), k))
    for bc in ("neumann", "dirichlet"):
        merged = np.sort(
            np.concatenate([shapes.flat_moebius_eigenvalues(a, 0.6, c, k, bc) for c in (0, 1)])
        )[:k]
        assert np.allclose(merged, shapes.flat_cylinder_eigenvalues(2 * a, 0.6, 0, k, bc))


def test_analytic_formulas_small_cases():
    assert np.allclose(shapes.flat_torus_eigenvalues(1, 1, (0, 0), 5), [0] + [4 * np.pi**2] * 4)
    assert np.allclose(shapes.flat_torus_eigenvalues(1, 1, (1, 1), 4), [2 * np.pi**2] * 4)
    assert np.allclose(
        shapes.flat_cylinder_eigenvalues(1, 1, 0, 4, "dirichlet"), np.pi**2 * np.array([1, 4, 5, 5])
    )
    assert np.allclose(
        shapes.flat_cylinder_eigenvalues(2, 1, 1, 2, ("neumann", "dirichlet")),
        [(np.pi / 2) ** 2 + (np.pi / 2) ** 2] * 2,
    )
    # Trivial Klein bottle: constants, then x-only functions of period a.
    ev = shapes.flat_klein_bottle_eigenvalues(1.0, 0.1, (0, 0), 3)
    assert np.allclose(ev, [0, 4 * np.pi**2, 4 * np.pi**2])


# ------------------------------------------------------------------------------------------
# Torus of revolution: mesh, loops, and the 2-D FEM against the Sturm–Liouville reference
# ------------------------------------------------------------------------------------------


def _signed_volume(V, F):
    P = V[F]
    return np.einsum("ij,ij->", P[:, 0], np.cross(P[:, 1], P[:, 2])) / 6


def test_torus_of_revolution_mesh():
    R, r, nu, nv = 1.0, 0.4, 30, 12
    V, F = shapes.torus_of_revolution(R, r, nu, nv)
    assert V.shape == (nu * nv, 3) and F.shape == (2 * nu * nv, 3) and F.dtype == np.int64
    shapes.check_closed_manifold(F, 0)
    vol = 2 * np.pi**2 * R * r**2
    assert 0.9 * vol < _signed_volume(V, F) < vol
    i, j = 3, 5
    u, v = 2 * np.pi * i / nu, 2 * np.pi * j / nv
    assert np.allclose(
        V[i * nv + j],
        [(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)],
    )
    par, mer = shapes.torus_loops(nu, nv)
    assert np.allclose(np.hypot(V[par, 0], V[par, 1]), R + r) and np.allclose(V[par, 2], 0)
    assert np.allclose(V[mer, 1], 0) and np.allclose(np.hypot(V[mer, 0] - R, V[mer, 2]), r)


def test_torus_of_revolution_bundles_match_sturm_liouville():
    R, r, nu, nv = 1.0, 0.4, 90, 36
    V, F = shapes.torus_of_revolution(R, r, nu, nv)
    L = igl.edge_lengths(V, F)
    par, mer = shapes.torus_loops(nu, nv)
    # Transition sets: the meridian circle is crossed by the parallel, and vice versa.
    S_par = np.column_stack([mer, np.roll(mer, -1)])
    S_mer = np.column_stack([par, np.roll(par, -1)])
    k = 10
    for chi in [(0, 0), (1, 0), (0, 1), (1, 1)]:
        S = np.concatenate(
            [s for s, c in zip((S_par, S_mer), chi, strict=True) if c]
            or [np.zeros((0, 2), np.int64)]
        )
        fem, sigma = _bundle_eigs(F, L, S, k)
        assert [_holonomy(F, sigma, par), _holonomy(F, sigma, mer)] == list(chi)
        ref = torus_of_revolution_eigenvalues(R, r, chi, k, n_elements=64, order=3)
        assert np.allclose(fem, ref, rtol=0.02, atol=1e-6), (chi, fem, ref)


# ------------------------------------------------------------------------------------------
# Sphere, genus surfaces, variants
# ------------------------------------------------------------------------------------------


def test_sphere():
    V, F = shapes.sphere(3)
    assert len(V) == 642 and len(F) == 1280
    shapes.check_closed_manifold(F, 2)
    assert np.allclose(np.linalg.norm(V, axis=1), 1)
    assert _signed_volume(V, F) > 0.95 * 4 / 3 * np.pi
    V2, _ = shapes.sphere(target_vertices=643)
    assert len(V2) == 2562


@pytest.mark.parametrize("genus", [1, 2, 3, 4])
def test_genus_surface_topology(genus):
    V, F = shapes.genus_surface(genus, 14)
    assert V.dtype == np.float64 and F.dtype == np.int64 and F.max() + 1 == len(V)
    shapes.check_closed_manifold(F, 2 - 2 * genus)
    assert _signed_volume(V, F) > 0
    assert len(np.unique(np.round(V, 9), axis=0)) == len(V)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert np.linalg.norm(n, axis=1).min() > 0


def test_genus_surface_size_and_errors():
    V, _ = shapes.genus_surface(1, 20)
    assert 1500 < len(V) < 3000
    with pytest.raises(ValueError, match="resolution"):
        shapes.genus_surface(2, 3)
    with pytest.raises(ValueError):
        shapes.genus_surface(0, 20)


def test_genus_surface_seed_determinism_and_remesh():
    V1, F1 = shapes.genus_surface(2, 16, seed=7)
    V2, F2 = shapes.genus_surface(2, 16, seed=7)
    V3, F3 = shapes.genus_surface(2, 16, seed=8)
    assert np.array_equal(V1, V2) and np.array_equal(F1, F2)
    shapes.check_closed_manifold(F3, -2)
    assert len(V1) != len(V3) or not np.allclose(V1, V3)
    # The same surface: all vertices lie near the zero set of the implicit function.
    f, _ = shapes.implicit_genus_function(2)
    assert np.abs(f(V3)).max() < 0.02


def _same_connectivity(F1, F2):
    return F1.shape == F2.shape and np.array_equal(
        np.unique(np.sort(F1, axis=1), axis=0), np.unique(np.sort(F2, axis=1), axis=0)
    )


def test_remesh_changes_connectivity_keeps_topology():
    V, F = shapes.genus_surface(2, 14)
    V1, F1 = shapes.remesh(V, F, seed=1)
    V2, F2 = shapes.remesh(V, F, seed=1)
    V3, F3 = shapes.remesh(V, F, seed=2)
    assert np.array_equal(F1, F2) and np.array_equal(V1, V2)
    shapes.check_closed_manifold(F1, -2)
    shapes.check_closed_manifold(F3, -2)
    assert not _same_connectivity(F1, F3)
    assert abs(len(F1) - len(F)) <= 0.05 * len(F)
    # Connectivity really differs from the input: most faces are new vertex triples.
    tree = {tuple(np.round(p, 9)) for p in V}
    kept = sum(tuple(np.round(p, 9)) in tree for p in V1)
    assert kept < 0.9 * len(V1)
    # Geometry preserved: area within 2 %.
    area = igl.doublearea(V, F).sum()
    assert abs(igl.doublearea(V1, F1).sum() - area) < 0.02 * area


def test_remesh_sphere_projection():
    V, F = shapes.sphere(2)
    V1, F1 = shapes.remesh(V, F, seed=3, project=lambda P: P / np.linalg.norm(P, axis=1)[:, None])
    shapes.check_closed_manifold(F1, 2)
    assert np.allclose(np.linalg.norm(V1, axis=1), 1)
    assert not _same_connectivity(F, F1)


def test_rigid_motion_scale_noise_bend():
    V, F = shapes.genus_surface(1, 14)
    W = shapes.rigid_motion(V, seed=4)
    assert np.allclose(W, shapes.rigid_motion(V, seed=4))
    assert not np.allclose(W, shapes.rigid_motion(V, seed=5))
    dV = np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1)
    dW = np.linalg.norm(W[F[:, 0]] - W[F[:, 1]], axis=1)
    assert np.allclose(dV, dW)
    assert not np.allclose(W.mean(axis=0), V.mean(axis=0))
    assert np.allclose(shapes.scale(V, 2.5), 2.5 * V)
    N1 = shapes.add_noise(V, F, 0.1, seed=1)
    assert np.array_equal(N1, shapes.add_noise(V, F, 0.1, seed=1))
    h = igl.edge_lengths(V, F).mean()
    disp = np.linalg.norm(N1 - V, axis=1)
    assert 0.05 * h < disp.mean() < 0.15 * h
    normals = igl.per_vertex_normals(V, F)
    assert np.allclose(np.abs(np.einsum("ij,ij->i", N1 - V, normals)), disp)


def test_bend_is_near_isometric():
    V, F = shapes.genus_surface(3, 14)
    B = shapes.bend(V, 0.3)
    assert np.array_equal(shapes.bend(V, 0.0), V)
    # Far from rigid, yet edge lengths change by at most ~amount * thickness.
    assert np.abs(B - V).max() > 0.3
    l0, l1 = igl.edge_lengths(V, F), igl.edge_lengths(B, F)
    assert np.abs(l1 / l0 - 1).max() < 0.3 * 0.4
    a0, a1 = igl.doublearea(V, F).sum(), igl.doublearea(B, F).sum()
    assert abs(a1 - a0) < 0.01 * a0


@pytest.mark.parametrize(
    "kind,chi", [("klein", (1, 0)), ("klein", (0, 1)), ("moebius", (1,)), ("moebius", (0,))]
)
def test_flat_nonorientable_spectra_converge_quadratically(kind, chi):
    # A wrong formula would leave an error that does not shrink like h².
    make, ev = {
        "klein": (shapes.flat_klein_bottle, shapes.flat_klein_bottle_eigenvalues),
        "moebius": (shapes.flat_moebius_strip, shapes.flat_moebius_eigenvalues),
    }[kind]
    errs = []
    for n in (16, 32):
        _, F, L = make(1.0, 0.8, n, n)
        fem, _ = _bundle_eigs(F, L, _transition_set(kind, n, n, chi), 8)
        exact = ev(1.0, 0.8, chi if kind == "klein" else chi[0], 8)
        errs.append(np.max(np.abs(fem - exact) / np.maximum(exact, 1.0)))
    assert 3.0 < errs[0] / errs[1] < 5.0
