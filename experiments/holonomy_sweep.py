"""Deformation sensitivity of flat U(1) bundles as the holonomy around the thickened tube turns.

The deformation experiment (:mod:`experiments.deformation`) measures the SNR of the real
bundles, whose holonomies along every loop are ±1. A flat U(1) bundle has holonomy e^{2πi t}
along a loop for any t. This sweep follows the bundle with phase t around the case's tube loop
(``Case.tube_loop``, the meridian of the thickened handle) and phase 0 along its along loop
(``Case.along_loop``), for t over [0, ½]: t → −t is complex conjugation, which leaves the
spectrum unchanged, so [0, ½] covers the circle. t = 0 is the trivial bundle and t = ½ the real
bundle with holonomy −1 around the tube and +1 along the handle (``hol_tube = −1, hol_along =
+1`` in the deformation experiment's labels).

The phases of each mesh come from :mod:`experiments.holonomy_phases`; the result and its verdict
are :mod:`experiments.sweep_result`, the table, JSON and figure :mod:`experiments.figures_sweep`.

Descriptor and SNR
------------------
As in the deformation experiment: the first k area-normalized eigenvalues λ·A, except that the
trivial bundle (t = 0) drops its λ₀ = 0; for t > 0 the first eigenvalue is positive and kept
(it goes to 0 as t → 0, so at small t it weighs heavily in the log distance; the
cross-validation may then prefer the Euclidean one). SNR_t = d_t / spread with the spread over
noise draws (fold B; (k, metric) chosen per phase by the largest mean SNR on fold A) and over
remeshings of frame 1. The real end bundles go through the same pipeline with their spectra
from :func:`descriptors.bundles.solve.solve_bundles` (the real solver), and must agree with the
sweep's t = 0 and ½ entries.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from descriptors.bundles.holonomy import (
    holonomy_spectrum,
    real_chi,
)
from descriptors.bundles.problem import BundleProblem, prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.surfaces.perturbations import add_noise, remesh
from experiments.figures_sweep import write_outputs
from experiments.holonomy_phases import (
    PHASE_TOL,
    PhaseMappingError,
    circular_gap,
    exponent_matrix,
    generator_phases,
    integer_inverse,
    loop_phase,
    real_end_chis,
    reference_loops,
    tube_weights,
)
from experiments.snr import K_GRID, METRICS, select_and_score
from experiments.sweep_result import SweepResult, verdict
from experiments.thickening import (
    KITTEN,
    Case,
    genus_case,
    kitten_case,
    thickening_frames,
    transfer_loop,
)

log = logging.getLogger(__name__)

PHASES = np.linspace(0.0, 0.5, 11)
# The sweep's t = 0 and ½ entries against the real solver's spectra (relative).
END_TOL = 1e-10


# ---------------------------------------------------------------------------------------------
# Spectra of one mesh
# ---------------------------------------------------------------------------------------------


@dataclass
class _Clock:
    """Seconds spent per kind of work (mutable accumulator, reported in the JSON)."""

    seconds: dict = field(default_factory=dict)
    counts: dict = field(default_factory=dict)

    def add(self, key: str, dt: float) -> None:
        self.seconds[key] = self.seconds.get(key, 0.0) + dt
        self.counts[key] = self.counts.get(key, 0) + 1


def mesh_spectra(
    problem: BundleProblem,
    loops: Sequence[np.ndarray],
    w: np.ndarray,
    phases: np.ndarray,
    k: int,
    checks: Sequence[tuple[np.ndarray, float]] = (),
    clock: _Clock | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Area-normalized descriptors of every swept phase and of the two real ends on one mesh.

    Parameters
    ----------
    problem : BundleProblem
    loops : sequence of (p,) int arrays
        The reference loops on this mesh.
    w : (len(loops),) int array
        From :func:`tube_weights`: reference loop j has holonomy phase ``t·w_j``.
    phases : (P,) array
        Values of t.
    k : int
        Descriptor length (the trivial bundle is solved with k + 1 and drops λ₀ = 0).
    checks : sequence of (loop, factor)
        Loops of this mesh whose holonomy phase must come out as ``factor · t`` (mod 1), e.g.
        ``(tube, 1.0)`` and ``(along, 0.0)``.
    clock : _Clock, optional

    Returns
    -------
    sweep : (P, k) array
    ends : (2, k) array
        The real bundles at t = 0 and ½, from the real solver, labelled by sign holonomies.
    agreement : float
        Largest relative difference between the sweep's t = 0 / ½ rows and ``ends`` (NaN when
        the grid holds neither).

    Raises
    ------
    PhaseMappingError
        Non-unimodular exponent matrix, a check that fails, or a real end whose χ differs
        from the one the mapped phases give.
    """
    clock = clock or _Clock()
    E_inv = integer_inverse(exponent_matrix(problem, loops), "reference exponent matrix")
    c0, c_half = real_end_chis(problem, loops, w)
    area = problem.info.area
    sweep = np.empty((len(phases), k))
    for i, t in enumerate(phases):
        a = generator_phases(E_inv, t * np.asarray(w, dtype=np.float64))
        for loop, factor in checks:
            got = loop_phase(problem, loop, a)
            if circular_gap(got, factor * t) > PHASE_TOL:
                raise PhaseMappingError(
                    f"t = {t:g}: mapped phases {a.tolist()} give {got:.12g} along a check "
                    f"loop, wanted {factor * t:g}"
                )
        chi = real_chi(a)
        end = c0 if t < PHASE_TOL else c_half if t > 0.5 - PHASE_TOL else None
        if end is not None and chi != end:
            raise PhaseMappingError(
                f"t = {t:g}: the mapped phases are the real bundle {chi}, but the sign "
                f"holonomies name {c0} (t = 0) and {c_half} (t = 1/2)"
            )
        trivial = chi is not None and "1" not in chi
        t0 = time.perf_counter()
        s = holonomy_spectrum(problem, a, k + int(trivial), keep_eigenvectors=False)
        clock.add("real_phase_solves" if s.real else "complex_solves", time.perf_counter() - t0)
        lam = np.asarray(s.eigenvalues) * area
        sweep[i] = lam[1:] if trivial else lam
    t0 = time.perf_counter()
    real = solve_bundles(problem, k + 1, [c0, c_half], workers=1, keep_eigenvectors=False)
    clock.add("real_end_solves", time.perf_counter() - t0)
    ends = np.empty((2, k))
    for j, b in enumerate(real.bundles):
        lam = np.asarray(b.eigenvalues) * area
        ends[j] = lam[1:] if b.trivial else lam[:-1]
    gaps = []
    for j, t_end in enumerate((0.0, 0.5)):
        hit = np.flatnonzero(np.abs(phases - t_end) < PHASE_TOL)
        if hit.size:
            gaps.append(float(np.max(np.abs(sweep[hit[0]] - ends[j]) / np.abs(ends[j]))))
    return sweep, ends, (max(gaps) if gaps else float("nan"))


# ---------------------------------------------------------------------------------------------
# The sweep
# ---------------------------------------------------------------------------------------------


def _check_phases(phases) -> np.ndarray:
    p = np.asarray(phases, dtype=np.float64).ravel()
    if p.size == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"phases must be a non-empty list of finite numbers, got {p.tolist()}")
    if np.any(p < -PHASE_TOL) or np.any(p > 0.5 + PHASE_TOL):
        raise ValueError(f"phases must lie in [0, 1/2] (t -> -t is symmetric), got {p.tolist()}")
    if np.any(np.diff(p) <= 0):
        raise ValueError(f"phases must be strictly increasing, got {p.tolist()}")
    return np.clip(p, 0.0, 0.5)


def run_sweep(
    case: Case,
    phases: Sequence[float] | np.ndarray = PHASES,
    n_frames: int = 30,
    k: int = 30,
    n_noise: int = 20,
    n_remesh: int = 10,
    noise_sigma: float = 0.1,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> SweepResult:
    """SNR of the flat U(1) bundle with phase t around the tube, for every t of ``phases``.

    The frames, noise draws (seeds ``seed + 1000 + j``) and remeshings (``seed + 2000 + j``)
    are those of :func:`experiments.deformation.run_case` with the same arguments, so the real
    ends reproduce its SNRs of the two bundles that are +1 along the handle.

    Parameters
    ----------
    case : Case
    phases : sequence of float
        Strictly increasing values of t in [0, ½].
    n_frames : int
        Frames of the thickening (≥ 2).
    k : int
        Eigenvalues per descriptor; the selection grid is ``K_GRID`` up to k.
    n_noise : int
        Noise draws of frame 1 (≥ 4; split into folds A and B).
    n_remesh : int
        Remeshings of frame 1 (0 to skip; the remesh SNR is NaN with fewer than 2 usable).
    noise_sigma : float
        Normal noise, relative to the mean edge length.
    seed : int
    progress : callable, optional
        ``progress(message)`` after every mesh.

    Returns
    -------
    SweepResult

    Raises
    ------
    PhaseMappingError
        On frame 1, any frame or any noise draw (remeshings that fail are left out).
    """
    phases = _check_phases(phases)
    if n_frames < 2:
        raise ValueError(f"need at least 2 frames, got {n_frames}")
    if n_noise < 4:
        raise ValueError(f"need at least 4 noise draws (two folds of 2), got {n_noise}")
    if k < 1:
        raise ValueError(f"k must be positive, got {k}")
    t_start = time.perf_counter()
    say = progress or (lambda msg: None)
    clock = _Clock()
    frames = thickening_frames(case.V, case.F, case.center, case.radius, case.amount, n_frames)

    def prep(V, F):
        t0 = time.perf_counter()
        p = prepare(V, F)
        clock.add("prepare", time.perf_counter() - t0)
        return p

    p1 = prep(frames[0], case.F)
    ref_loops = reference_loops(p1)
    w = tube_weights(p1, ref_loops, case.tube_loop, case.along_loop)
    # same connectivity on frames and noise draws: the frame-1 loops are loops there too
    checks = [(case.tube_loop, 1.0), (case.along_loop, 0.0)]
    real_chis = real_end_chis(p1, ref_loops, w)
    agreement = []

    def on_mesh(p, loops, chk):
        sw, ends, gap = mesh_spectra(p, loops, w, phases, k, chk, clock)
        if np.isfinite(gap):
            agreement.append(gap)
        return sw, ends

    frame_sw, frame_real = [], []
    for t in range(n_frames):
        p = p1 if t == 0 else prep(frames[t], case.F)
        sw, ends = on_mesh(p, ref_loops, checks)
        frame_sw.append(sw)
        frame_real.append(ends)
        say(f"{case.name}: frame {t + 1}/{n_frames}")
    noise_sw, noise_real = [], []
    for j in range(n_noise):
        t0 = time.perf_counter()
        Vn = add_noise(frames[0], case.F, noise_sigma, seed=seed + 1000 + j)
        clock.add("perturb", time.perf_counter() - t0)
        sw, ends = on_mesh(prep(Vn, case.F), ref_loops, checks)
        noise_sw.append(sw)
        noise_real.append(ends)
        say(f"{case.name}: noise draw {j + 1}/{n_noise}")
    rem_sw, rem_real, total = [], [], 0
    for j in range(n_remesh):
        total += 1
        try:
            t0 = time.perf_counter()
            Vr, Fr = remesh(frames[0], case.F, seed=seed + 2000 + j)
            clock.add("perturb", time.perf_counter() - t0)
            p = prep(Vr, Fr)
            loops = [transfer_loop(p1.V, lp, p.V, p.F) for lp in ref_loops]
            chk = [(transfer_loop(p1.V, lp, p.V, p.F), f) for lp, f in checks]
            sw, ends = on_mesh(p, loops, chk)
        except (ValueError, RuntimeError) as exc:
            # a transfer that is not a homology basis here: left out of every phase alike
            log.warning("%s remesh %d left out: %s", case.name, j, exc)
        else:
            rem_sw.append(sw)
            rem_real.append(ends)
        say(f"{case.name}: remeshing {j + 1}/{n_remesh}")

    kgrid = [kk for kk in K_GRID if kk <= k] or [k]
    F_sw = np.stack(frame_sw, axis=1)  # (P, T, k)
    N_sw = np.stack(noise_sw, axis=1)
    R_sw = np.stack(rem_sw, axis=1) if rem_sw else np.empty((len(phases), 0, k))
    F_re = np.stack(frame_real, axis=1)  # (2, T, k)
    N_re = np.stack(noise_real, axis=1)
    R_re = np.stack(rem_real, axis=1) if rem_real else np.empty((2, 0, k))

    def score(Fa, Na, Ra):
        out = [select_and_score(Fa[i], Na[i], Ra[i], kgrid) for i in range(len(Fa))]
        sel, sn, sr, gn, gr = zip(*out, strict=True)
        return tuple(sel), np.array(sn), np.array(sr), np.array(gn), np.array(gr)

    sel, sn, sr, gn, gr = score(F_sw, N_sw, R_sw)
    rsel, rsn, rsr, _, _ = score(F_re, N_re, R_re)
    end_gap = max(agreement) if agreement else float("nan")
    if end_gap > END_TOL:
        raise PhaseMappingError(
            f"{case.name}: the sweep's t = 0 / 1/2 spectra differ from the real solver's by "
            f"{end_gap:.2e} (relative), above {END_TOL:g}"
        )
    timing = {
        "seconds": {key: round(v, 3) for key, v in clock.seconds.items()},
        "counts": dict(clock.counts),
    }
    return SweepResult(
        case=case.name,
        description=case.description,
        phases=phases,
        frames=n_frames,
        k=k,
        k_grid=tuple(kgrid),
        weights=np.asarray(w, dtype=np.int64),
        real_chis=real_chis,
        eigenvalues=F_sw,
        snr_noise=sn,
        snr_remesh=sr,
        selected=sel,
        grid_noise=gn,
        grid_remesh=gr,
        real_eigenvalues=F_re,
        real_snr_noise=rsn,
        real_snr_remesh=rsr,
        real_selected=rsel,
        end_agreement=end_gap,
        noise_draws=n_noise,
        remeshes_used=len(rem_sw),
        remeshes_total=total,
        seconds=time.perf_counter() - t_start,
        timing=timing,
    )


# ---------------------------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------------------------


def main(
    out: str | os.PathLike,
    frames: int | None = None,
    quick: bool = False,
    kitten: bool = True,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run the sweep on genus 1 and (unless ``kitten`` is False or the file is missing) the kitten.

    Parameters
    ----------
    out : path-like
        Output folder.
    frames : int, optional
        Frames per sequence (default 30; 4 with ``quick``).
    quick : bool
        Small genus-1 mesh, 5 phases, k = 10 and few draws: a minute or two.
    kitten : bool
        Also run the kitten's tail (``data/meshes/kitten.off``).
    progress : callable, optional
        Default: lines on stderr.

    Returns
    -------
    dict
        The document written to ``sweep.json``.
    """
    say = progress or (lambda msg: print(msg, file=sys.stderr, flush=True))
    if quick:
        cfg = dict(k=10, n_noise=6, n_remesh=3)
        phases = np.linspace(0.0, 0.5, 5)
        n_frames = 4 if frames is None else frames
        cases = [lambda: genus_case(1, 12)]
    else:
        cfg = dict(k=30, n_noise=20, n_remesh=10)
        phases = PHASES
        n_frames = 30 if frames is None else frames
        cases = [lambda: genus_case(1, 24)]
    if kitten and KITTEN.exists():
        cases.insert(0, kitten_case)
    elif kitten:
        say(f"holonomy sweep: {KITTEN} not found, kitten left out")
    results = []
    for make in cases:
        case = make()
        say(
            f"holonomy sweep {case.name}: {len(case.V)} vertices, {n_frames} frames, "
            f"{len(phases)} phases"
        )
        res = run_sweep(case, phases=phases, n_frames=n_frames, progress=say, **cfg)
        results.append(res)
        v = verdict(res)["spread"]
        say(
            f"holonomy sweep {case.name}: last-frame SNR (noise) t=0 "
            f"{res.real_snr_noise[0, -1]:.1f}, t=1/2 {res.real_snr_noise[1, -1]:.1f}, best "
            f"intermediate t={v['noise'].get('best_intermediate_phase', float('nan')):g} "
            f"{v['noise'].get('best_intermediate_snr', float('nan')):.1f}; {res.seconds:.0f} s"
        )
    params = {
        "quick": quick,
        "frames": n_frames,
        "phases": phases,
        "noise_sigma": 0.1,
        "seed": 0,
        "order": 1,
        "normalization": "area",
        "k_grid": list(K_GRID),
        "metrics": list(METRICS),
        "cases": {r.case: r.description for r in results},
        **cfg,
    }
    return write_outputs(results, out, params)
