"""Deformation sensitivity of the bundle spectra (seed §4.1.3, Fig. 6).

A sequence of frames thickens one handle of a shape by a normal offset weighted by a smooth bump
around a point of the handle's tube. Only vertex positions change, so every frame has the same
connectivity. For every frame, the first ``k`` eigenvalues of every bundle are computed (P1).

Bundle labels
-------------
The tree–cotree generators depend on edge lengths, so each frame may choose different loops. The
label of a bundle is therefore fixed by its *holonomy* along the generator loops of frame 1 (a
basis of H_1; the holonomies along a basis determine the bundle): every frame, noise draw and
remeshing is relabelled by the signature of its bundles along those loops. Remeshings have other
vertices, so the loops are transferred first (nearest vertex of every few loop vertices, joined
by shortest paths on the new mesh); a transfer that does not give a one-to-one matching is
reported and that remeshing is left out of the per-bundle spreads.

Which loop is the "tunnel loop"
-------------------------------
On a handle, the *tube loop* (meridian) goes around the tube and links its core; the *along loop*
(longitude, the tunnel loop of Dey et al.) goes along the handle, around the tunnel. The paper's
"sign flips across the tunnel loop" means the cut along the longitude is active, i.e. a section
changes sign once around the tube: holonomy −1 along the tube loop. Such sections must oscillate
around the tube, with energy ~ 1/(4 r²) for tube radius r, so their eigenvalues should respond to
thickening. Each bundle's holonomies along the tube loop and the along loop of the thickened handle
are recorded (``hol_tube``, ``hol_along``), found by geometry (waypoint loops on the synthetic
shapes; on the kitten the shortest generator loop wraps the tail and the other runs along it).

Sensitivity
-----------
For bundle ξ and frame t: ``d_t`` = distance between the descriptors (the first k area-normalized
eigenvalues λ·A; Euclidean or log) of frame t and frame 1; the spread ``s`` = standard deviation of
the same distance between independent perturbed copies of frame 1 (normal noise draws, same
connectivity; and remeshings) and frame 1; SNR_t = d_t / s (0 at frame 1). The detection frame is
the first frame with SNR > 3. Following DESIGN §4, (k, distance) is chosen per descriptor by
cross-validation: the draws are split in two folds, the pair with the largest mean SNR on fold A
is selected and the SNR reported is computed with the spread of fold B (never seen by the
selection).
"""

from __future__ import annotations

import logging
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import igl
import numpy as np
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from descriptors.bundles.solve import BundleProblem, Spectra, load_mesh, prepare, solve_bundles
from descriptors.discretization.gauge import holonomy, vertex_signs
from descriptors.mesh.validate import edge_graph
from experiments.data import MESHES

log = logging.getLogger(__name__)

K_GRID = (5, 10, 20, 30)
METRICS = ("euclidean", "log")
DETECT = 3.0
KITTEN = MESHES / "kitten.off"


# ---------------------------------------------------------------------------------------------
# Geometry: bump, frames, loops
# ---------------------------------------------------------------------------------------------


def bump_weights(V: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    """Smooth compactly supported bump ``(1 − (d/radius)²)³`` (C², zero for d ≥ radius).

    Parameters
    ----------
    V : (n, 3) array
    center : (3,) array
    radius : float

    Returns
    -------
    (n,) array in [0, 1]
    """
    d2 = np.sum((np.asarray(V) - np.asarray(center)) ** 2, axis=1) / radius**2
    return np.clip(1.0 - d2, 0.0, None) ** 3


def thickening_frames(
    V: np.ndarray, F: np.ndarray, center: np.ndarray, radius: float, amount: float, n_frames: int
) -> list[np.ndarray]:
    """Vertex positions of a thickening sequence (frame 1 = ``V``).

    Frame t (1-based) moves every vertex along the frame-1 vertex normal by
    ``amount · (t − 1)/(n_frames − 1) · bump(x)``.

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
    center : (3,) array
        Centre of the bump.
    radius : float
        Support radius of the bump.
    amount : float
        Largest normal offset (reached at the last frame, at the bump's centre).
    n_frames : int

    Returns
    -------
    list of (n, 3) arrays
    """
    if n_frames < 2:
        raise ValueError(f"need at least 2 frames, got {n_frames}")
    N = igl.per_vertex_normals(V, F)
    w = bump_weights(V, center, radius)
    return [V + (amount * t / (n_frames - 1)) * w[:, None] * N for t in range(n_frames)]


def waypoint_loop(V: np.ndarray, F: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Closed vertex loop through the vertices nearest to ``points``, joined by shortest paths.

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
    points : (p, 3) array
        Waypoints in loop order (the last is joined back to the first).

    Returns
    -------
    (q,) int array
        Closed vertex walk (consecutive vertices share an edge; first vertex not repeated).
    """
    _, idx = cKDTree(V).query(np.asarray(points, dtype=float))
    idx = np.asarray(idx, dtype=np.int64)
    keep = np.r_[True, idx[1:] != idx[:-1]]
    idx = idx[keep]
    if len(idx) > 1 and idx[0] == idx[-1]:
        idx = idx[:-1]
    if len(idx) < 3:
        raise ValueError("a waypoint loop needs at least 3 distinct nearest vertices")
    G = edge_graph(V, F)
    _, pred = dijkstra(G, directed=False, indices=idx, return_predecessors=True)
    walk: list[int] = []
    for a in range(len(idx)):
        src, dst = a, idx[(a + 1) % len(idx)]
        path = [int(dst)]
        while path[-1] != idx[src]:
            p = pred[src, path[-1]]
            if p < 0:
                raise ValueError("waypoints lie on different components")
            path.append(int(p))
        walk.extend(path[::-1][:-1])  # from idx[src] up to, not including, dst
    return np.asarray(walk, dtype=np.int64)


def transfer_loop(
    V0: np.ndarray, loop: np.ndarray, V1: np.ndarray, F1: np.ndarray, stride: int = 3
) -> np.ndarray:
    """Transfer a vertex loop of one mesh to another mesh of the same surface.

    Every ``stride``-th vertex of ``loop`` is mapped to the nearest vertex of ``V1``; consecutive
    images are joined by shortest paths on ``(V1, F1)``.
    """
    loop = np.asarray(loop)
    pts = V0[loop[:: max(1, stride)]]
    return waypoint_loop(V1, F1, pts)


def circle_points(center, u, v, radius: float, n: int = 24) -> np.ndarray:
    """``n`` points of the circle ``center + radius (cos φ u + sin φ v)``."""
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.asarray(center, float)[None] + radius * (
        np.cos(phi)[:, None] * np.asarray(u, float) + np.sin(phi)[:, None] * np.asarray(v, float)
    )


# ---------------------------------------------------------------------------------------------
# Cases
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """A shape, the bump that thickens one handle, and the handle's reference loops."""

    name: str
    V: np.ndarray = field(repr=False)
    F: np.ndarray = field(repr=False)
    center: np.ndarray
    radius: float
    amount: float
    tube_loop: np.ndarray = field(repr=False)
    along_loop: np.ndarray = field(repr=False)
    description: str = ""
    up: str = "z"  # display only: the up axis of the renderings


def genus_case(genus: int, resolution: int) -> Case:
    """Thicken the last handle of :func:`descriptors.surfaces.shapes.genus_surface` at its outer
    side.

    The handle is the torus of core radius 1 and tube radius 0.35 centred at
    ``x = (genus − 1)·0.9``; the bump (radius 0.8, amplitude 0.15) is centred on the core circle
    at its outermost point ``(c + 1, 0, 0)``, inside the tube, so on the surface (0.35 away) the
    largest offset is 0.15·(1 − (0.35/0.8)²)³ ≈ 0.08, about 23 % of the tube radius.
    """
    from descriptors.surfaces.shapes import genus_surface

    V, F = genus_surface(genus, resolution)
    c = (genus - 1) * 0.9
    R, r = 1.0, 0.35
    center = np.array([c + R, 0.0, 0.0])
    tube = waypoint_loop(V, F, circle_points(center, [1, 0, 0], [0, 0, 1], r, 24))
    along = waypoint_loop(V, F, circle_points([c, 0, r], [1, 0, 0], [0, 1, 0], R, 32))
    reach = 0.15 * bump_weights(V, center, 0.8).max()
    return Case(
        f"genus{genus}",
        V,
        F,
        center,
        0.8,
        0.15,
        tube,
        along,
        f"genus_surface({genus}, {resolution}): bump of radius 0.8 centred at "
        f"({c + R:.2f}, 0, 0) on the core circle of the last handle (tube radius 0.35); "
        f"largest normal offset on the surface {reach:.3f} at the last frame",
    )


def kitten_case(path: str | os.PathLike = KITTEN) -> Case:
    """Thicken the kitten's tail.

    The kitten is genus 1; its tail joins the body at both ends and forms the handle. The region
    is chosen by geometry: the shortest tree–cotree generator loop wraps around the tail (0.6
    long vs 1.8 for the other, which runs along the tail through the body); the bump is centred
    at that loop's centroid with radius 2.5 times its mean radius, and the largest normal offset
    is half its mean radius (less on the surface, which lies about one mean radius from the
    centre).
    """
    V, F = load_mesh(path)
    problem = prepare(V, F)
    loops = [g.vertices for g in problem.generators.generators if g.kind == "loop"]
    lengths = [float(np.linalg.norm(V[lp] - V[np.roll(lp, -1)], axis=1).sum()) for lp in loops]
    order = np.argsort(lengths)
    tube, along = loops[order[0]], loops[order[1]]
    center = V[tube].mean(axis=0)
    rho = float(np.linalg.norm(V[tube] - center, axis=1).mean())
    reach = 0.5 * rho * bump_weights(problem.V, center, 2.5 * rho).max()
    return Case(
        "kitten",
        problem.V,
        problem.F,
        center,
        2.5 * rho,
        0.5 * rho,
        np.asarray(tube),
        np.asarray(along),
        f"kitten.off: bump of radius {2.5 * rho:.3f} centred at the centroid "
        f"({center[0]:.3f}, {center[1]:.3f}, {center[2]:.3f}) of the shortest generator "
        f"loop (length {lengths[order[0]]:.3f}, around the tail, mean radius {rho:.3f}); "
        f"largest normal offset on the surface {reach:.3f} at the last frame",
        up="y",
    )


# ---------------------------------------------------------------------------------------------
# Spectra with labels fixed by holonomy
# ---------------------------------------------------------------------------------------------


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


def pooled(spec: dict[str, np.ndarray], k: int) -> np.ndarray:
    """Basis-invariant multi-bundle descriptor: trivial block, then all nontrivial sorted."""
    chis = sorted(spec)
    triv = [c for c in chis if set(c) == {"0"}][0]
    rest = np.sort(np.concatenate([spec[c][:k] for c in chis if c != triv]))
    return np.concatenate([spec[triv][:k], rest])


def _descriptors(spec: dict[str, np.ndarray], k: int) -> dict[str, np.ndarray]:
    d = {c: v[:k] for c, v in spec.items()}
    d["pooled"] = pooled(spec, k)
    return d


def _dist(a: np.ndarray, b: np.ndarray, metric: str) -> float:
    if metric == "log":
        return float(np.linalg.norm(np.log(a) - np.log(b)))
    return float(np.linalg.norm(a - b))


# ---------------------------------------------------------------------------------------------
# The experiment
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DeformationResult:
    """Everything measured on one case."""

    case: str
    description: str
    chis: tuple[str, ...]
    hol_tube: dict
    hol_along: dict
    frames: int
    eigenvalues: dict  # chi -> (frames, k) area-normalized
    snr_noise: dict  # descriptor -> (frames,) SNR against the noise spread (fold B)
    snr_remesh: dict  # descriptor -> (frames,) SNR against the remesh spread
    selected: dict  # descriptor -> {"k", "metric"} chosen on fold A
    detect_noise: dict  # descriptor -> first frame with SNR > 3 (None: never)
    detect_remesh: dict
    remeshes_used: int
    remeshes_total: int
    seconds: float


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
    from descriptors.surfaces.shapes import add_noise, remesh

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


def run_case(
    case: Case,
    n_frames: int = 30,
    k: int = 30,
    n_noise: int = 20,
    n_remesh: int = 10,
    noise_sigma: float = 0.1,
    seed: int = 0,
    progress=None,
) -> DeformationResult:
    """Run the deformation experiment on one case.

    Parameters
    ----------
    case : Case
    n_frames : int
    k : int
        Eigenvalues per bundle (descriptor values; the trivial bundle computes k + 1).
    n_noise : int
        Noise draws of frame 1 (split into two folds for the cross-validation of (k, metric)).
    n_remesh : int
        Independent remeshings of frame 1 (0 to skip).
    noise_sigma : float
        Normal noise, relative to the mean edge length.
    seed : int
    progress : callable, optional
        ``progress(message)``.

    Returns
    -------
    DeformationResult
    """
    t0 = time.perf_counter()
    data = case_spectra(case, n_frames, k, n_noise, n_remesh, noise_sigma, seed, progress)
    p1, s1, chis = data.p1, data.s1, data.chis
    hol_tube = {b.chi: holonomies(p1, b.transition, [case.tube_loop])[0] for b in s1.bundles}
    hol_along = {b.chi: holonomies(p1, b.transition, [case.along_loop])[0] for b in s1.bundles}
    specs, noise, remeshes, total = data.frames, data.noise, data.remeshes, data.remeshes_total

    names = list(chis) + ["pooled"]
    kgrid = [kk for kk in K_GRID if kk <= k] or [k]
    half = n_noise // 2
    fold_a, fold_b = noise[:half], noise[half:]
    snr_noise, snr_remesh, selected, det_n, det_r = {}, {}, {}, {}, {}

    def snr_of(name, kk, metric, draws):
        ref = _descriptors(specs[0], kk)[name]
        d = np.array([_dist(_descriptors(sp_, kk)[name], ref, metric) for sp_ in specs])
        spread = np.std([_dist(_descriptors(dr, kk)[name], ref, metric) for dr in draws], ddof=1)
        return d / spread if spread > 0 else np.full(len(d), np.inf)

    for name in names:
        best = max(
            ((kk, m) for kk in kgrid for m in METRICS),
            key=lambda km: float(np.mean(snr_of(name, km[0], km[1], fold_a))),
        )
        selected[name] = {"k": best[0], "metric": best[1]}
        snr_noise[name] = snr_of(name, best[0], best[1], fold_b)
        snr_remesh[name] = (
            snr_of(name, best[0], best[1], remeshes)
            if len(remeshes) >= 2
            else np.full(n_frames, np.nan)
        )
        det_n[name] = _first_above(snr_noise[name])
        det_r[name] = _first_above(snr_remesh[name])
    eig = {c: np.array([sp_[c] for sp_ in specs]) for c in chis}
    return DeformationResult(
        case.name,
        case.description,
        chis,
        hol_tube,
        hol_along,
        n_frames,
        eig,
        snr_noise,
        snr_remesh,
        selected,
        det_n,
        det_r,
        len(remeshes),
        total,
        time.perf_counter() - t0,
    )


def _first_above(snr: np.ndarray, level: float = DETECT) -> int | None:
    hit = np.flatnonzero(np.nan_to_num(snr, nan=0.0) > level)
    return int(hit[0]) + 1 if len(hit) else None


# ---------------------------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------------------------


def bundle_legend(res: DeformationResult, chi: str) -> str:
    """``χ=0101 (tube −, along +)`` style label."""
    if chi == "pooled":
        return "pooled (all bundles)"
    t = "−" if res.hol_tube[chi] < 0 else "+"
    a = "−" if res.hol_along[chi] < 0 else "+"
    return f"χ={chi} (tube {t}, along {a})"


def summary_rows(res: DeformationResult) -> list[dict]:
    """One row per descriptor: selection, final SNRs, detection frames, holonomies."""
    rows = []
    for name in list(res.chis) + ["pooled"]:
        if name in res.eigenvalues:
            E = res.eigenvalues[name]
            rel = E[-1] / E[0] - 1.0
            first, mean10 = float(rel[0]), float(np.mean(np.abs(rel[:10])))
        else:
            first = mean10 = None
        rows.append(
            {
                "case": res.case,
                "descriptor": name,
                "hol_tube": res.hol_tube.get(name, 0),
                "hol_along": res.hol_along.get(name, 0),
                "rel_change_first": first,
                "mean_abs_rel_change_10": mean10,
                "k": res.selected[name]["k"],
                "metric": res.selected[name]["metric"],
                "snr_noise_last": float(res.snr_noise[name][-1]),
                "snr_noise_mean": float(np.mean(res.snr_noise[name])),
                "detect_noise": res.detect_noise[name],
                "snr_remesh_last": float(res.snr_remesh[name][-1]),
                "detect_remesh": res.detect_remesh[name],
            }
        )
    return rows


def verdict(res: DeformationResult) -> dict:
    """Which bundle responds most, and whether it flips around the thickened handle's tube."""
    bundles = [c for c in res.chis]
    score = {c: float(np.mean(res.snr_noise[c])) for c in bundles}
    best = max(score, key=score.get)
    flip = [c for c in bundles if res.hol_tube[c] < 0]
    noflip = [c for c in bundles if res.hol_tube[c] > 0]
    trivial = [c for c in bundles if set(c) == {"0"}][0]
    first = {
        c: abs(float(res.eigenvalues[c][-1, 0] / res.eigenvalues[c][0, 0] - 1)) for c in bundles
    }
    return {
        "largest_first_eigenvalue_change": max(first, key=first.get),
        "largest_first_eigenvalue_change_value": max(first.values()),
        "mean_first_change_tube_flip": float(np.mean([first[c] for c in flip])),
        "mean_first_change_no_tube_flip": float(np.mean([first[c] for c in noflip])),
        "most_responsive": best,
        "most_responsive_mean_snr": score[best],
        "most_responsive_flips_tube": bool(res.hol_tube[best] < 0),
        "most_responsive_flips_along": bool(res.hol_along[best] < 0),
        "mean_snr_tube_flip": float(np.mean([score[c] for c in flip])),
        "mean_snr_no_tube_flip": float(np.mean([score[c] for c in noflip])),
        "trivial_mean_snr": score[trivial],
        "pooled_mean_snr": float(np.mean(res.snr_noise["pooled"])),
        "ranking": sorted(score, key=score.get, reverse=True),
    }


def render_frames(case: Case, n_frames: int, path: Path) -> list[int]:
    """Render frames 1, ≈n/3, ≈2n/3 and n of the sequence, coloured by the normal offset."""
    from experiments.render import render_panels

    frames = thickening_frames(case.V, case.F, case.center, case.radius, case.amount, n_frames)
    picks = sorted({0, (n_frames - 1) // 3, 2 * (n_frames - 1) // 3, n_frames - 1})
    vmax = float(np.linalg.norm(frames[-1] - frames[0], axis=1).max()) or 1.0
    # look at the bump from outside: camera azimuth towards the bump's centre
    c = case.center - case.V.mean(axis=0)
    horiz = (0, 1) if case.up == "z" else (2, 0)
    view = (30.0, float(np.degrees(np.arctan2(c[horiz[1]], c[horiz[0]]))) - 35.0)
    panels = [
        dict(
            V=frames[t],
            F=case.F,
            values=np.linalg.norm(frames[t] - frames[0], axis=1),
            cmap="YlOrRd",
            vmin=0.0,
            vmax=vmax,
            view=view,
            up=case.up,
            title=f"frame {t + 1} (offset up to {vmax * t / (n_frames - 1):.3f})",
        )
        for t in picks
    ]
    render_panels(
        panels,
        path,
        ncols=len(panels),
        panel_px=(360, 360),
        suptitle=f"{case.name}: thickening sequence",
    )
    return [t + 1 for t in picks]


def write_outputs(
    res: DeformationResult, out: Path, params: dict, case: Case | None = None
) -> dict:
    """Write the CSV/JSON numbers and the figures of one case; return the summary document."""
    import pandas as pd

    from experiments.report import markdown_table, write_json

    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for c in res.chis:
        E = res.eigenvalues[c]
        for t in range(E.shape[0]):
            for i in range(E.shape[1]):
                rows.append((c, t + 1, i, float(E[t, i])))
    pd.DataFrame(rows, columns=["chi", "frame", "i", "eigenvalue_times_area"]).to_csv(
        out / f"{res.case}_eigenvalues.csv", index=False
    )
    snr = pd.DataFrame({"frame": np.arange(1, res.frames + 1)})
    for name in list(res.chis) + ["pooled"]:
        snr[f"{name}_noise"] = res.snr_noise[name]
        snr[f"{name}_remesh"] = res.snr_remesh[name]
    snr.to_csv(out / f"{res.case}_snr.csv", index=False)
    summary = pd.DataFrame(summary_rows(res))
    summary.to_csv(out / f"{res.case}_summary.csv", index=False)
    (out / f"{res.case}_summary.md").write_text(markdown_table(summary), encoding="utf-8")
    doc = {
        "case": res.case,
        "description": res.description,
        "frames": res.frames,
        "chis": list(res.chis),
        "hol_tube": res.hol_tube,
        "hol_along": res.hol_along,
        "selected": res.selected,
        "detect_noise": res.detect_noise,
        "detect_remesh": res.detect_remesh,
        "snr_noise": res.snr_noise,
        "snr_remesh": res.snr_remesh,
        "remeshes_used": res.remeshes_used,
        "remeshes_total": res.remeshes_total,
        "seconds": res.seconds,
        "verdict": verdict(res),
        "summary": summary_rows(res),
        "files": {
            "curves": f"{res.case}_curves.png",
            "snr": f"{res.case}_snr.png",
            "eigenvalues": f"{res.case}_eigenvalues.csv",
            "snr_csv": f"{res.case}_snr.csv",
            "summary": f"{res.case}_summary.csv",
        },
    }
    if case is not None:
        doc["files"]["frames"] = f"{res.case}_frames.png"
        doc["frames_rendered"] = render_frames(case, res.frames, out / f"{res.case}_frames.png")
    write_json(out / f"{res.case}.json", doc, params)
    plot_curves(res, out / f"{res.case}_curves.png")
    plot_snr(res, out / f"{res.case}_snr.png")
    return doc


def plot_curves(res: DeformationResult, path: Path) -> None:
    """Spectral curves (eigenvalue·area vs frame), one panel per bundle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(res.chis)
    ncols = min(4, n)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(3.2 * ncols, 2.8 * nrows),
        dpi=100,
        sharex=True,
        sharey=True,
        squeeze=False,
    )
    frames = np.arange(1, res.frames + 1)
    for ax, c in zip(axes.ravel(), res.chis, strict=False):
        E = res.eigenvalues[c]
        color = "tab:red" if res.hol_tube[c] < 0 else "tab:blue"
        ax.plot(frames, E, color=color, lw=0.8)
        ax.set_title(bundle_legend(res, c), fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("frame")
    for ax in axes[:, 0]:
        ax.set_ylabel("λ · area")
    fig.suptitle(
        f"{res.case}: spectral curves (red: sections flip sign around the thickened tube)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_snr(res: DeformationResult, path: Path) -> None:
    """SNR vs frame per descriptor (noise spread solid, remesh spread dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(14, 4.6), dpi=100, sharex=True)
    frames = np.arange(1, res.frames + 1)
    cmap = plt.get_cmap("tab20")
    names = list(res.chis) + ["pooled"]
    for j, name in enumerate(names):
        style = (
            dict(color="black", lw=2.2) if name == "pooled" else dict(color=cmap(j % 20), lw=1.2)
        )
        if name != "pooled":
            style["ls"] = "-" if res.hol_tube[name] < 0 else ":"
        sel = res.selected[name]
        lab = f"{bundle_legend(res, name)} k={sel['k']} {sel['metric']}"
        axes[0].plot(frames, res.snr_noise[name], label=lab, **style)
        axes[1].plot(frames, res.snr_remesh[name], **style)
    titles = [
        "spread over noise draws of frame 1",
        f"spread over {res.remeshes_used} remeshings of frame 1",
    ]
    for ax, title in zip(axes, titles, strict=True):
        ax.axhline(DETECT, color="grey", lw=1, ls="--")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(bottom=0.0)  # SNR is a ratio of non-negative numbers
        ax.set_xlabel("frame")
        ax.set_ylabel("distance to frame 1 / spread")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
    # outside the axes: with 16 bundles an inside legend hides the curves
    axes[1].legend(
        *axes[0].get_legend_handles_labels(),
        fontsize=6,
        ncol=1 if len(names) < 8 else 2,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
    )
    fig.suptitle(
        f"{res.case}: deformation sensitivity (solid: flips around the tube; dotted: "
        "does not; dashed line: SNR 3)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(
    out: str | os.PathLike, frames: int = 30, quick: bool = False, kitten: bool | None = None
) -> dict:
    """Run the deformation experiment (genus 1, genus 2, and the kitten when present).

    Parameters
    ----------
    out : path-like
        Output folder.
    frames : int
        Frames per sequence.
    quick : bool
        Smaller meshes, fewer eigenvalues and draws (for the demo and the tests).
    kitten : bool, optional
        Run the kitten case (default: when the file exists and not ``quick``).

    Returns
    -------
    dict
        ``{case: summary document}``.
    """
    out = Path(out)

    def progress(msg):
        print(msg, file=sys.stderr, flush=True)

    if quick:
        cfg = dict(k=20, n_noise=20, n_remesh=10)
        cases = [genus_case(1, 16), genus_case(2, 12)]
    else:
        cfg = dict(k=30, n_noise=20, n_remesh=10)
        cases = [genus_case(1, 24), genus_case(2, 18)]
    if kitten is None:
        kitten = KITTEN.exists() and not quick
    if kitten:
        cases.append(kitten_case())
    docs = {}
    for case in cases:
        params = {
            "case": case.name,
            "description": case.description,
            "frames": frames,
            "quick": quick,
            "noise_sigma": 0.1,
            "order": 1,
            "normalization": "area",
            "k_grid": list(K_GRID),
            "metrics": list(METRICS),
            "detect": DETECT,
            "vertices": int(len(case.V)),
            "faces": int(len(case.F)),
            **cfg,
        }
        progress(f"deformation {case.name}: {len(case.V)} vertices, {frames} frames")
        res = run_case(case, n_frames=frames, progress=progress, **cfg)
        docs[case.name] = write_outputs(res, out, params, case=case)
        v = docs[case.name]["verdict"]
        progress(
            f"deformation {case.name}: most responsive bundle {v['most_responsive']} "
            f"(mean SNR {v['most_responsive_mean_snr']:.1f}, flips around the tube: "
            f"{v['most_responsive_flips_tube']}), {res.seconds:.0f} s"
        )
    return docs
