"""Heat kernel signatures on real line bundles (the paper §4.1.4).

For a bundle ξ with B-orthonormal eigenpairs (λ_k, f_k),

    HKS_ξ(x, t) = Σ_k e^{−tλ_k} f_k(x)²,        Z_ξ(t) = Σ_k e^{−tλ_k}  (heat trace).

The square removes the gauge sign, so the HKS is a function on the surface for every bundle.
On the double cover the trivial heat kernel splits into the trivial and the ξ parts, hence
HKS_trivial − HKS_ξ = 2 k̃_t(x̃, σx̃) ≥ 0: where the active loops pass, a section cools faster.

Only the first K eigenpairs are known, so every sum here is truncated. The neglected tail is
estimated with the local Weyl law (the spectral density at a point is ≈ 1/(4π) per unit of λ
on a surface, ≈ √λ/(4π²) in a solid, for every bundle, since bundles are locally trivial):

    surface:  Σ_{k>K} e^{−tλ_k} f_k(x)² ≈ ∫_{λ_K}^∞ e^{−tλ} dλ/(4π) = e^{−tλ_K} / (4πt),
    solid:    Σ_{k>K} e^{−tλ_k} f_k(x)² ≈ ∫_{λ_K}^∞ e^{−tλ} √λ dλ/(4π²)
                                         = Γ(3/2, tλ_K) / (4π² t^{3/2}),

(at λ_K = 0 both are the heat kernel's (4πt)^{−d/2}), and for the trace the same times
the area or the volume. :attr:`HeatKernelSignature.tail` holds that estimate relative to the
truncated value; :meth:`HeatKernelSignature.converged` tells the times at which it is small at
every vertex.

On a solid (a :class:`~descriptors.bundles.solid_problem.SolidProblem`'s spectra) the
eigenvectors are orthonormal for the solid's mass matrix, the L² product over its volume, so
f_k(x)² and the HKS are densities per unit volume: on the flat 3-torus every vertex has
HKS = Z(t) / V.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.special import gamma, gammaincc

from descriptors.bundles.solid_problem import SolidProblem

log = logging.getLogger(__name__)

# Eigenvalues below this fraction of the largest one count as zero (kernel of the trivial
# bundle, one per component); solver noise on λ_0 is ~1e-14 relative.
ZERO_TOL = 1e-9

# converged() multiplies the tail estimate by this: on a torus of revolution and the kitten
# (K = 30..100 against K = 200) the actual relative tail was up to ~3x the estimate.
SAFETY = 10.0

# 4 ln 10: the Sun–Ovsjanikov–Guibas constant (e^{−tλ} = 1e-4 at t = 4 ln10 / λ).
SOG = 4.0 * np.log(10.0)


@dataclass(frozen=True)
class HeatKernelSignature:
    """Heat kernel signature of one bundle at a set of times.

    Attributes
    ----------
    values : (n, T) array
        HKS (or scaled HKS) per vertex and time.
    times : (T,) array
    trace : (T,) array
        Truncated heat trace Z(t).
    tail : (n, T) array
        Estimated relative truncation error of the unscaled HKS (local Weyl law, see module).
    trace_tail : (T,) array
        Estimated relative truncation error of the trace (needs the area or the volume; NaN
        without it).
    chi : str
        Bundle label ('' if not known).
    scaled : bool
        ``values`` divided by the trace.
    n_eigenpairs : int
        Eigenpairs in the truncated sums.
    """

    values: np.ndarray
    times: np.ndarray
    trace: np.ndarray
    tail: np.ndarray
    trace_tail: np.ndarray
    chi: str
    scaled: bool
    n_eigenpairs: int

    def converged(self, rtol: float = 1e-6) -> np.ndarray:
        """(T,) bool: times at which ``SAFETY`` × the estimated relative tail is below ``rtol``
        at every vertex."""
        return np.all(SAFETY * self.tail <= rtol, axis=0)


@dataclass(frozen=True)
class ScaleInvariantHKS:
    """Scale-invariant HKS (Bronstein–Kokkinos 2010).

    Attributes
    ----------
    values : (n, n_freq) array
        |FFT| of the τ-derivative of log HKS, first ``n_freq`` frequencies.
    times : (T,) array
        The log-sampled times ``alpha**tau``.
    alpha : float
    tau : (T,) array
    n_freq : int
    chi : str
    """

    values: np.ndarray
    times: np.ndarray
    alpha: float
    tau: np.ndarray
    n_freq: int
    chi: str


def _as_times(times) -> np.ndarray:
    t = np.atleast_1d(np.asarray(times, dtype=np.float64))
    if t.ndim != 1 or t.size == 0:
        raise ValueError("times must be a non-empty 1-D sequence")
    if not np.all(np.isfinite(t)) or np.any(t <= 0):
        raise ValueError("times must be finite and positive")
    return t


def nonzero_eigenvalues(eigenvalues: np.ndarray, tol: float = ZERO_TOL) -> np.ndarray:
    """The eigenvalues above ``tol · max|λ|`` (drops the trivial bundle's zero modes).

    Parameters
    ----------
    eigenvalues : (K,) array
    tol : float

    Returns
    -------
    (K',) array
    """
    lam = np.asarray(eigenvalues, dtype=np.float64)
    if lam.size == 0:
        return lam
    return lam[lam > tol * np.max(np.abs(lam))]


def auto_times(eigenvalues: np.ndarray, n: int = 100, tol: float = ZERO_TOL) -> np.ndarray:
    """Sun–Ovsjanikov–Guibas times: ``n`` log-spaced in [4 ln10/λ_max, 4 ln10/λ_min].

    λ_min is the first nonzero eigenvalue: λ_1 for the trivial bundle of a closed surface (or
    with Neumann boundary), λ_0 itself for a nontrivial bundle.

    Parameters
    ----------
    eigenvalues : (K,) array
        Ascending eigenvalues of one bundle.
    n : int
        Number of times (``n = 1`` gives the geometric mean of the ends).
    tol : float
        Relative threshold below which an eigenvalue counts as zero.

    Returns
    -------
    (n,) array, ascending
    """
    if n < 1:
        raise ValueError(f"need at least one time, got {n}")
    lam = nonzero_eigenvalues(eigenvalues, tol)
    if lam.size < 1:
        raise ValueError("no nonzero eigenvalue: cannot choose a time range")
    lo, hi = SOG / lam.max(), SOG / lam.min()
    if n == 1:
        return np.array([np.sqrt(lo * hi)])
    return np.geomspace(lo, hi, n)


def heat_trace(eigenvalues: np.ndarray, times) -> np.ndarray:
    """Truncated heat trace Z(t) = Σ_k e^{−tλ_k}.

    Parameters
    ----------
    eigenvalues : (K,) array
    times : (T,) array-like

    Returns
    -------
    (T,) array
    """
    t = _as_times(times)
    lam = np.asarray(eigenvalues, dtype=np.float64)
    return np.exp(-np.outer(t, lam)).sum(axis=1)


def weyl_tail(
    eigenvalues: np.ndarray, times, measure: float | None = None, dimension: int = 2
) -> np.ndarray:
    """Local Weyl estimate of the neglected tail Σ_{k>K} e^{−tλ_k} f_k(x)² (see the module).

    Parameters
    ----------
    eigenvalues : (K,) array
        Ascending; λ_K is the last one.
    times : (T,) array-like
    measure : float, optional
        If given, the estimate for the heat trace (times the area of a surface, the volume of
        a solid) instead of a point.
    dimension : {2, 3}
        2 for a surface, e^{−tλ_K} / (4πt); 3 for a solid, Γ(3/2, tλ_K) / (4π² t^{3/2}).

    Returns
    -------
    (T,) array
    """
    t = _as_times(times)
    lam_k = float(np.max(eigenvalues))
    if dimension == 2:
        tail = np.exp(-t * lam_k) / (4 * np.pi * t)
    elif dimension == 3:
        # gammaincc is the regularized upper incomplete gamma function Γ(a, x) / Γ(a)
        x = t * max(lam_k, 0.0)
        tail = gamma(1.5) * gammaincc(1.5, x) / (4 * np.pi**2 * t**1.5)
    else:
        raise ValueError(f"dimension must be 2 (surface) or 3 (solid), got {dimension}")
    return tail * measure if measure is not None else tail


def hks_values(
    eigenvalues: np.ndarray, vertex_values: np.ndarray, times, scaled: bool = False
) -> np.ndarray:
    """HKS from eigenpairs: Σ_k e^{−tλ_k} f_k(x)² (one matrix product, no loop).

    Parameters
    ----------
    eigenvalues : (K,) array
    vertex_values : (n, K) array
        B-orthonormal eigenvectors at the vertices (any gauge).
    times : (T,) array-like
    scaled : bool
        Divide by the heat trace Z(t).

    Returns
    -------
    (n, T) array
    """
    t = _as_times(times)
    lam = np.asarray(eigenvalues, dtype=np.float64)
    X = np.asarray(vertex_values, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != lam.size:
        raise ValueError(
            f"vertex_values must be (n, {lam.size}) for {lam.size} eigenvalues, got {X.shape}"
        )
    E = np.exp(-np.outer(lam, t))  # (K, T)
    H = (X * X) @ E
    if scaled:
        H = H / E.sum(axis=0)[None, :]
    return H


def heat_kernel_signature(
    bundle,
    times=None,
    n_vertices: int | None = None,
    scaled: bool = False,
    n_times: int = 100,
    area: float | None = None,
    volume: float | None = None,
) -> HeatKernelSignature:
    """HKS of one bundle from its spectrum.

    Parameters
    ----------
    bundle : descriptors.bundles.solve.BundleSpectrum
        Or any object with ``eigenvalues`` (K,), ``eigenvectors`` (n_dofs, K) B-orthonormal,
        and optionally ``chi``.
    times : (T,) array-like, optional
        Default :func:`auto_times` with ``n_times`` samples.
    n_vertices : int, optional
        Vertex nodes are the first ``n_vertices`` rows for every element order (default: all
        rows, right for P1).
    scaled : bool
        Divide by the heat trace.
    n_times : int
        Number of automatic times.
    area : float, optional
        Surface area, for the trace's truncation estimate.
    volume : float, optional
        Volume of a solid instead: the truncation estimates are then those of three
        dimensions (give ``area`` or ``volume``, not both).

    Returns
    -------
    HeatKernelSignature
    """
    if area is not None and volume is not None:
        raise ValueError("give the area of a surface or the volume of a solid, not both")
    dimension, measure = (2, area) if volume is None else (3, volume)
    lam = np.asarray(bundle.eigenvalues, dtype=np.float64)
    X = np.asarray(bundle.eigenvectors)
    n = X.shape[0] if n_vertices is None else int(n_vertices)
    if not 0 < n <= X.shape[0]:
        raise ValueError(f"n_vertices = {n} out of range for {X.shape[0]} nodes")
    t = auto_times(lam, n_times) if times is None else _as_times(times)
    raw = hks_values(lam, X[:n], t)
    Z = heat_trace(lam, t)
    with np.errstate(divide="ignore", invalid="ignore"):
        tail = weyl_tail(lam, t, dimension=dimension)[None, :] / raw
        tail = np.where(raw > 0, tail, np.inf)
        trace_tail = (
            weyl_tail(lam, t, measure, dimension) / Z
            if measure is not None
            else np.full(t.size, np.nan)
        )
    values = raw / Z[None, :] if scaled else raw
    return HeatKernelSignature(
        values=values,
        times=t,
        trace=Z,
        tail=tail,
        trace_tail=trace_tail,
        chi=str(getattr(bundle, "chi", "")),
        scaled=bool(scaled),
        n_eigenpairs=int(lam.size),
    )


def problem_measure(problem) -> dict:
    """``{"area": A}`` of a prepared surface or ``{"volume": V}`` of a prepared solid: the
    keyword of :func:`heat_kernel_signature` that gives its truncation estimates."""
    if isinstance(problem, SolidProblem):
        return {"volume": problem.info.volume}
    return {"area": problem.info.area}


def spectra_hks(
    spectra, times=None, scaled: bool = False, n_times: int = 100
) -> tuple[HeatKernelSignature, ...]:
    """HKS of every bundle of a :class:`descriptors.bundles.solve.Spectra` at common times.

    The spectra may be a surface's or a solid's
    (:func:`descriptors.bundles.solid_solve.solve_solid_bundles`); values are taken at the
    vertices. Default times: :func:`auto_times` of the trivial bundle if present, else of the
    first.

    Returns
    -------
    tuple of HeatKernelSignature, in the order of ``spectra.bundles``
    """
    p = spectra.problem
    if times is None:
        ref = next((b for b in spectra.bundles if b.trivial), spectra.bundles[0])
        times = auto_times(ref.eigenvalues, n_times)
    return tuple(
        heat_kernel_signature(b, times, p.info.vertices, scaled, **problem_measure(p))
        for b in spectra.bundles
    )


def scale_invariant_hks(
    eigenvalues: np.ndarray,
    vertex_values: np.ndarray,
    alpha: float = 2.0,
    tau: np.ndarray | None = None,
    n_freq: int = 6,
    chi: str = "",
) -> ScaleInvariantHKS:
    """Bronstein–Kokkinos scale-invariant HKS.

    h(τ) = log HKS(x, α^τ); its forward difference in τ removes the factor s^{-2} a scaling
    by s multiplies the HKS with; the scaling shifts τ by 2 log_α s, which |FFT| removes
    (exactly only for an infinite window: keep the window where the HKS has decayed to its
    plateau at both ends, or accept a small leakage).

    Parameters
    ----------
    eigenvalues : (K,) array
    vertex_values : (n, K) array
    alpha : float
        Base of the logarithmic time sampling (> 1).
    tau : (T,) array, optional
        Exponents, equally spaced (default: step 1/16 over the automatic time range).
    n_freq : int
        Frequencies kept (from 0).
    chi : str

    Returns
    -------
    ScaleInvariantHKS
    """
    if alpha <= 1:
        raise ValueError(f"alpha must be > 1, got {alpha}")
    if tau is None:
        lo, hi = auto_times(eigenvalues, 2)
        tau = np.arange(np.log(lo) / np.log(alpha), np.log(hi) / np.log(alpha), 1.0 / 16)
    tau = np.asarray(tau, dtype=np.float64)
    if tau.ndim != 1 or tau.size < 3:
        raise ValueError("tau needs at least 3 samples")
    if not 1 <= n_freq <= tau.size // 2:
        raise ValueError(f"n_freq must be in [1, {tau.size // 2}], got {n_freq}")
    t = alpha**tau
    H = hks_values(eigenvalues, vertex_values, t)
    h = np.log(np.maximum(H, np.finfo(float).tiny))
    dh = np.diff(h, axis=1)
    spec = np.abs(np.fft.fft(dh, axis=1))[:, :n_freq]
    return ScaleInvariantHKS(spec, t, float(alpha), tau, int(n_freq), chi)
