"""The descriptors the retrieval studies compare, from mesh files and from an index's spectra.

``baseline``
    Classic Shape-DNA computed independently of our FEM: ``-igl.cotmatrix`` and
    ``igl.massmatrix(FULL)``, ``scipy.sparse.linalg.eigsh`` in shift-invert mode; λ_1..λ_k · area
    (:func:`baseline_spectra`).
``trivial``, ``pooled``, ``ranked``
    Our trivial-bundle Shape-DNA (P1) and the two basis-invariant multi-bundle forms, cut from
    the spectra an index stores (:func:`descriptors_from_index`). *pooled*: all nontrivial
    eigenvalues of all bundles merged and sorted; *ranked*: the bundles' spectra ordered among
    themselves. The labels χ of the bundles depend on the chosen generators, so a descriptor
    compared across meshes must not depend on them.
``hks``, ``hks-bundle``
    The area-averaged heat kernel signature: the heat trace ``Σ_{i=1..k} e^{-t λ_i}`` of the
    area-normalized trivial eigenvalues (λ_0 dropped) at :data:`HKS_TIMES` log-spaced times from
    ``4 ln 10 / (4π k)`` to ``4 ln 10 / (4π)`` (the Sun–Ovsjanikov–Guibas range for Weyl-law
    eigenvalues ``λ_i ≈ 4π i`` of a unit-area surface; fixed times, the same for every shape);
    and for β ≥ 1 the mean heat trace of the nontrivial bundles (:func:`bundle_heat_traces`).
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import validate_mesh
from descriptors.signatures.heat import heat_trace
from retrieval.parallel import process_map

HKS_TIMES = 16
SOG = 4.0 * np.log(10.0)


# ---------------------------------------------------------------------------------------------
# The baseline: libigl cotangent Laplacian, scipy eigsh
# ---------------------------------------------------------------------------------------------


def cotan_spectrum(V: np.ndarray, F: np.ndarray, k: int) -> tuple[np.ndarray, float]:
    """First ``k`` eigenvalues of ``-cotmatrix x = λ massmatrix(FULL) x`` and the surface area.

    Parameters
    ----------
    V : (n, 3) float array
    F : (m, 3) int array
        A validated mesh (libigl checks nothing).
    k : int

    Returns
    -------
    eigenvalues : (k,) array, ascending (λ_0 ≈ 0 included)
    area : float
    """
    import igl
    from scipy.sparse.linalg import eigsh

    A = -igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_FULL)
    area = float(M.sum())
    # shift-invert about a small negative shift: A is singular (constants)
    shift = -0.01 * 4 * np.pi / area
    vals = eigsh(A.tocsc(), k=k, M=M.tocsc(), sigma=shift, which="LM", return_eigenvectors=False)
    return np.sort(vals), area


def _baseline_one(path: str, k: int) -> tuple[np.ndarray, float]:
    from threadpoolctl import threadpool_limits

    # the index already reported each mesh's validation warnings; do not repeat them here
    mesh_log = logging.getLogger("descriptors.mesh.validate")
    level = mesh_log.level
    mesh_log.setLevel(logging.ERROR)
    try:
        with threadpool_limits(1):
            V, F = read_mesh(path)
            V, F, _ = validate_mesh(V, F)
    finally:
        mesh_log.setLevel(level)
    with threadpool_limits(1):
        return cotan_spectrum(V, F, k + 1)


def baseline_spectra(paths: list[str], k: int, jobs: int = 1) -> list[tuple[np.ndarray, float]]:
    """Baseline spectra (k + 1 eigenvalues) and areas of mesh files, in parallel.

    Parameters
    ----------
    paths : list of str
        Mesh files.
    k : int
    jobs : int
        Worker processes (:func:`retrieval.parallel.process_map`; 1: in this process).

    Returns
    -------
    list of ((k + 1,) array, float)
        In the order of ``paths``.
    """
    tasks = [(str(i), (p, k)) for i, p in enumerate(paths)]
    done = dict(process_map(_baseline_one, tasks, jobs))
    return [done[key] for key, _ in tasks]


# ---------------------------------------------------------------------------------------------
# Shape-DNA from the index
# ---------------------------------------------------------------------------------------------


def descriptors_from_index(shapes: pd.DataFrame, spectra: pd.DataFrame, k: int) -> dict:
    """``{"trivial", "pooled", "ranked"}`` → list of (d,) arrays, in ``shapes`` order."""
    out = {"trivial": [], "pooled": [], "ranked": []}
    groups = dict(tuple(spectra.groupby("shape", sort=False)))
    for rec in shapes.itertuples(index=False):
        g = groups[rec.id].sort_values(["chi", "i"])
        area = float(rec.area)
        lam = {c: gg["eigenvalue"].to_numpy() * area for c, gg in g.groupby("chi", sort=True)}
        triv = "0" * int(rec.beta)
        t = lam[triv][1 : k + 1]
        others = [lam[c][:k] for c in sorted(lam) if c != triv]
        out["trivial"].append(t)
        if others:
            out["pooled"].append(np.concatenate([t, np.sort(np.concatenate(others))]))
            order = sorted(range(len(others)), key=lambda i: tuple(others[i]))
            out["ranked"].append(np.concatenate([t] + [others[i] for i in order]))
        else:
            out["pooled"].append(t)
            out["ranked"].append(t)
    return out


# ---------------------------------------------------------------------------------------------
# Heat traces
# ---------------------------------------------------------------------------------------------


def hks_times(k: int, n: int = HKS_TIMES) -> np.ndarray:
    """Fixed log-spaced times for area-normalized spectra truncated at k (module docstring)."""
    return np.geomspace(SOG / (4 * np.pi * k), SOG / (4 * np.pi), n)


def hks_descriptor(trivial: np.ndarray, k: int, n: int = HKS_TIMES) -> np.ndarray:
    """Heat trace of the area-normalized trivial eigenvalues λ_1..λ_k at :func:`hks_times`.

    On a unit-area surface the area-averaged HKS equals the heat trace, so this is the HKS
    averaged over the surface; scaling the shape leaves it unchanged.
    """
    return heat_trace(np.asarray(trivial, dtype=float)[:k], hks_times(k, n))


def bundle_heat_traces(
    shapes: pd.DataFrame, spectra: pd.DataFrame, k: int, n: int = HKS_TIMES
) -> list[np.ndarray | None]:
    """Mean heat trace of the nontrivial bundles (first k area-normalized eigenvalues each).

    One (n,) array per shape in ``shapes`` order, ``None`` where the shape has no nontrivial
    bundle (β = 0). The mean runs over the bundles the index solved: all 2^β − 1 nontrivial
    ones up to the cap, the lowest-8 beyond.
    """
    t = hks_times(k, n)
    groups = dict(tuple(spectra.groupby("shape", sort=False)))
    out = []
    for rec in shapes.itertuples(index=False):
        g = groups[rec.id].sort_values(["chi", "i"])
        triv = "0" * int(rec.beta)
        traces = [
            heat_trace(gg["eigenvalue"].to_numpy()[:k] * float(rec.area), t)
            for c, gg in g.groupby("chi", sort=True)
            if c != triv
        ]
        out.append(np.mean(traces, axis=0) if traces else None)
    return out
