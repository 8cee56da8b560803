"""Flat U(1) bundles: Laplacian spectra for a continuous holonomy phase per generator.

A real line bundle multiplies the local representative of a section by −1 when it crosses the
transition set of an active generator. A flat complex line bundle multiplies it by
``e^{2πi a_i}`` when it crosses generator ``i``'s transition set from the right of the
(oriented) generator to its left, and by ``e^{−2πi a_i}`` the other way; ``a_i = ½`` is the
sign flip, so the real bundles are the points of the torus of phases with every ``a_i`` in
{0, ½}. This needs an orientation of the surface (left and right of a loop): on a
non-orientable surface only the real phases are accepted.

Gauge. Every face corner carries a unit complex number ``g(f, c) = e^{2πi Σ_i a_i n_i(f, c)}``
with integer exponents ``n_i``: around each vertex on generator ``i``, the corners on one
side of the loop (the side :func:`descriptors.discretization.gauge.vertex_signs` gives the sign −1)
have
``n_i = ±1``, the sign being that of the crossing from the other side, and all other corners
``n_i = 0``. Edge nodes carry ``e^{2πi Σ_i a_i c_i(e)}`` in an edge's second face, where
``c_i(e) ∈ {−1, 0, 1}`` is the signed crossing of generator ``i`` from the edge's first face
to its second. Bubble nodes carry 1.

Assembly. A global basis function is ``g_p φ_p`` in each face, so the Hermitian matrices are
``H_pq = Σ_f conj(g_p) g_q K_f[p, q]``. As in the real case
(:mod:`descriptors.discretization.assembly`), the
product ``conj(g_p) g_q`` is the same in every face that contains both nodes (they share one
edge, across which both factors change by the same phase), so each bundle's matrix is the
trivial one with one unit complex factor per nonzero.

Eigenproblem. ``H = A_r + i A_i`` (``A_r`` symmetric, ``A_i`` antisymmetric) and ``B``
likewise. :func:`descriptors.linalg.eigen.eigensolve` takes the complex Hermitian pair as it is: the
block Krylov method works on the n complex unknowns (each eigenvalue found once per complex
multiplicity), and the shift-invert solves go through a CHOLMOD factorization of the real
symmetric embedding ``[[A_r, −A_i], [A_i, A_r]]`` of ``A − σB`` acting on ``(Re x, Im x)``.
The embedding's two copies are coupled only through the nodes next to the generators
(everywhere else the phase factors are 1); even so CHOLMOD's factorization of it took 2.1–2.3
times a real bundle's on a 20k-vertex torus, and a block solve 2.2 times (alone; 2.8 times
inside the iteration).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from descriptors.bundles.memory import check_memory
from descriptors.discretization.gauge import vertex_signs
from descriptors.linalg.eigen import DENSE_LIMIT, EigenResult, eigensolve, real_embedding
from descriptors.topology.generators import EdgeTopology, orientation

# Phases closer than this to 0 or ½ (mod 1) count as real.
REAL_PHASE_TOL = 1e-12


class HolonomyError(ValueError):
    """Phases that do not fit the mesh (count, values, or orientability)."""


@dataclass(frozen=True)
class HolonomyStructure:
    """Integer data of the oriented generators, shared by every choice of phases.

    Attributes
    ----------
    orientable : bool
    crossings : (ne, beta) int8 array
        ``c_i(e)``: +1 when moving from edge ``e``'s first face to its second crosses
        generator ``i`` from its right to its left, −1 the other way, 0 if ``e`` is not on
        generator ``i`` (or on the boundary).
    corner_exponents : (m, 3, beta) int8 array
        ``n_i(f, c)``: the vertex corner's phase is ``e^{2πi Σ_i a_i n_i(f, c)}``.
    """

    orientable: bool
    crossings: np.ndarray | None
    corner_exponents: np.ndarray | None

    @property
    def beta(self) -> int:
        return 0 if self.crossings is None else self.crossings.shape[1]


def oriented_faces(F: np.ndarray, topo: EdgeTopology) -> np.ndarray | None:
    """Faces with a consistent winding (``None`` if the surface is not orientable)."""
    ok, flip = orientation(F, topo)
    if not ok:
        return None
    Fo = np.array(F, dtype=np.int64, copy=True)
    Fo[flip] = Fo[flip][:, [0, 2, 1]]
    return Fo


def _edge_index(topo: EdgeTopology, a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """Indices of the edges ``{a, b}`` (every pair must be an edge)."""
    keys = np.minimum(a, b) * n + np.maximum(a, b)
    ekeys = topo.edges[:, 0] * n + topo.edges[:, 1]
    e = np.searchsorted(ekeys, keys)
    e = np.minimum(e, len(ekeys) - 1)
    if np.any(ekeys[e] != keys):
        raise ValueError("a pair of consecutive vertices is not an edge of the mesh")
    return e


def _contains_directed(Fo: np.ndarray, f: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether oriented face ``f`` runs along ``a → b`` (the face lies to the left of it)."""
    rows = Fo[f]
    nxt = rows[:, [1, 2, 0]]
    return np.any((rows == a[:, None]) & (nxt == b[:, None]), axis=1)


def holonomy_structure(F: np.ndarray, topo: EdgeTopology, generators) -> HolonomyStructure:
    """Oriented crossings and corner exponents of every generator.

    Each generator is oriented along its vertex sequence (``Generator.vertices``); the faces
    are oriented consistently by :func:`descriptors.topology.generators.orientation`.

    Parameters
    ----------
    F : (m, 3) int array
    topo : EdgeTopology
    generators : descriptors.topology.generators.Generators

    Returns
    -------
    HolonomyStructure
        With ``crossings`` and ``corner_exponents`` ``None`` on a non-orientable surface.

    Raises
    ------
    HolonomyError
        If a generator's signed crossings do not close up around a vertex (it passes through
        a vertex more than once), so no phase other than 0 and ½ is consistent.
    """
    Fo = oriented_faces(F, topo)
    if Fo is None:
        return HolonomyStructure(False, None, None)
    F = np.asarray(F, dtype=np.int64)
    m, n = len(F), int(F.max()) + 1
    ne = len(topo.edges)
    beta = generators.beta
    crossings = np.zeros((ne, beta), dtype=np.int8)
    corner_exp = np.zeros((m, 3, beta), dtype=np.int8)
    for i, g in enumerate(generators.generators):
        verts = np.asarray(g.vertices, dtype=np.int64)
        a = verts if g.kind == "loop" else verts[:-1]
        b = np.roll(verts, -1) if g.kind == "loop" else verts[1:]
        e = _edge_index(topo, a, b, n)
        inner = topo.interior[e]
        a, b, e = a[inner], b[inner], e[inner]
        f0, f1 = topo.edge_faces[e, 0], topo.edge_faces[e, 1]
        # moving from f0 to f1 crosses a -> b from right to left iff f1 is on its left
        c = np.where(_contains_directed(Fo, f1, a, b), 1, -1).astype(np.int8)
        crossings[e, i] = c
        S = np.zeros(ne, dtype=bool)
        S[e] = True
        sigma = vertex_signs(F, topo, S, only_near_s=True)
        # the side of each fan with sign -1 is reached from the +1 side across one crossing
        # of the generator: its exponent is that crossing's sign seen from the +1 side
        vs, nvs = [], []
        for v in (a, b):
            s0 = sigma[f0, np.argmax(F[f0] == v[:, None], axis=1)]
            vs.append(v)
            nvs.append(np.where(s0 > 0, c, -c).astype(np.int64))
        v, nv = np.concatenate(vs), np.concatenate(nvs)
        hi = np.full(n, -2, dtype=np.int64)
        lo = np.full(n, 2, dtype=np.int64)
        np.maximum.at(hi, v, nv)
        np.minimum.at(lo, v, nv)
        bad = np.flatnonzero((hi >= -1) & (hi != lo))
        if bad.size:
            raise HolonomyError(
                f"generator {i} passes twice through vertex {int(bad[0])}: its signed "
                "crossings do not close up, so only phases 0 and 1/2 are defined"
            )
        vals = np.where(hi >= -1, hi, 0)
        corner_exp[:, :, i] = np.where(sigma < 0, vals[F], 0)
    return HolonomyStructure(True, crossings, corner_exp)


def parse_phases(phases: str | Sequence[float] | np.ndarray, beta: int) -> np.ndarray:
    """Phases (fractions of a turn, one per generator) reduced to [0, 1).

    Parameters
    ----------
    phases : comma-separated string or sequence of numbers
    beta : int
        Number of generators.

    Raises
    ------
    HolonomyError
        Wrong count, or a value that is not a finite real number.
    """
    if isinstance(phases, str):
        items = [s.strip() for s in phases.split(",")] if phases.strip() else []
        out = []
        for s in items:
            try:
                out.append(float(s))
            except ValueError:
                raise HolonomyError(
                    f"holonomy phase {s!r} is not a number (give fractions of a turn, e.g. 0.25,0)"
                ) from None
        values = np.array(out, dtype=np.float64)
    else:
        try:
            values = np.asarray(phases, dtype=np.float64).ravel()
        except (TypeError, ValueError):
            raise HolonomyError(f"holonomy phases must be real numbers, got {phases!r}") from None
    if values.size != beta:
        raise HolonomyError(
            f"{values.size} holonomy phase(s) given but this mesh has beta = {beta} generators "
            "(one phase per generator, in the order of the spectrum JSON's 'generators')"
        )
    if not np.all(np.isfinite(values)):
        raise HolonomyError(f"holonomy phases must be finite, got {values.tolist()}")
    return np.mod(values, 1.0)


def real_chi(phases: np.ndarray) -> str | None:
    """The χ string when every phase is 0 or ½ (mod 1), else ``None``."""
    a = np.mod(np.asarray(phases, dtype=np.float64), 1.0)
    zero = np.minimum(a, 1.0 - a) <= REAL_PHASE_TOL
    half = np.abs(a - 0.5) <= REAL_PHASE_TOL
    if not np.all(zero | half):
        return None
    return "".join("1" if h else "0" for h in half)


def node_phases(structure: HolonomyStructure, disc, phases: np.ndarray) -> np.ndarray:
    """Unit complex gauge of every local node for the given phases.

    Returns
    -------
    (m, nl) complex array
    """
    a = np.asarray(phases, dtype=np.float64)
    m = len(disc.F)
    gv = np.exp(2j * np.pi * (structure.corner_exponents.astype(np.float64) @ a))
    if disc.order == 1:
        return gv
    theta = structure.crossings.astype(np.float64) @ a  # per edge, first face -> second
    ge = np.ones((m, 3), dtype=np.complex128)
    e = np.flatnonzero(disc.topo.interior & (theta != 0))
    ge[disc.topo.edge_faces[e, 1], disc.topo.edge_corners[e, 1]] = np.exp(2j * np.pi * theta[e])
    if disc.order == 2:
        return np.hstack([gv, ge])
    return np.hstack([gv, np.repeat(ge, 2, axis=1), np.ones((m, 1))])


def hermitian_matrices(
    structure: HolonomyStructure, disc, phases: np.ndarray
) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """Hermitian stiffness and mass of the flat U(1) bundle with the given phases."""
    g = node_phases(structure, disc, phases)
    w = np.conj(g[disc.rep_face, disc.rep_p]) * g[disc.rep_face, disc.rep_q]
    shape = (disc.n_dofs, disc.n_dofs)
    A = sp.csc_matrix((disc.stiffness * w, disc.indices, disc.indptr), shape=shape)
    B = sp.csc_matrix((disc.mass * w, disc.indices, disc.indptr), shape=shape)
    return A, B


def loop_exponents(structure: HolonomyStructure, F: np.ndarray, topo, loop) -> np.ndarray:
    """Integer exponents of the holonomy along a closed vertex loop, one per generator.

    The holonomy of the bundle with phases ``a`` along the loop (transport of a section's
    representative along its edges, in any face containing each edge) is
    ``e^{2πi a · exponents}``; the exponents are the algebraic intersection numbers of the
    loop with the generators (up to a common sign convention).

    Parameters
    ----------
    loop : (p,) int array
        Vertex sequence of a closed loop (first vertex not repeated).

    Returns
    -------
    (beta,) int64 array
    """
    loop = np.asarray(loop, dtype=np.int64)
    a, b = loop, np.roll(loop, -1)
    n = int(np.asarray(F).max()) + 1
    e = _edge_index(topo, a, b, n)
    f = topo.edge_faces[e, 0]
    Fa = np.asarray(F)[f]
    ca = np.argmax(Fa == a[:, None], axis=1)
    cb = np.argmax(Fa == b[:, None], axis=1)
    N = structure.corner_exponents.astype(np.int64)
    return (N[f, cb] - N[f, ca]).sum(axis=0)


def vertex_defects(structure: HolonomyStructure, F: np.ndarray, topo) -> np.ndarray:
    """Sum of the signed crossings around every vertex, per generator (the cocycle test).

    Walking once around an interior vertex in the positive sense, the crossings of each
    generator add up to 0 exactly when the gauge around it closes up (holonomy 1 around
    every vertex). Boundary vertices have open fans and are reported as 0.

    Returns
    -------
    (n, beta) int64 array
    """
    Fo = oriented_faces(F, topo)
    n = int(np.asarray(F).max()) + 1
    e = np.flatnonzero(topo.interior)
    lo, hi = topo.edges[e, 0], topo.edges[e, 1]
    f1 = topo.edge_faces[e, 1]
    # around lo the positive sense crosses e from the right of lo -> hi to its left; around
    # hi, from the left of lo -> hi to its right
    to_left_is_f1 = _contains_directed(Fo, f1, lo, hi)
    c = structure.crossings[e].astype(np.int64)  # f0 -> f1
    s = np.where(to_left_is_f1, 1, -1)[:, None] * c  # right -> left of lo -> hi
    out = np.zeros((n, structure.beta), dtype=np.int64)
    np.add.at(out, lo, s)
    np.add.at(out, hi, -s)
    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[topo.edges[topo.boundary].ravel()] = True
    out[on_boundary] = 0
    return out


@dataclass(frozen=True)
class HolonomySpectrum:
    """Eigenpairs of one flat U(1) bundle.

    Attributes
    ----------
    phases : (beta,) array
        Holonomy phases in [0, 1), fractions of a turn, one per generator.
    eigenvalues : (k,) array
        Ascending, each once per complex multiplicity.
    eigenvectors : (n_dofs, k) complex array or None
        B-orthonormal (Hermitian inner product) in the gauge of :func:`node_phases`; zero at
        Dirichlet nodes. For real phases these are the real bundle's (real) eigenvectors.
    residuals : (k,) array
    real : bool
        True when every phase is 0 or ½ and the real bundle's solver was used.
    chi : str or None
        The real bundle's χ when ``real``.
    solver : EigenResult
        Provenance; for the complex problem ``solves`` counts complex columns, each one
        solve with the real embedding of ``A − σB``.
    """

    phases: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray | None
    residuals: np.ndarray
    real: bool
    chi: str | None
    solver: EigenResult

    def vertex_density(self, n_vertices: int) -> np.ndarray:
        """``|f_k(x)|²`` at the vertex nodes, (n_vertices, k): gauge independent, for HKS."""
        X = self.eigenvectors[:n_vertices]
        return (X.real**2 + X.imag**2) if np.iscomplexobj(X) else X * X

    def as_dict(self) -> dict:
        """The bundle entry of the ``spectrum`` JSON."""
        return {
            "chi": self.chi,
            "trivial": bool(self.real and self.chi is not None and "1" not in self.chi),
            "holonomy": self.phases.tolist(),
            "eigenvalues": self.eigenvalues.tolist(),
            "residuals": self.residuals.tolist(),
            "factorization": self.solver.factorization,
            "shift": self.solver.shift,
        }


def problem_structure(problem) -> HolonomyStructure:
    """The :class:`HolonomyStructure` of a prepared
    :class:`~descriptors.bundles.solve.BundleProblem`.

    Cached on the problem object (which is frozen, so the cache goes around ``__setattr__``).
    """
    cached = problem.__dict__.get("_holonomy_structure")
    if cached is None:
        d = problem.discretization
        cached = holonomy_structure(problem.F, d.topo, problem.generators)
        object.__setattr__(problem, "_holonomy_structure", cached)
    return cached


def check_phases(problem, phases) -> np.ndarray:
    """Parsed phases, refusing non-real ones on a non-orientable surface."""
    a = parse_phases(phases, problem.beta)
    if real_chi(a) is None and not problem.info.orientable:
        raise HolonomyError(
            "holonomy phases other than 0 and 1/2 need an orientable surface: on a "
            "non-orientable one the crossing direction of a generator is not defined "
            f"(got {a.tolist()})"
        )
    return a


def holonomy_spectrum(
    problem,
    phases: str | Sequence[float] | np.ndarray,
    k: int,
    shift: float | None = None,
    factorization: str = "auto",
    force_complex: bool = False,
    keep_eigenvectors: bool = True,
    **eigen_options,
) -> HolonomySpectrum:
    """First ``k`` eigenpairs of the Laplacian on the flat U(1) bundle with these phases.

    Parameters
    ----------
    problem : descriptors.bundles.solve.BundleProblem
        From :func:`descriptors.bundles.solve.prepare` (element order, boundary conditions and
        generators are taken from it).
    phases : comma-separated string or sequence of float
        One holonomy phase per generator, as a fraction of a turn (taken modulo 1): crossing
        generator ``i`` from its right to its left multiplies a section's representative by
        ``e^{2πi a_i}``.
    k : int
        Eigenvalues wanted (complex multiplicity).
    shift : float, optional
        Shift of shift-invert (default :func:`descriptors.bundles.solve.default_shift`).
    factorization : {"auto", "cholmod", "superlu", "dense"}
    force_complex : bool
        Solve the complex problem even when every phase is 0 or ½ (the real bundle's solver
        is used otherwise; the spectra agree).
    keep_eigenvectors : bool
        ``False`` drops the eigenvectors (``eigenvectors`` is ``None``).
    **eigen_options
        Passed to :func:`descriptors.linalg.eigen.eigensolve` (``method``, ``block``, ``tol``, ...).

    Returns
    -------
    HolonomySpectrum

    Raises
    ------
    HolonomyError
        Wrong number of phases, non-finite phases, or non-real phases on a non-orientable
        surface.
    """
    from descriptors.bundles.solve import default_shift, solve_bundle

    a = check_phases(problem, phases)
    chi = real_chi(a)
    if chi is not None and not force_complex:
        b = solve_bundle(problem, chi, k, shift, factorization, **eigen_options)
        X = b.eigenvectors if keep_eigenvectors else None
        return HolonomySpectrum(a, b.eigenvalues, X, b.residuals, True, chi, b.solver)
    if not problem.info.orientable:  # force_complex on real phases
        raise HolonomyError("the complex problem needs an orientable surface")
    structure = problem_structure(problem)
    d = problem.discretization
    A, B = hermitian_matrices(structure, d, a)
    n = d.n_dofs
    A, B, keep = problem.restrict(A, B)
    nr = A.shape[0]
    if k > nr:
        from descriptors.linalg.eigen import EigenSolverError

        raise EigenSolverError(
            f"k = {k} eigenpairs requested but the problem has only {nr} degrees of freedom"
        )
    sigma = default_shift(problem) if shift is None else shift
    if A.shape[0] > DENSE_LIMIT:
        # the factorization is of the real embedding: 2n unknowns, twice the entries
        check_memory(real_embedding(A), k=2 * k, what="the real embedding of the U(1) bundle")
    res = eigensolve(A, B, k, sigma, factorization=factorization, **eigen_options)
    lam, X = res.eigenvalues, None
    if keep_eigenvectors:
        X = res.eigenvectors
        if keep is not None:
            X = np.zeros((n, k), dtype=np.complex128)
            X[keep] = res.eigenvectors
    return HolonomySpectrum(a, lam, X, res.residuals, False, None, res)


__all__ = [
    "HolonomyError",
    "HolonomySpectrum",
    "HolonomyStructure",
    "check_phases",
    "hermitian_matrices",
    "holonomy_spectrum",
    "holonomy_structure",
    "loop_exponents",
    "node_phases",
    "parse_phases",
    "problem_structure",
    "real_chi",
    "real_embedding",
    "vertex_defects",
]
