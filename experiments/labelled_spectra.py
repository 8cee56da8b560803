"""Spectra of a deformation case with bundle labels fixed by holonomy.

The tree–cotree generators depend on edge lengths, so each frame may choose different loops. The
label of a bundle is therefore fixed by its *holonomy* along the generator loops of frame 1 (a
basis of H_1; the holonomies along a basis determine the bundle): every frame, noise draw and
remeshing is relabelled by the signature of its bundles along those loops. Remeshings have other
vertices, so the loops are transferred first (nearest vertex of every few loop vertices, joined
by shortest paths on the new mesh); a transfer that does not give a one-to-one matching is
reported and that remeshing is left out of the per-bundle spreads.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from descriptors.bundles.problem import BundleProblem, prepare
from descriptors.bundles.solve import Spectra, solve_bundles
from descriptors.discretization.transition_signs import holonomy, vertex_signs
from descriptors.surfaces.perturbations import add_noise, remesh
from experiments.thickening import Case, thickening_frames, transfer_loop

log = logging.getLogger(__name__)


def holonomies(problem: BundleProblem, transition: np.ndarray, loops) -> tuple[int, ...]:
    """Holonomy (±1) of the bundle with transition set ``transition`` along each loop."""
    topo = problem.discretization.topo
    sigma = vertex_signs(problem.F, topo, transition)
    return tuple(holonomy(problem.F, topo, sigma, lp) for lp in loops)


def labelled_spectra(
    problem: BundleProblem, spectra: Spectra, ref_loops, ref_signatures: dict[tuple, str]
) -> dict[str, np.ndarray]:
    """Area-normalized eigenvalues per reference label (trivial bundle: λ_0 dropped).

    Returns an empty dict when the holonomy signatures do not match the reference one-to-one.
    """
    out = {}
    area = problem.info.area
    for b in spectra.bundles:
        sig = holonomies(problem, b.transition, ref_loops)
        chi = ref_signatures.get(sig)
        if chi is None or chi in out:
            return {}
        lam = np.asarray(b.eigenvalues) * area
        out[chi] = lam[1:] if b.trivial else lam[:-1]
    return out


def _solve(V, F, k):
    problem = prepare(V, F)
    return problem, solve_bundles(problem, k + 1)


@dataclass(frozen=True)
class CaseSpectra:
    """Labelled spectra of a case's frames and of the perturbed copies of its frame 1.

    Every spectrum is a dict ``{chi: area-normalized eigenvalues}`` with the labels of frame 1
    (see :func:`labelled_spectra`).
    """

    p1: BundleProblem = field(repr=False)
    s1: Spectra = field(repr=False)
    chis: tuple[str, ...]
    frames: list = field(repr=False)
    noise: list = field(repr=False)
    remeshes: list = field(repr=False)  # the remeshings whose labels matched one-to-one
    remeshes_total: int


def case_spectra(
    case: Case,
    n_frames: int = 30,
    k: int = 30,
    n_noise: int = 20,
    n_remesh: int = 10,
    noise_sigma: float = 0.1,
    seed: int = 0,
    progress=None,
) -> CaseSpectra:
    """Spectra of every bundle on the thickening frames, on noise draws and on remeshings.

    Noise draw j uses seed ``seed + 1000 + j``, remeshing j seed ``seed + 2000 + j``; the
    generator loops of frame 1 are transferred onto each remeshing. A remeshing that fails or
    whose labels do not match one-to-one is logged and left out.

    Raises
    ------
    RuntimeError
        If the tube loop is null-homologous, or a frame's labels cannot be matched.
    """
    say = progress or (lambda msg: None)
    frames = thickening_frames(case.V, case.F, case.center, case.radius, case.amount, n_frames)
    p1, s1 = _solve(frames[0], case.F, k)
    ref_loops = [g.vertices for g in p1.generators.generators]
    ref_sig = {holonomies(p1, b.transition, ref_loops): b.chi for b in s1.bundles}
    if all(holonomies(p1, b.transition, [case.tube_loop])[0] == 1 for b in s1.bundles):
        raise RuntimeError(f"{case.name}: the tube loop is null-homologous (no bundle flips on it)")
    specs = [labelled_spectra(p1, s1, ref_loops, ref_sig)]
    for t in range(1, n_frames):
        p, s = _solve(frames[t], case.F, k)
        lab = labelled_spectra(p, s, ref_loops, ref_sig)
        if not lab:
            raise RuntimeError(f"{case.name} frame {t + 1}: labels could not be matched")
        specs.append(lab)
        say(f"{case.name}: frame {t + 1}/{n_frames}")
    noise = []
    for j in range(n_noise):
        Vn = add_noise(frames[0], case.F, noise_sigma, seed=seed + 1000 + j)
        p, s = _solve(Vn, case.F, k)
        noise.append(labelled_spectra(p, s, ref_loops, ref_sig))
        say(f"{case.name}: noise draw {j + 1}/{n_noise}")
    remeshes = []
    for j in range(n_remesh):
        try:
            Vr, Fr = remesh(frames[0], case.F, seed=seed + 2000 + j)
            p, s = _solve(Vr, Fr, k)
            loops = [transfer_loop(p1.V, lp, p.V, p.F) for lp in ref_loops]
            lab = labelled_spectra(p, s, loops, ref_sig)
        except (ValueError, RuntimeError) as exc:
            log.warning("%s remesh %d failed: %s", case.name, j, exc)
            lab = {}
        if lab:
            remeshes.append(lab)
        else:
            log.warning("%s remesh %d: labels not matched one-to-one; left out", case.name, j)
        say(f"{case.name}: remeshing {j + 1}/{n_remesh}")
    chis = tuple(b.chi for b in s1.bundles)
    return CaseSpectra(p1, s1, chis, specs, noise, remeshes, n_remesh)
