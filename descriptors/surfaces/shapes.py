"""Synthetic shapes with known topology (and, for flat ones, known bundle spectra).

Everything here is deterministic (randomness only through ``numpy.random.Generator`` seeded by
the caller) and needs no downloads.

Flat shapes (intrinsic)
-----------------------
``flat_torus``, ``flat_cylinder``, ``flat_klein_bottle`` and ``flat_moebius_strip`` return
``(V, F, L)``: an *abstract* triangulation of an ``nx × ny`` grid of a rectangle with sides
identified. ``L[f, i]`` is the length of the edge opposite corner ``i`` of face ``f`` (between
``F[f, (i+1) % 3]`` and ``F[f, (i+2) % 3]``, the ``igl.edge_lengths`` convention) measured in the
rectangle; ``V`` holds the rectangle coordinates of the vertices for display only (it cannot give
the right lengths of edges that cross a glued side). Every grid cell
``(i, j), (i+1, j), (i+1, j+1), (i, j+1)`` (taken in the rectangle, before gluing) is split along
the diagonal ``(i, j)–(i+1, j+1)`` into the faces ``[00, 10, 11]`` and ``[00, 11, 01]``.

Bundle labels χ of the flat shapes are holonomy bits along the reference loops returned by
:func:`seam_loops` (χ[i] = 1 when a section changes sign once transported along loop i);
:func:`seam_edges` gives a transition set (a set of primal edges, DESIGN §2) for each label.

Embedded shapes
---------------
``torus_of_revolution``, ``sphere``, ``genus_surface`` (implicit surface, marching cubes) and the
variants ``bend``, ``add_noise``, ``remesh``, ``rigid_motion``, ``scale`` for retrieval test sets.
"""

from __future__ import annotations

from collections.abc import Callable

import igl
import numpy as np
import scipy.spatial
from skimage import measure

__all__ = [
    "flat_torus",
    "flat_cylinder",
    "flat_klein_bottle",
    "flat_moebius_strip",
    "flat_torus_eigenvalues",
    "flat_cylinder_eigenvalues",
    "flat_klein_bottle_eigenvalues",
    "flat_moebius_eigenvalues",
    "seam_loops",
    "seam_edges",
    "torus_of_revolution",
    "torus_loops",
    "sphere",
    "genus_surface",
    "implicit_genus_function",
    "check_closed_manifold",
    "bend",
    "add_noise",
    "remesh",
    "rigid_motion",
    "scale",
]

FLAT_KINDS = ("torus", "cylinder", "klein", "moebius")


# ---------------------------------------------------------------------------------------------
# Abstract flat triangulations
# ---------------------------------------------------------------------------------------------


def _grid_cells(ncx: int, ncy: int) -> tuple[np.ndarray, np.ndarray]:
    """Unwrapped grid-node indices (I, J), each (2·ncx·ncy, 3), of the two triangles per cell."""
    i, j = np.meshgrid(np.arange(ncx), np.arange(ncy), indexing="ij")
    i = i.ravel()
    j = j.ravel()
    # Corner patterns of the faces [00, 10, 11] and [00, 11, 01].
    di = np.array([[0, 1, 1], [0, 1, 0]])
    dj = np.array([[0, 0, 1], [0, 1, 1]])
    I = (i[:, None, None] + di[None]).reshape(-1, 3)
    J = (j[:, None, None] + dj[None]).reshape(-1, 3)
    return I, J


def _rectangle_lengths(I: np.ndarray, J: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """Edge lengths opposite each corner, measured in the unwrapped rectangle."""
    P = np.stack([I * dx, J * dy], axis=-1).astype(float)
    return np.linalg.norm(np.roll(P, -1, axis=1) - np.roll(P, -2, axis=1), axis=-1)


def _display_vertices(nx: int, nrow: int, dx: float, dy: float) -> np.ndarray:
    i, j = np.meshgrid(np.arange(nx), np.arange(nrow), indexing="ij")
    return np.column_stack([i.ravel() * dx, j.ravel() * dy, np.zeros(i.size)])


def _check_grid(nx: int, ny: int, even_ny: bool = False) -> None:
    if nx < 3 or ny < 3:
        raise ValueError(f"need nx, ny >= 3 for a valid triangulation, got {nx}, {ny}")
    if even_ny and ny % 2:
        raise ValueError(f"ny must be even (the flip y -> h - y needs a middle row), got {ny}")


def flat_torus(a: float, b: float, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat torus ``[0, a] × [0, b]`` with ``(0, y) ~ (a, y)`` and ``(x, 0) ~ (x, b)``.

    Vertex ``(i, j)`` (``i < nx`` along x, ``j < ny`` along y) has index ``i*ny + j``.

    Parameters
    ----------
    a, b : float
        Side lengths (circumferences of the two loops).
    nx, ny : int
        Cells along x and y (at least 3).

    Returns
    -------
    V : numpy.ndarray
        (nx·ny, 3) rectangle coordinates ``(i a/nx, j b/ny, 0)``, for display only.
    F : numpy.ndarray
        (2·nx·ny, 3) int64 faces.
    L : numpy.ndarray
        (2·nx·ny, 3) intrinsic edge lengths (opposite each corner).

    Notes
    -----
    Spectrum of the bundle χ = (χ1, χ2) (holonomy χ1 along x, χ2 along y, see
    :func:`seam_loops`): ``λ = 4π²((m + χ1/2)²/a² + (n + χ2/2)²/b²)``, ``m, n ∈ Z``
    (see :func:`flat_torus_eigenvalues`).
    """
    _check_grid(nx, ny)
    I, J = _grid_cells(nx, ny)
    F = (I % nx) * ny + (J % ny)
    L = _rectangle_lengths(I, J, a / nx, b / ny)
    return _display_vertices(nx, ny, a / nx, b / ny), F.astype(np.int64), L


def flat_cylinder(
    a: float, h: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat cylinder ``[0, a] × [0, h]`` with ``(0, y) ~ (a, y)``; boundary circles y = 0, y = h.

    Vertex ``(i, j)`` (``i < nx``, ``j ≤ ny``; ny+1 rows) has index ``i*(ny+1) + j``.

    Parameters
    ----------
    a : float
        Circumference.
    h : float
        Height.
    nx, ny : int
        Cells around and along (at least 3).

    Returns
    -------
    V, F, L : numpy.ndarray
        Display coordinates (nx·(ny+1), 3), faces (2·nx·ny, 3), intrinsic lengths (2·nx·ny, 3).

    Notes
    -----
    Spectrum of the bundle χ (holonomy along the circle x ↦ x + a):
    ``λ = (2π(m + χ/2)/a)² + (π n/h)²``, ``m ∈ Z``, with ``n ≥ 0`` for Neumann and ``n ≥ 1``
    for Dirichlet at both circles; mixed conditions give ``(π(n + 1/2)/h)²``, ``n ≥ 0``.
    """
    _check_grid(nx, ny)
    I, J = _grid_cells(nx, ny)
    F = (I % nx) * (ny + 1) + J
    L = _rectangle_lengths(I, J, a / nx, h / ny)
    return _display_vertices(nx, ny + 1, a / nx, h / ny), F.astype(np.int64), L


def flat_klein_bottle(
    a: float, b: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat Klein bottle: ``[0, a] × [0, b]`` with ``(x, 0) ~ (x, b)`` and ``(0, y) ~ (a, b − y)``.

    The y sides are glued ordinarily, the x sides with a flip. Vertex ``(i, j)`` (``i < nx``,
    ``j < ny``) has index ``i*ny + j``; the grid node ``(nx, j)`` of the rectangle is the vertex
    ``(0, (ny − j) mod ny)``. ``ny`` must be even so that the core loop y = b/2 is a grid row.

    Parameters
    ----------
    a, b : float
        Side lengths.
    nx, ny : int
        Cells along x (≥ 3) and y (≥ 4, even).

    Returns
    -------
    V, F, L : numpy.ndarray
        Display coordinates (nx·ny, 3), faces (2·nx·ny, 3), intrinsic lengths (2·nx·ny, 3).

    Notes
    -----
    Labels (see :func:`seam_loops`): χ[0] is the holonomy along the core loop y = b/2,
    x: 0 → a (it closes because (a, b/2) ~ (0, b/2)); χ[1] is the holonomy along the loop
    x = const, y: 0 → b. H¹(K; Z2) = Z2², so these are the four bundles. (The other closed
    horizontal loop y = 0 has holonomy χ[0] + χ[1] mod 2.)

    Spectrum, from the double cover: the torus ``T = [0, 2a] × [0, b]`` with deck map
    ``g(x, y) = (x + a, b − y)``. A section is a function on T, antiperiodic in y iff
    χ[1] = 1, with ``f∘g = (−1)^{χ[0]} f``. On T the eigenfunctions are
    ``X_m(x) Y_n(y)`` with ``X_m ∈ span{cos, sin}(π m x / a)`` (shift by a multiplies by
    (−1)^m) and ``Y_n ∈ span{cos, sin}(2π(n + χ[1]/2) y / b)``; ``y ↦ b − y`` leaves one
    ``Y_n`` even and one odd, except for χ[1] = 0, n = 0 (only the constant, even). Hence

        λ = (π m / a)² + (2π (n + χ[1]/2) / b)²,   m, n ≥ 0,

    with multiplicity ``(1 if m = 0 else 2) × c``, where ``c = 1`` if χ[1] = 1 or n ≥ 1 and,
    for χ[1] = 0, n = 0, ``c = 1`` iff ``m + χ[0]`` is even (else 0). The two bundles with
    χ[1] = 1 are isospectral (the isometry y ↦ y + b/2 exchanges them).
    """
    _check_grid(nx, ny, even_ny=True)
    I, J = _grid_cells(nx, ny)
    wrapped = I == nx
    # The flipped gluing maps the rectangle node (nx, j) onto the vertex (0, ny - j).
    Jc = np.where(wrapped, ny - J, J) % ny
    F = (I % nx) * ny + Jc
    L = _rectangle_lengths(I, J, a / nx, b / ny)
    return _display_vertices(nx, ny, a / nx, b / ny), F.astype(np.int64), L


def flat_moebius_strip(
    a: float, h: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat Möbius strip: ``[0, a] × [0, h]`` with ``(0, y) ~ (a, h − y)``.

    The lines y = 0 and y = h form ONE boundary loop of length 2a. Vertex ``(i, j)``
    (``i < nx``, ``j ≤ ny``) has index ``i*(ny+1) + j``; the node ``(nx, j)`` is the vertex
    ``(0, ny − j)``. ``ny`` must be even so that the core loop y = h/2 is a grid row.

    Parameters
    ----------
    a : float
        Length of the core loop.
    h : float
        Width.
    nx, ny : int
        Cells along (≥ 3) and across (≥ 4, even).

    Returns
    -------
    V, F, L : numpy.ndarray
        Display coordinates (nx·(ny+1), 3), faces (2·nx·ny, 3), intrinsic lengths (2·nx·ny, 3).

    Notes
    -----
    Label: χ is the holonomy along the core loop y = h/2, x: 0 → a (H¹(M; Z2) = Z2).

    Spectrum, from the double cover: the cylinder of circumference 2a and height h with deck
    map ``g(x, y) = (x + a, h − y)``; a section satisfies ``f∘g = (−1)^χ f``. With
    ``X_m ∈ span{cos, sin}(π m x / a)`` and ``Y_n = cos(π n y / h)`` (Neumann, n ≥ 0, parity
    (−1)^n under y ↦ h − y) or ``sin(π n y / h)`` (Dirichlet, n ≥ 1, parity (−1)^{n+1}):

        λ = (π m / a)² + (π n / h)²,   m ≥ 0,

    with multiplicity ``1 if m = 0 else 2``, kept iff ``m + n + χ + δ`` is even
    (δ = 0 Neumann, 1 Dirichlet).
    """
    _check_grid(nx, ny, even_ny=True)
    I, J = _grid_cells(nx, ny)
    Jc = np.where(I == nx, ny - J, J)
    F = (I % nx) * (ny + 1) + Jc
    L = _rectangle_lengths(I, J, a / nx, h / ny)
    return _display_vertices(nx, ny + 1, a / nx, h / ny), F.astype(np.int64), L


def seam_loops(kind: str, nx: int, ny: int) -> list[np.ndarray]:
    """Reference loops that define the bundle labels χ of a flat shape.

    Each loop is a closed vertex sequence (the last vertex is adjacent to the first, which is
    not repeated). χ[i] is the holonomy bit of the bundle along loop i.

    Parameters
    ----------
    kind : {"torus", "cylinder", "klein", "moebius"}
        Which flat shape (same ``nx``, ``ny`` as used to build it).
    nx, ny : int
        Grid size.

    Returns
    -------
    list of numpy.ndarray
        torus: [row j = ny//2 (x loop), column i = nx//2 (y loop)];
        cylinder: [row j = ny//2 (around)];
        klein: [core row j = ny/2 (x: 0 → a), column i = nx//2 (y: 0 → b)];
        moebius: [core row j = ny/2].
    """
    i = np.arange(nx)
    if kind == "torus":
        return [i * ny + ny // 2, (nx // 2) * ny + np.arange(ny)]
    if kind == "cylinder":
        return [i * (ny + 1) + ny // 2]
    if kind == "klein":
        _check_grid(nx, ny, even_ny=True)
        return [i * ny + ny // 2, (nx // 2) * ny + np.arange(ny)]
    if kind == "moebius":
        _check_grid(nx, ny, even_ny=True)
        return [i * (ny + 1) + ny // 2]
    raise ValueError(f"unknown flat shape {kind!r}; expected one of {FLAT_KINDS}")


def seam_edges(kind: str, nx: int, ny: int) -> list[np.ndarray]:
    """Transition sets (primal edge sets, DESIGN §2), one per bundle label of a flat shape.

    Edge set ``i`` crosses reference loop ``i`` of :func:`seam_loops` once and the other
    loops not at all, so the transition set of the bundle χ is the XOR of the sets with
    χ[i] = 1.

    Parameters
    ----------
    kind : {"torus", "cylinder", "klein", "moebius"}
        Which flat shape.
    nx, ny : int
        Grid size.

    Returns
    -------
    list of numpy.ndarray
        (k, 2) int64 vertex pairs: the glued side x = 0 (all kinds; a closed loop on the
        torus and Klein bottle, a boundary-to-boundary path on the cylinder and Möbius strip)
        and, for the torus and Klein bottle, the glued side y = 0 as well.
    """
    if kind in ("torus", "klein"):
        j = np.arange(ny)
        col = np.column_stack([j, (j + 1) % ny])
        i = np.arange(nx)
        # On the Klein bottle the node (nx, 0) is (0, ny) ~ (0, 0), so the row closes as well.
        row = np.column_stack([i * ny, ((i + 1) % nx) * ny])
        if kind == "klein":
            _check_grid(nx, ny, even_ny=True)
        return [col.astype(np.int64), row.astype(np.int64)]
    if kind in ("cylinder", "moebius"):
        if kind == "moebius":
            _check_grid(nx, ny, even_ny=True)
        j = np.arange(ny)
        return [np.column_stack([j, j + 1]).astype(np.int64)]
    raise ValueError(f"unknown flat shape {kind!r}; expected one of {FLAT_KINDS}")


# ---------------------------------------------------------------------------------------------
# Analytic spectra
# ---------------------------------------------------------------------------------------------


def _first_k(k: int, spectrum: Callable[[int], tuple[np.ndarray, np.ndarray, float]]) -> np.ndarray:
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


def _bits(chi: int | tuple[int, ...] | list[int], n: int) -> tuple[int, ...]:
    c = (chi,) if np.isscalar(chi) else tuple(chi)
    if len(c) != n or any(int(x) not in (0, 1) for x in c):
        raise ValueError(f"chi must be {n} bits (0/1), got {chi!r}")
    return tuple(int(x) for x in c)


def flat_torus_eigenvalues(a: float, b: float, chi: tuple[int, int], k: int) -> np.ndarray:
    """First ``k`` eigenvalues of the flat torus bundle χ (holonomy χ1 along x, χ2 along y).

    ``λ = 4π²((m + χ1/2)²/a² + (n + χ2/2)²/b²)``, ``m, n ∈ Z``.

    Parameters
    ----------
    a, b : float
        Side lengths.
    chi : tuple of int
        (χ1, χ2) bits.
    k : int
        Number of eigenvalues.

    Returns
    -------
    numpy.ndarray
        (k,) ascending, with multiplicity.
    """
    c1, c2 = _bits(chi, 2)

    def spectrum(M: int) -> tuple[np.ndarray, np.ndarray, float]:
        m = np.arange(-M, M + 1) + 0.5 * c1
        n = np.arange(-M, M + 1) + 0.5 * c2
        lam = 4 * np.pi**2 * (m[:, None] ** 2 / a**2 + n[None, :] ** 2 / b**2)
        bound = 4 * np.pi**2 * (M + 0.5) ** 2 / max(a, b) ** 2
        return lam.ravel(), np.ones(lam.size, dtype=int), bound

    return _first_k(k, spectrum)


def _bc_pair(bc: str | tuple[str, str]) -> tuple[str, str]:
    pair = (bc, bc) if isinstance(bc, str) else tuple(bc)
    pair = tuple(s.lower() for s in pair)
    if len(pair) != 2 or any(s not in ("neumann", "dirichlet") for s in pair):
        raise ValueError(f"bc must be 'neumann', 'dirichlet' or a pair of them, got {bc!r}")
    return pair  # type: ignore[return-value]


def flat_cylinder_eigenvalues(
    a: float, h: float, chi: int, k: int, bc: str | tuple[str, str] = "neumann"
) -> np.ndarray:
    """First ``k`` eigenvalues of the flat cylinder bundle χ (holonomy around the circle).

    ``λ = (2π(m + χ/2)/a)² + (π (n + s)/h)²``, ``m ∈ Z``, where ``n ≥ 0, s = 0`` for Neumann
    at both circles, ``n ≥ 1, s = 0`` for Dirichlet at both, ``n ≥ 0, s = 1/2`` for mixed.

    Parameters
    ----------
    a, h : float
        Circumference and height.
    chi : int
        Holonomy bit along the circle x ↦ x + a.
    k : int
        Number of eigenvalues.
    bc : str or (str, str), optional
        "neumann"/"dirichlet" for both circles, or (condition at y = 0, condition at y = h).

    Returns
    -------
    numpy.ndarray
        (k,) ascending, with multiplicity.
    """
    (c,) = _bits(chi, 1)
    bottom, top = _bc_pair(bc)
    n_dirichlet = (bottom == "dirichlet") + (top == "dirichlet")

    def spectrum(M: int) -> tuple[np.ndarray, np.ndarray, float]:
        m = np.arange(-M, M + 1) + 0.5 * c
        n = np.arange(M + 1) + {0: 0.0, 1: 0.5, 2: 1.0}[n_dirichlet]
        lam = (2 * np.pi * m[:, None] / a) ** 2 + (np.pi * n[None, :] / h) ** 2
        bound = min((2 * np.pi * (M + 0.5) / a) ** 2, (np.pi * (M + 1) / h) ** 2)
        return lam.ravel(), np.ones(lam.size, dtype=int), bound

    return _first_k(k, spectrum)


def flat_klein_bottle_eigenvalues(a: float, b: float, chi: tuple[int, int], k: int) -> np.ndarray:
    """First ``k`` eigenvalues of the flat Klein bottle bundle χ (see :func:`flat_klein_bottle`).

    Parameters
    ----------
    a, b : float
        Side lengths of the rectangle (flipped gluing of the x sides).
    chi : tuple of int
        χ[0]: holonomy along the core loop y = b/2; χ[1]: along x = const, y: 0 → b.
    k : int
        Number of eigenvalues.

    Returns
    -------
    numpy.ndarray
        (k,) ascending, with multiplicity.
    """
    c0, c1 = _bits(chi, 2)

    def spectrum(M: int) -> tuple[np.ndarray, np.ndarray, float]:
        m = np.arange(M + 1)[:, None]
        n = np.arange(M + 1)[None, :]
        lam = (np.pi * m / a) ** 2 + (2 * np.pi * (n + 0.5 * c1) / b) ** 2
        dim_x = np.where(m == 0, 1, 2)
        # Only the y-constant level (χ[1] = 0, n = 0) has a single, even, y factor.
        keep = np.where((c1 == 1) | (n >= 1), 1, ((m + c0) % 2 == 0).astype(int))
        mult = np.broadcast_to(dim_x * keep, lam.shape)
        bound = min((np.pi * (M + 1) / a) ** 2, (2 * np.pi * (M + 1) / b) ** 2)
        return lam.ravel(), mult.ravel(), bound

    return _first_k(k, spectrum)


def flat_moebius_eigenvalues(
    a: float, h: float, chi: int, k: int, bc: str = "neumann"
) -> np.ndarray:
    """First ``k`` eigenvalues of the flat Möbius strip bundle χ (see :func:`flat_moebius_strip`).

    Parameters
    ----------
    a, h : float
        Core length and width.
    chi : int
        Holonomy bit along the core loop.
    k : int
        Number of eigenvalues.
    bc : {"neumann", "dirichlet"}, optional
        Condition on the (single) boundary loop.

    Returns
    -------
    numpy.ndarray
        (k,) ascending, with multiplicity.
    """
    (c,) = _bits(chi, 1)
    if bc not in ("neumann", "dirichlet"):
        raise ValueError(f"bc must be 'neumann' or 'dirichlet' (one boundary loop), got {bc!r}")
    delta = int(bc == "dirichlet")

    def spectrum(M: int) -> tuple[np.ndarray, np.ndarray, float]:
        m = np.arange(M + 1)[:, None]
        n = np.arange(delta, M + 1 + delta)[None, :]
        lam = (np.pi * m / a) ** 2 + (np.pi * n / h) ** 2
        mult = np.where(m == 0, 1, 2) * ((m + n + c + delta) % 2 == 0)
        bound = min((np.pi * (M + 1) / a) ** 2, (np.pi * (M + 1 + delta) / h) ** 2)
        return lam.ravel(), mult.ravel(), bound

    return _first_k(k, spectrum)


# ---------------------------------------------------------------------------------------------
# Embedded surfaces
# ---------------------------------------------------------------------------------------------


def torus_of_revolution(R: float, r: float, nu: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Torus ``X(u, v) = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)``.

    Vertex ``(i, j)`` at ``u = 2π i/nu``, ``v = 2π j/nv`` has index ``i*nv + j``. Faces are
    oriented with outward normals (``X_u × X_v`` points out).

    Parameters
    ----------
    R, r : float
        Major and minor radius (``R > r > 0``).
    nu, nv : int
        Samples around the axis and around the tube (at least 3).

    Returns
    -------
    V : numpy.ndarray
        (nu·nv, 3) float64 positions.
    F : numpy.ndarray
        (2·nu·nv, 3) int64 faces.
    """
    if not R > r > 0:
        raise ValueError("need R > r > 0")
    _check_grid(nu, nv)
    u = 2 * np.pi * np.arange(nu) / nu
    v = 2 * np.pi * np.arange(nv) / nv
    uu, vv = np.meshgrid(u, v, indexing="ij")
    rho = R + r * np.cos(vv)
    V = np.column_stack(
        [(rho * np.cos(uu)).ravel(), (rho * np.sin(uu)).ravel(), (r * np.sin(vv)).ravel()]
    )
    I, J = _grid_cells(nu, nv)
    F = (I % nu) * nv + (J % nv)
    return V, F.astype(np.int64)


def torus_loops(nu: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertex loops of :func:`torus_of_revolution`: the parallel and the meridian.

    Parameters
    ----------
    nu, nv : int
        Same as for the mesh.

    Returns
    -------
    parallel : numpy.ndarray
        (nu,) vertices ``j = 0``, ``i = 0..nu-1`` (the outer equator, around the axis).
    meridian : numpy.ndarray
        (nv,) vertices ``i = 0``, ``j = 0..nv-1`` (around the tube).
    """
    return np.arange(nu, dtype=np.int64) * nv, np.arange(nv, dtype=np.int64)


def sphere(
    n_subdiv: int | None = None, target_vertices: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: a midpoint-subdivided icosahedron projected onto the sphere.

    Parameters
    ----------
    n_subdiv : int, optional
        Subdivision levels (``10·4^n + 2`` vertices). Default 3.
    target_vertices : int, optional
        Instead of ``n_subdiv``: the smallest level with at least this many vertices.

    Returns
    -------
    V : numpy.ndarray
        (n, 3) float64 positions on the unit sphere.
    F : numpy.ndarray
        (m, 3) int64 outward-oriented faces.
    """
    if n_subdiv is not None and target_vertices is not None:
        raise ValueError("give n_subdiv or target_vertices, not both")
    if target_vertices is not None:
        n_subdiv = max(0, int(np.ceil(np.log((max(target_vertices, 12) - 2) / 10) / np.log(4))))
    n_subdiv = 3 if n_subdiv is None else int(n_subdiv)
    phi = (1 + np.sqrt(5)) / 2
    pm = np.array([[s, t] for s in (-1, 1) for t in (-1, 1)], dtype=float)
    V = np.concatenate(
        [
            np.column_stack([np.zeros(4), pm[:, 0], phi * pm[:, 1]]),
            np.column_stack([pm[:, 0], phi * pm[:, 1], np.zeros(4)]),
            np.column_stack([phi * pm[:, 1], np.zeros(4), pm[:, 0]]),
        ]
    )
    F = scipy.spatial.ConvexHull(V).simplices.astype(np.int64)
    F = _orient_outward_convex(V, F)
    for _ in range(n_subdiv):
        V, F = igl.upsample(V, F)
        V = V / np.linalg.norm(V, axis=1, keepdims=True)
    V = V / np.linalg.norm(V, axis=1, keepdims=True)
    return np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int64)


def _orient_outward_convex(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Flip faces of a convex polyhedron around its centroid whose normal points inward."""
    P = V[F] - V.mean(axis=0)
    n = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    inward = np.einsum("ij,ij->i", n, P.mean(axis=1)) < 0
    F = F.copy()
    F[inward] = F[inward][:, ::-1]
    return F


# Geometry of the genus-g implicit surface: g tori of major radius 1 and tube radius 0.35 in a
# row along x. Neighbouring core circles are 1.8 apart, so they cross in two nearby points and
# the thin lens between them is filled by the tubes: the handles join without a new one.
_TORUS_MAJOR = 1.0
_TORUS_MINOR = 0.35
_TORUS_SPACING = 1.8
_BLEND = 0.1


def implicit_genus_function(genus: int) -> tuple[Callable[[np.ndarray], np.ndarray], np.ndarray]:
    """Signed-distance-like function of a row of ``genus`` smoothly joined tori.

    Parameters
    ----------
    genus : int
        Number of handles, 1 to 6.

    Returns
    -------
    f : callable
        ``f(P)`` for points (..., 3): negative inside, positive outside, |∇f| ≈ 1 near the surface.
    box : numpy.ndarray
        (2, 3) lower and upper corners of an axis-aligned box containing the surface.
    """
    if not 1 <= genus <= 6:
        raise ValueError(f"genus must be between 1 and 6, got {genus}")
    centers = (np.arange(genus) - (genus - 1) / 2) * _TORUS_SPACING

    def f(P: np.ndarray) -> np.ndarray:
        P = np.asarray(P, dtype=float)
        x, y, z = P[..., 0], P[..., 1], P[..., 2]
        out = None
        for c in centers:  # a loop over the few handles, not over points
            d = np.sqrt((np.sqrt((x - c) ** 2 + y**2) - _TORUS_MAJOR) ** 2 + z**2) - _TORUS_MINOR
            if out is None:
                out = d
            else:
                # Polynomial smooth minimum: rounds the joint so the surface stays smooth.
                hh = np.clip(0.5 + 0.5 * (d - out) / _BLEND, 0.0, 1.0)
                out = d * (1 - hh) + out * hh - _BLEND * hh * (1 - hh)
        return out

    ext = np.array(
        [centers[-1] + _TORUS_MAJOR + _TORUS_MINOR, _TORUS_MAJOR + _TORUS_MINOR, _TORUS_MINOR]
    )
    return f, np.stack([-ext, ext])


def _random_rotation(rng: np.random.Generator, max_angle: float | None = None) -> np.ndarray:
    """Uniform rotation, or a rotation by at most ``max_angle`` about a random axis."""
    if max_angle is None:
        Q, Rm = np.linalg.qr(rng.standard_normal((3, 3)))
        Q = Q * np.sign(np.diag(Rm))
        if np.linalg.det(Q) < 0:
            Q[:, 0] = -Q[:, 0]
        return Q
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(-max_angle, max_angle)
    Kx = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx


def _undirected_edges(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges and how many face sides use each."""
    E = np.sort(np.concatenate([F[:, [1, 2]], F[:, [2, 0]], F[:, [0, 1]]]), axis=1)
    return np.unique(E, axis=0, return_counts=True)


def check_closed_manifold(F: np.ndarray, euler: int | None = None) -> None:
    """Raise ``ValueError`` unless ``F`` is a closed, oriented, edge- and vertex-manifold mesh.

    Parameters
    ----------
    F : numpy.ndarray
        (m, 3) faces; every index below ``F.max() + 1`` must be referenced.
    euler : int, optional
        Required Euler characteristic.
    """
    _, counts = _undirected_edges(F)
    if np.any(counts != 2):
        raise ValueError(f"not closed/edge-manifold: {np.sum(counts != 2)} edges with != 2 faces")
    if not igl.is_edge_manifold(F)[0]:
        raise ValueError("faces are not consistently oriented")
    if not np.all(igl.is_vertex_manifold(F)):
        raise ValueError("mesh has non-manifold vertices")
    if euler is not None:
        chi = igl.euler_characteristic(F)
        if chi != euler:
            raise ValueError(f"Euler characteristic {chi}, expected {euler}")


def genus_surface(
    genus: int, resolution: int = 60, seed: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Closed orientable surface of the given genus: marching cubes of a row of joined tori.

    Parameters
    ----------
    genus : int
        Number of handles (1 to 6).
    resolution : int, optional
        Grid cells across the diameter 2 of one core circle (grid spacing ``2 / resolution``).
        Vertices ≈ 4.5 · genus · resolution² (measured: genus 1 gives 1.8k at 20, 12k at 50;
        genus 2 gives 21k at 50; genus 1 gives 200k near 200). When the grid is too coarse for
        the tubes (diameter 0.35 · resolution cells) a ``ValueError`` is raised.
    seed : int, optional
        If given, the sampling grid is shifted by a random sub-cell offset and rotated by a
        random small rotation, which gives an independent connectivity of the same surface
        (the shape itself stays in place).

    Returns
    -------
    V : numpy.ndarray
        (n, 3) float64 positions.
    F : numpy.ndarray
        (m, 3) int64 faces, outward oriented, Euler characteristic ``2 − 2·genus``.

    Raises
    ------
    ValueError
        If the resolution is too coarse to resolve the topology.
    """
    f, box = implicit_genus_function(genus)
    spacing = 2.0 / resolution
    if seed is None:
        Q = np.eye(3)
        offset = np.zeros(3)
    else:
        rng = np.random.default_rng(seed)
        Q = _random_rotation(rng, max_angle=0.6)
        offset = rng.uniform(0.0, spacing, size=3)
    # Grid frame: world = Q @ g. Bound the box of the rotated shape, with two cells of margin.
    corners = np.stack(np.meshgrid(*box.T, indexing="ij"), axis=-1).reshape(-1, 3)
    g_corners = corners @ Q  # rows are Q^T p
    lo = g_corners.min(axis=0) - 2 * spacing - offset
    shape = np.ceil((g_corners.max(axis=0) + 2 * spacing - lo) / spacing).astype(int) + 1
    axes = [lo[d] + spacing * np.arange(shape[d]) for d in range(3)]
    values = np.empty(tuple(shape), dtype=np.float32)
    # Evaluate slab by slab so fine grids do not need 3 float64 coordinate arrays at once.
    gy, gz = np.meshgrid(axes[1], axes[2], indexing="ij")
    for start in range(0, shape[0], 16):
        gx = axes[0][start : start + 16]
        G = np.stack(np.broadcast_arrays(gx[:, None, None], gy[None], gz[None]), axis=-1)
        values[start : start + 16] = f(G @ Q.T)
    if not values.min() < 0 < values.max():
        raise ValueError(
            f"genus_surface(genus={genus}, resolution={resolution}): no grid point inside "
            "the surface; the resolution is too coarse, increase it"
        )
    verts, faces, _, _ = measure.marching_cubes(values, level=0.0, spacing=(spacing,) * 3)
    V = (verts.astype(float) + lo) @ Q.T
    V, F = _clean_mesh(V, faces.astype(np.int64), spacing)
    try:
        check_closed_manifold(F, 2 - 2 * genus)
    except ValueError as err:
        raise ValueError(
            f"genus_surface(genus={genus}, resolution={resolution}): {err}; "
            "the resolution is too coarse, increase it"
        ) from err
    return V, F


def _clean_mesh(V: np.ndarray, F: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge duplicate vertices, drop degenerate faces, keep the largest component, orient out."""
    V, _, _, F = igl.remove_duplicate_vertices(V, F, 1e-9 * length)
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])]
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    F = F[np.linalg.norm(n, axis=1) > 1e-12 * length**2]
    _, comp = igl.facet_components(F)
    F = F[comp == np.argmax(np.bincount(comp))]
    V, F, _, _ = igl.remove_unreferenced(V, F)
    # Signed volume by the divergence theorem decides the global orientation.
    P = V[F]
    if np.einsum("ij,ij->", P[:, 0], np.cross(P[:, 1], P[:, 2])) < 0:
        F = F[:, ::-1]
    return np.ascontiguousarray(V, dtype=float), np.ascontiguousarray(F, dtype=np.int64)


# ---------------------------------------------------------------------------------------------
# Variants for retrieval test sets
# ---------------------------------------------------------------------------------------------


def bend(V: np.ndarray, amount: float, axis: int = 0, normal: int = 2) -> np.ndarray:
    """Near-isometric bending: wrap coordinate ``axis`` around a circle of curvature ``amount``.

    Each point is rotated, in the plane of ``axis`` and ``normal``, about a line parallel to
    the third coordinate axis at distance ``1/amount`` from the centroid, by the angle
    ``amount · (x_axis − centroid_axis)``. The middle layer (``x_normal`` = centroid) keeps its
    length; a layer at height ``s`` is stretched by ``1 − amount·s``, so thin shapes bend almost
    isometrically.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    amount : float
        Curvature of the bend (1/length); 0 leaves the shape unchanged.
    axis, normal : int, optional
        Coordinate along which to bend and the direction towards the bending centre.

    Returns
    -------
    numpy.ndarray
        (n, 3) bent positions.
    """
    if axis == normal:
        raise ValueError("axis and normal must differ")
    V = np.array(V, dtype=float)
    if amount == 0:
        return V
    c = V.mean(axis=0)
    rho = 1.0 / amount
    theta = amount * (V[:, axis] - c[axis])
    dist = rho - (V[:, normal] - c[normal])
    out = V.copy()
    out[:, axis] = c[axis] + dist * np.sin(theta)
    out[:, normal] = c[normal] + rho - dist * np.cos(theta)
    return out


def add_noise(V: np.ndarray, F: np.ndarray, sigma: float, seed: int | None = None) -> np.ndarray:
    """Displace vertices along their normals by Gaussian noise.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    F : numpy.ndarray
        (m, 3) faces.
    sigma : float
        Standard deviation relative to the mean edge length.
    seed : int, optional
        Seed of the ``numpy.random.Generator``.

    Returns
    -------
    numpy.ndarray
        (n, 3) noisy positions.
    """
    V = np.asarray(V, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    rng = np.random.default_rng(seed)
    N = igl.per_vertex_normals(V, F)
    h = igl.edge_lengths(V, F).mean()
    return V + (sigma * h * rng.standard_normal(len(V)))[:, None] * N


def remesh(
    V: np.ndarray,
    F: np.ndarray,
    seed: int | None = None,
    jitter: float = 0.25,
    target_faces: int | None = None,
    project: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Independent remeshing: midpoint upsample, tangential jitter, edge-collapse decimation.

    The upsampled mesh lies on the input surface; a random tangential jitter (so the shortest
    edge order, and with it the collapse sequence, depends on ``seed``) is followed by libigl's
    shortest-edge collapse with link-condition checks, which keeps the mesh manifold and the
    topology unchanged. The result has different connectivity and roughly the input face count.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    F : numpy.ndarray
        (m, 3) faces of a manifold mesh.
    seed : int, optional
        Seed of the ``numpy.random.Generator``.
    jitter : float, optional
        Tangential jitter relative to the mean edge length of the upsampled mesh.
    target_faces : int, optional
        Face count after decimation (default: the input face count).
    project : callable, optional
        Maps (k, 3) points onto the exact surface (e.g. normalization for the unit sphere);
        applied to the output vertices.

    Returns
    -------
    V2 : numpy.ndarray
        (n2, 3) positions.
    F2 : numpy.ndarray
        (m2, 3) int64 faces, same Euler characteristic and boundary count as the input.
    """
    V = np.asarray(V, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    rng = np.random.default_rng(seed)
    U, G = igl.upsample(V, F)
    N = igl.per_vertex_normals(U, G)
    d = rng.standard_normal(U.shape)
    d -= np.einsum("ij,ij->i", d, N)[:, None] * N
    U = U + jitter * igl.edge_lengths(U, G).mean() * d
    target = len(F) if target_faces is None else int(target_faces)
    U2, G2, _, _ = igl.decimate(np.asfortranarray(U), np.asfortranarray(G, dtype=np.int32), target)
    U2, G2, _, _ = igl.remove_unreferenced(
        np.asarray(U2, dtype=float), np.asarray(G2, dtype=np.int64)
    )
    if project is not None:
        U2 = project(U2)
    G2 = np.ascontiguousarray(G2, dtype=np.int64)
    if igl.euler_characteristic(G2) != igl.euler_characteristic(F):
        raise ValueError("remeshing changed the topology")
    return np.ascontiguousarray(U2, dtype=float), G2


def rigid_motion(V: np.ndarray, seed: int | None = None) -> np.ndarray:
    """Apply a random rotation (uniform on SO(3)) and a random translation.

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    seed : int, optional
        Seed of the ``numpy.random.Generator``.

    Returns
    -------
    numpy.ndarray
        (n, 3) moved positions; the translation is of the order of the bounding-box diagonal.
    """
    V = np.asarray(V, dtype=float)
    rng = np.random.default_rng(seed)
    Q = _random_rotation(rng)
    diag = np.linalg.norm(V.max(axis=0) - V.min(axis=0))
    return V @ Q.T + diag * rng.standard_normal(3)


def scale(V: np.ndarray, s: float) -> np.ndarray:
    """Scale about the origin (eigenvalues scale by ``1/s²``).

    Parameters
    ----------
    V : numpy.ndarray
        (n, 3) positions.
    s : float
        Scale factor (> 0).

    Returns
    -------
    numpy.ndarray
        (n, 3) scaled positions.
    """
    if s <= 0:
        raise ValueError("scale factor must be positive")
    return np.asarray(V, dtype=float) * s
