"""Multi-bundle Shape-DNA: scale-normalized prefixes of the bundle spectra.

Forms (``k`` values per bundle; the trivial bundle drops its zero eigenvalue λ_0 unless a
Dirichlet condition removed it; nontrivial bundles have no zero eigenvalue and drop nothing):

``trivial``
    Classic Shape-DNA: λ_1..λ_k of the trivial bundle.
``labelled``
    All 2^β bundles' blocks in χ order. The labels depend on the generators: only for one mesh
    connectivity followed through a deformation.
``pooled``
    Trivial block, then all eigenvalues of all nontrivial bundles merged and sorted
    (k·(2^β − 1) values). Independent of the generators and continuous under deformation.
``ranked``
    Trivial block, then the nontrivial bundles' blocks ordered lexicographically by their
    spectra. Independent of the generators; jumps where two bundles swap rank.

Normalization (removes the scale: a shape scaled by s has eigenvalues λ/s²):

``area``
    On a surface λ·A (the Shape-DNA and LaPy convention). On a solid of volume V the
    scale-invariant product is λ·V^{2/3} (V scales as s³); the name stays ``area``, the
    normalization by the shape's own measure |M|^{2/d}.
``weyl``
    The Weyl law's count N(λ) = |M| ω_d λ^{d/2} / (2π)^d, so that the k-th value is ≈ k in
    every dimension (ω_d the volume of the unit ball): λ·A/(4π) on a surface, and on a solid
    V λ^{3/2} / (6π²), the inverse of λ_k ≈ 6π² (k / V)^{2/3}. On a solid it is a power of
    λ·V^{2/3} (its 3/2 power over 6π²), not a multiple: the log metric then measures 3/2
    times the distances of ``area``, the Euclidean one weighs the high values more.
``none``
    λ as computed.

``reweight`` divides value i of each block by i (1-based).

A descriptor records how it was made, and of what (``kind``: ``surface`` or ``solid``);
comparing descriptors made differently raises :class:`DescriptorMismatch`, so a solid's
descriptor is never compared with a surface's. Descriptors of shapes with different β have
different lengths for every multi-bundle form and are never compared (also a mismatch).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from descriptors.bundles.solid_problem import SolidProblem
from descriptors.bundles.solve import Spectra
from descriptors.topology.classes import all_chis

FORMS = ("trivial", "labelled", "pooled", "ranked")
NORMALIZATIONS = ("area", "weyl", "none")
METRICS = ("euclidean", "log")
KINDS = ("surface", "solid")


class DescriptorMismatch(ValueError):
    """Two descriptors made with different parameters (or of shapes of different β)."""


@dataclass(frozen=True)
class DescriptorParams:
    """How a descriptor was made; descriptors compare only when these are equal.

    ``kind`` is ``"surface"`` (a triangle mesh) or ``"solid"`` (a tetrahedral mesh).
    """

    form: str
    k: int
    order: int
    normalization: str
    reweight: bool
    beta: int
    boundary_condition: str
    kind: str = "surface"

    def as_dict(self) -> dict:
        return asdict(self)

    def compatible_with(self, other: DescriptorParams) -> bool:
        """Equal parameters; β only matters for the multi-bundle forms."""
        a, b = asdict(self), asdict(other)
        if self.form == "trivial" and other.form == "trivial":
            a.pop("beta"), b.pop("beta")
        return a == b


@dataclass(frozen=True)
class ShapeDNA:
    """A descriptor vector with its parameters."""

    params: DescriptorParams
    values: np.ndarray

    def distance(self, other: ShapeDNA, metric: str = "euclidean") -> float:
        """Distance to another descriptor made the same way; see :func:`distance`."""
        return distance(self, other, metric)


def required_k(k: int) -> int:
    """Eigenpairs to compute per bundle for a descriptor of ``k`` values (λ_0 is dropped)."""
    return k + 1


def shape_kind(problem) -> str:
    """``"solid"`` for a prepared tetrahedral mesh, ``"surface"`` for a triangle mesh."""
    return "solid" if isinstance(problem, SolidProblem) else "surface"


def normalize(lam: np.ndarray, measure: float, normalization: str, dimension: int = 2):
    """Eigenvalues scaled as ``normalization`` says (module docstring).

    Parameters
    ----------
    lam : (K,) array
    measure : float
        Area of a surface (``dimension`` 2) or volume of a solid (3).
    normalization : {"area", "weyl", "none"}
    dimension : {2, 3}

    Returns
    -------
    (K,) array
    """
    lam = np.asarray(lam, dtype=np.float64)
    if dimension not in (2, 3):
        raise ValueError(f"dimension must be 2 (surface) or 3 (solid), got {dimension}")
    if normalization == "area":
        return lam * measure ** (2 / dimension)
    if normalization == "weyl":
        if dimension == 2:
            return lam * measure / (4 * np.pi)
        # the sign keeps a rounding-negative value (a zero mode kept by k) real
        return np.sign(lam) * np.abs(lam) ** 1.5 * measure / (6 * np.pi**2)
    return lam.copy()


def _reweight(block: np.ndarray) -> np.ndarray:
    return block / np.arange(1, len(block) + 1)


def shape_dna(
    spectra: Spectra,
    k: int | None = None,
    form: str = "trivial",
    normalization: str = "area",
    reweight: bool = False,
    bundles: Sequence[str] | None = None,
) -> ShapeDNA:
    """Shape-DNA descriptor of one shape from its bundle spectra.

    Parameters
    ----------
    spectra : Spectra
        A surface's or a solid's. Must contain the trivial bundle with at least ``k + 1``
        eigenvalues (``k`` when a Dirichlet condition applies) and, for the multi-bundle forms,
        all 2^β bundles with at least ``k`` eigenvalues each.
    k : int, optional
        Values per bundle (default: as many as the spectra allow).
    form : {"trivial", "labelled", "pooled", "ranked"}
    normalization : {"area", "weyl", "none"}
    reweight : bool
        Divide value i of each block by i.
    bundles : sequence of str, optional
        The nontrivial bundles of the multi-bundle forms (default: all 2^β − 1), e.g. the
        lowest ones of :func:`descriptors.signatures.lowest_bundles.lowest_bundles` when 2^β is too
        many.

    Returns
    -------
    ShapeDNA
    """
    if form not in FORMS:
        raise ValueError(f"unknown descriptor form {form!r}; choose from {', '.join(FORMS)}")
    if normalization not in NORMALIZATIONS:
        raise ValueError(
            f"unknown normalization {normalization!r}; choose from {', '.join(NORMALIZATIONS)}"
        )
    problem = spectra.problem
    beta = problem.beta
    drop = 0 if "dirichlet" in problem.boundary_condition else 1
    have = {b.chi: b.eigenvalues for b in spectra.bundles}
    trivial_chi = "0" * beta
    if trivial_chi not in have:
        raise ValueError("the spectra do not include the trivial bundle")
    if k is None:
        others = [len(v) for c, v in have.items() if c != trivial_chi]
        k = min([len(have[trivial_chi]) - drop] + others)
    if k < 1:
        raise ValueError(f"descriptor needs k >= 1, got {k}")
    kind = shape_kind(problem)
    measure, dimension = (problem.info.volume, 3) if kind == "solid" else (problem.info.area, 2)

    def block(chi: str, skip: int) -> np.ndarray:
        lam = have[chi]
        if len(lam) < k + skip:
            raise ValueError(
                f"bundle {chi}: {len(lam)} eigenvalues computed, the descriptor needs {k + skip}"
            )
        return normalize(lam[skip : skip + k], measure, normalization, dimension)

    blocks = [block(trivial_chi, drop)]
    if form != "trivial":
        if bundles is None:
            chis = all_chis(beta)[1:]
            missing = [c for c in chis if c not in have]
            if missing:
                raise ValueError(
                    f"form {form!r} needs all {len(chis) + 1} bundles; missing "
                    f"{', '.join(missing[:4])}"
                )
        else:
            chis = list(bundles)
            missing = [c for c in chis if c not in have]
            if missing:
                raise ValueError(f"the spectra do not include bundle {missing[0]}")
        nontrivial = [block(c, 0) for c in chis]
        if form == "labelled":
            blocks += nontrivial
        elif form == "pooled":
            if nontrivial:
                blocks.append(np.sort(np.concatenate(nontrivial)))
        else:  # ranked: lexicographic order of the spectra
            order = sorted(range(len(nontrivial)), key=lambda i: tuple(nontrivial[i]))
            blocks += [nontrivial[i] for i in order]
    if reweight:
        blocks = [_reweight(b) for b in blocks]
    params = DescriptorParams(
        form=form,
        k=int(k),
        order=problem.order,
        normalization=normalization,
        reweight=bool(reweight),
        beta=int(beta),
        boundary_condition=problem.boundary_condition_label,
        kind=kind,
    )
    return ShapeDNA(params, np.concatenate(blocks))


def check_compatible(a: ShapeDNA, b: ShapeDNA) -> None:
    """Raise :class:`DescriptorMismatch` unless ``a`` and ``b`` were made the same way."""
    if a.params.kind != b.params.kind:
        raise DescriptorMismatch(
            f"a {a.params.kind}'s descriptor cannot be compared with a {b.params.kind}'s: "
            "their spectra are those of different dimensions"
        )
    if not a.params.compatible_with(b.params):
        raise DescriptorMismatch(
            f"descriptors made differently cannot be compared: {a.params} vs {b.params}"
        )


def transform(values: np.ndarray, metric: str) -> np.ndarray:
    """Map descriptor values to the space in which ``metric`` is Euclidean."""
    if metric not in METRICS:
        raise ValueError(f"unknown metric {metric!r}; choose from {', '.join(METRICS)}")
    if metric == "log":
        return np.log(np.maximum(values, np.finfo(float).tiny))
    return np.asarray(values, dtype=np.float64)


def distance(a: ShapeDNA, b: ShapeDNA, metric: str = "euclidean") -> float:
    """Euclidean distance of two descriptors, on the values or (``"log"``) their logarithms."""
    check_compatible(a, b)
    return float(np.linalg.norm(transform(a.values, metric) - transform(b.values, metric)))
