"""``--tangent N`` and ``--degree D`` of ``spectrum`` and ``hks``: one bundle with curvature.

The bundle is ``TM^{⊗N} ⊗ L_D`` tensored with the flat bundle of ``--holonomy`` (see
:mod:`descriptors.bundles.connection_spectrum`); its entry in the ``spectrum`` JSON carries
``tangent_power``, ``degree``, ``total_degree`` (``Nχ + D``) and ``holonomy``.
"""

from __future__ import annotations

import argparse
import sys

from .common import write_one_bundle


def _integer(text: str) -> int:
    """argparse ``type`` of ``--tangent`` and ``--degree``: an integer, else a usage error."""
    from descriptors.bundles.connection_spectrum import parse_integer

    try:
        return parse_integer(text, "it")
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def add_connection_options(p) -> None:
    """``--tangent N`` and ``--degree D``."""
    p.add_argument(
        "--tangent",
        type=_integer,
        default=None,
        metavar="N",
        help="one complex line bundle with curvature instead of the real ones: the N-th power "
        "of the tangent bundle with its Levi-Civita connection (1 vector fields, 2 line fields, "
        "4 cross fields); combines with --degree and --holonomy; needs an orientable surface",
    )
    p.add_argument(
        "--degree",
        type=_integer,
        default=None,
        metavar="D",
        help="tensor with the U(1) bundle of degree D with constant curvature 2 pi D / area "
        "(a uniform magnetic field of total flux 2 pi D); needs an orientable surface",
    )


def wants_connection(args) -> bool:
    """Whether ``--tangent`` or ``--degree`` was given."""
    return args.tangent is not None or args.degree is not None


def _spectrum(args, problem, keep_eigenvectors: bool):
    from descriptors.bundles.connection_spectrum import connection_spectrum

    return connection_spectrum(
        problem,
        tangent=args.tangent or 0,
        degree=args.degree or 0,
        phases=args.holonomy,
        k=args.k,
        keep_eigenvectors=keep_eigenvectors,
    )


def run_connection_spectrum(args, problem, t0: float) -> int:
    """``spectrum --tangent/--degree``: one bundle's spectrum in the ``spectrum`` schema."""
    from descriptors.bundles.connection_spectrum import check_orientable
    from descriptors.mesh.readers import display_path

    info = problem.info
    N, D = args.tangent or 0, args.degree or 0
    check_orientable(problem, N, D)
    print(
        f"{display_path(args.mesh)}: {info.vertices} vertices, {info.faces} faces, "
        f"genus {info.genus}, beta {info.beta}; tangent power {N}, degree {D} "
        f"(total {N * info.euler_characteristic + D}), P{args.order}, k={args.k}",
        file=sys.stderr,
    )
    s = _spectrum(args, problem, keep_eigenvectors=False)
    doc = write_one_bundle(args, problem, s, t0)
    print(
        f"done in {doc['seconds']:.2f} s; lowest eigenvalue {s.eigenvalues[0]:.6g}; max "
        f"residual {float(s.residuals.max()):.1e}",
        file=sys.stderr,
    )
    return 0


def connection_hks_spectra(args, problem):
    """The bundle of ``hks --tangent/--degree``, shaped like ``Spectra`` for the HKS.

    The HKS needs ``|f_k|²`` only, which does not depend on the frames: the bundle's entry
    holds the moduli of the eigenvectors.
    """
    from types import SimpleNamespace

    import numpy as np

    s = _spectrum(args, problem, keep_eigenvectors=True)
    label = f"tangent={s.tangent_power};degree={s.degree}"
    if s.phases.size and np.any(s.phases):
        label += ";holonomy=" + ":".join(f"{a:.6g}" for a in s.phases)
    bundle = SimpleNamespace(
        chi=label, trivial=False, eigenvalues=s.eigenvalues, eigenvectors=np.abs(s.eigenvectors)
    )
    return SimpleNamespace(bundles=(bundle,)), [label]
