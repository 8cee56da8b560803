"""Connection Shape-DNA: scale-normalized spectra of line bundles with curvature.

On a genus-0 surface every real line bundle is trivial (β = 0), so multi-bundle Shape-DNA
gives nothing beyond the classic one. Complex line bundles of nonzero degree exist on every
orientable surface; this descriptor adds the spectra of their connection Laplacians
(:mod:`descriptors.bundles.connection_spectrum`) to the trivial block:

``[trivial λ_1..λ_k, TM^{⊗N} λ_0..λ_{k−1} for N in tangent, L_D λ_0..λ_{k−1} for D in degrees]``

- ``TM^{⊗N}`` carries its Levi-Civita connection, which the metric alone determines: its
  spectrum is a property of the shape on every orientable surface (on the unit sphere
  ``l(l+1) − N²``, ``l ≥ N``).
- ``L_D`` carries a connection of constant curvature ``2πD / area``. Its spectrum is a
  property of the shape only where that connection is unique up to gauge, i.e. where
  H¹(M; R) = 0: the sphere and the disk (β = 0). Elsewhere connections of one curvature differ
  by a flat part (a holonomy per generator) and no choice is canonical: the solver's
  convention (:mod:`descriptors.discretization.magnetic`) depends on the mesh, on a closed
  surface even on which face comes first (renumbering the faces of the decimated torus and
  kitten of ``data/meshes`` moves their L_1 and L_2 eigenvalues by 3–14 %). With
  ``flat="canonical"`` (the default) the L_D blocks are therefore left out when β ≥ 1, so
  that every value is a function of the shape; ``flat="convention"`` keeps them (fixed
  length, for studies of what the convention costs).

On the unit sphere L_D has the monopole harmonics ``l(l+1) − (D/2)²``, ``l = |D|/2,
|D|/2 + 1, …``. On every closed surface the first ``|D| + 1 − g`` eigenvalues of L_D (for
``|D| > 2g − 2``) equal the field strength ``2π|D| / area`` itself, whatever the shape (the
holomorphic sections, Bochner–Kodaira), so those values of the block only carry the
discretization error; the shape is in the higher levels. ``N`` and ``−N``, ``D`` and ``−D``
give the same spectrum (complex conjugation), so the descriptor does not depend on the
orientation of the mesh.

Scale invariance. Scaling the shape by ``s`` divides every eigenvalue by ``s²``: the
Levi-Civita transports are angles, and the curvature ``2πD / area`` of L_D scales with the
area like the Laplacian itself (the flux through every face, ``2πD area_f / area``, is
unchanged). So ``λ·area`` (``normalization="area"``) is scale invariant for every block, as
for classic Shape-DNA; ``weyl`` divides it by 4π, ``none`` keeps λ.

The descriptor is a :class:`~descriptors.signatures.shape_dna.ShapeDNA` whose
``params.form`` names the blocks (:func:`connection_form`, e.g. ``connection-t1-d1,2``), so
descriptors made with other blocks, k, order, normalization or boundary conditions never
compare (:class:`~descriptors.signatures.shape_dna.DescriptorMismatch`); β is part of the
parameters, as for the multi-bundle forms, and the common prefix (trivial and tangent blocks)
compares shapes of different β.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from descriptors.bundles.connection_spectrum import (
    BundleDegreeError,
    connection_spectrum,
    parse_integer,
)
from descriptors.bundles.problem import BundleProblem
from descriptors.bundles.solve import solve_bundle
from descriptors.signatures.shape_dna import (
    NORMALIZATIONS,
    DescriptorParams,
    ShapeDNA,
    normalize,
)

TANGENT = (1,)
DEGREES = (1, 2)
FLAT_PARTS = ("canonical", "convention")


@dataclass(frozen=True)
class ConnectionBlock:
    """Raw eigenvalues of one bundle ``TM^{⊗N} ⊗ L_D``, each once per complex multiplicity."""

    tangent_power: int
    degree: int
    total_degree: int
    eigenvalues: np.ndarray

    @property
    def label(self) -> str:
        """``T<N>`` for a tangent power, ``L<D>`` for a degree."""
        return f"T{self.tangent_power}" if self.tangent_power else f"L{self.degree}"


@dataclass(frozen=True)
class ConnectionSpectra:
    """What the descriptor is cut from: the trivial spectrum and the connection blocks.

    Attributes
    ----------
    trivial : (K,) array
        Raw eigenvalues of the trivial bundle, λ_0 included.
    blocks : tuple of ConnectionBlock
        In the order of ``tangent``, then ``degrees``; the degrees are absent when
        ``omitted`` says so.
    tangent, degrees : tuple of int
        The blocks asked for.
    flat : {"canonical", "convention"}
    omitted : tuple of int
        Degrees left out (``flat="canonical"`` and β ≥ 1).
    area : float
    beta, order : int
    boundary_condition : str
    dirichlet : bool
        A Dirichlet condition applies (the trivial block then keeps λ_0).
    """

    trivial: np.ndarray
    blocks: tuple[ConnectionBlock, ...]
    tangent: tuple[int, ...]
    degrees: tuple[int, ...]
    flat: str
    omitted: tuple[int, ...]
    area: float
    beta: int
    order: int
    boundary_condition: str
    dirichlet: bool

    def eigenvalues(self) -> dict[str, np.ndarray]:
        """Raw eigenvalues by label: ``trivial``, then ``T<N>`` and ``L<D>`` (for storing)."""
        return {"trivial": self.trivial, **{b.label: b.eigenvalues for b in self.blocks}}


def connection_form(
    tangent: Sequence[int] = TANGENT, degrees: Sequence[int] = DEGREES, flat: str = "canonical"
) -> str:
    """The ``form`` of the descriptor's parameters: ``connection-t1-d1,2`` (``-convention``)."""
    t = ",".join(str(n) for n in tangent) or "none"
    d = ",".join(str(x) for x in degrees) or "none"
    return f"connection-t{t}-d{d}" + ("" if flat == "canonical" else f"-{flat}")


def _integers(values: Sequence[int], name: str) -> tuple[int, ...]:
    out = tuple(parse_integer(v, name) for v in values)
    if 0 in out:
        raise BundleDegreeError(f"{name} 0 is the trivial bundle, already the first block")
    if len(set(out)) != len(out):
        raise BundleDegreeError(f"{name}: each value once, got {list(values)}")
    return out


def connection_spectra(
    problem: BundleProblem,
    k: int,
    tangent: Sequence[int] = TANGENT,
    degrees: Sequence[int] = DEGREES,
    flat: str = "canonical",
    factorization: str = "auto",
    **eigen_options,
) -> ConnectionSpectra:
    """Solve the trivial bundle and the connection blocks of one prepared surface.

    Parameters
    ----------
    problem : BundleProblem
        An orientable surface (element order and boundary conditions are taken from it).
    k : int
        Values per block: ``k + 1`` trivial eigenvalues are solved (``k`` with a Dirichlet
        condition), ``k`` of every connection block.
    tangent : sequence of int
        Powers ``N ≠ 0`` of the tangent bundle (default ``(1,)``).
    degrees : sequence of int
        Degrees ``D ≠ 0`` of the constant-curvature bundles (default ``(1, 2)``).
    flat : {"canonical", "convention"}
        ``canonical``: the degree blocks only on surfaces with β = 0, where they are a
        property of the shape (module docstring); ``convention``: always.
    factorization : str
    **eigen_options
        Passed to :func:`descriptors.linalg.eigen.eigensolve`.

    Returns
    -------
    ConnectionSpectra

    Raises
    ------
    BundleDegreeError
        A non-orientable surface, or a tangent power or degree that is 0, repeated or not an
        integer.
    """
    if flat not in FLAT_PARTS:
        raise ValueError(f"unknown flat part {flat!r}; choose from {', '.join(FLAT_PARTS)}")
    if k < 1:
        raise ValueError(f"descriptor needs k >= 1, got {k}")
    if not problem.info.orientable:
        raise BundleDegreeError(
            "the connection descriptor needs an orientable surface: the tangent bundle and "
            "the bundles of nonzero degree are complex line bundles, which a non-orientable "
            "surface does not carry (use the trivial or multi-bundle Shape-DNA)"
        )
    tangent = _integers(tangent, "the tangent power N")
    degrees = _integers(degrees, "the degree D")
    dirichlet = "dirichlet" in problem.boundary_condition
    trivial = solve_bundle(
        problem,
        "0" * problem.beta,
        k + (0 if dirichlet else 1),
        factorization=factorization,
        **eigen_options,
    ).eigenvalues
    keep = degrees if flat == "convention" or problem.beta == 0 else ()
    blocks = []
    for N, D in [(n, 0) for n in tangent] + [(0, d) for d in keep]:
        s = connection_spectrum(
            problem,
            N,
            D,
            k=k,
            factorization=factorization,
            keep_eigenvectors=False,
            **eigen_options,
        )
        blocks.append(ConnectionBlock(N, D, s.total_degree, np.asarray(s.eigenvalues)))
    return ConnectionSpectra(
        trivial=np.asarray(trivial),
        blocks=tuple(blocks),
        tangent=tangent,
        degrees=degrees,
        flat=flat,
        omitted=tuple(d for d in degrees if d not in keep),
        area=float(problem.info.area),
        beta=int(problem.beta),
        order=int(problem.order),
        boundary_condition=problem.boundary_condition_label,
        dirichlet=dirichlet,
    )


def block_values(
    spectra: ConnectionSpectra, label: str, k: int, normalization: str = "area"
) -> np.ndarray:
    """``k`` normalized values of one block (``trivial`` drops λ_0 unless Dirichlet)."""
    if normalization not in NORMALIZATIONS:
        raise ValueError(
            f"unknown normalization {normalization!r}; choose from {', '.join(NORMALIZATIONS)}"
        )
    lam = spectra.eigenvalues()[label]
    skip = 1 if label == "trivial" and not spectra.dirichlet else 0
    if len(lam) < k + skip:
        raise ValueError(
            f"block {label}: {len(lam)} eigenvalues computed, the descriptor needs {k + skip}"
        )
    return normalize(lam[skip : skip + k], spectra.area, normalization)


def connection_dna(
    spectra: ConnectionSpectra,
    k: int | None = None,
    normalization: str = "area",
    reweight: bool = False,
) -> ShapeDNA:
    """The descriptor from solved spectra (``k`` ≤ the ``k`` they were solved for).

    Parameters
    ----------
    spectra : ConnectionSpectra
    k : int, optional
        Values per block (default: as many as every block has).
    normalization : {"area", "weyl", "none"}
    reweight : bool
        Divide value i of each block by i.

    Returns
    -------
    ShapeDNA
        ``k · (1 + len(blocks))`` values; ``params.form`` is :func:`connection_form`.
    """
    labels = ["trivial", *(b.label for b in spectra.blocks)]
    if k is None:
        skip = 0 if spectra.dirichlet else 1
        k = min([len(spectra.trivial) - skip] + [len(b.eigenvalues) for b in spectra.blocks])
    if k < 1:
        raise ValueError(f"descriptor needs k >= 1, got {k}")
    blocks = [block_values(spectra, lab, k, normalization) for lab in labels]
    if reweight:
        blocks = [b / np.arange(1, k + 1) for b in blocks]
    params = DescriptorParams(
        form=connection_form(spectra.tangent, spectra.degrees, spectra.flat),
        k=int(k),
        order=spectra.order,
        normalization=normalization,
        reweight=bool(reweight),
        beta=spectra.beta,
        boundary_condition=spectra.boundary_condition,
    )
    return ShapeDNA(params, np.concatenate(blocks))


def connection_descriptor(
    problem: BundleProblem,
    k: int,
    normalization: str = "area",
    reweight: bool = False,
    tangent: Sequence[int] = TANGENT,
    degrees: Sequence[int] = DEGREES,
    flat: str = "canonical",
    **solver_options,
) -> ShapeDNA:
    """Connection Shape-DNA of a prepared surface: solve, then cut (module docstring).

    ``connection_descriptor(problem, k, normalization).values`` is the vector
    ``[trivial λ_1..λ_k, TM λ_0..λ_{k−1}, L_1 λ_0.., L_2 λ_0..]`` (the L blocks only where
    β = 0 unless ``flat="convention"``), each normalized. ``solver_options`` go to
    :func:`connection_spectra`.

    Raises
    ------
    BundleDegreeError
        A non-orientable surface, or bad ``tangent`` / ``degrees``.
    """
    if normalization not in NORMALIZATIONS:
        raise ValueError(
            f"unknown normalization {normalization!r}; choose from {', '.join(NORMALIZATIONS)}"
        )
    spectra = connection_spectra(problem, k, tangent, degrees, flat, **solver_options)
    return connection_dna(spectra, k, normalization, reweight)
