"""A generated labelled dataset of genus-0 shapes: deformed spheres, deterministic under a seed.

The generated dataset of :mod:`experiments.datasets` has genus 1–3 only; on genus 0 every real
line bundle is trivial and only bundles with curvature can add anything to classic Shape-DNA,
so the connection descriptor study needs classes of spheres. Each class is one map of the unit
sphere (:data:`CLASSES`); the classes come in close pairs (a few per cent apart in the
spectra), so that the variants make retrieval imperfect:

=================  ===========================================================================
``ellipsoid``      axes 1, 0.8, 0.6
``ellipsoid_flat`` axes 1, 0.8, 0.54
``egg``            the ellipsoid, radius ``1 + 0.2 x`` (one end blunter)
``egg_strong``     radius ``1 + 0.28 x``
``peanut``         axes 1.3, 0.8, 0.8, a waist ``1 − 0.25 e^{−(x/0.3)²}``
``peanut_deep``    waist depth 0.32
``bump``           the ellipsoid with one bump (height 0.25) on its top
``bumps``          the ellipsoid with that bump and a second one on its side
=================  ===========================================================================

Variants (member ``j`` uses kind ``VARIANTS[j % 5]``, as in :mod:`experiments.datasets`):
``resample`` (the map applied to a randomly rotated Fibonacci sphere of a random vertex count),
``bend``, ``noise`` (normal noise of :data:`experiments.datasets.NOISE` mean edge lengths),
``remesh`` and ``moved`` (a scale factor in [0.7, 1.4]); every member gets a rigid motion.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from descriptors.surfaces.perturbations import (
    random_rotation,
)
from descriptors.surfaces.sphere import fibonacci_sphere, sphere
from experiments.datasets import VARIANTS, member_seed, vary, write_members

AXES = np.array([1.0, 0.8, 0.6])


def _axes(a: float, b: float, c: float) -> Callable[[np.ndarray], np.ndarray]:
    return lambda P: P * np.array([a, b, c])


def _egg(gain: float) -> Callable[[np.ndarray], np.ndarray]:
    return lambda P: P * (1 + gain * P[:, :1]) * AXES


def _peanut(depth: float) -> Callable[[np.ndarray], np.ndarray]:
    def f(P: np.ndarray) -> np.ndarray:
        waist = 1 - depth * np.exp(-((P[:, 0] / 0.3) ** 2))
        return P * np.column_stack([np.ones(len(P)), waist, waist]) * np.array([1.3, 0.8, 0.8])

    return f


def _bumps(centres: list[tuple[float, float, float]]) -> Callable[[np.ndarray], np.ndarray]:
    def f(P: np.ndarray) -> np.ndarray:
        r = np.ones(len(P))
        for c in centres:
            r += 0.25 * np.exp(-np.sum((P - np.asarray(c)) ** 2, axis=1) / 0.08)
        return P * r[:, None] * AXES

    return f


CLASSES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "ellipsoid": _axes(1.0, 0.8, 0.6),
    "ellipsoid_flat": _axes(1.0, 0.8, 0.54),
    "egg": _egg(0.2),
    "egg_strong": _egg(0.28),
    "peanut": _peanut(0.25),
    "peanut_deep": _peanut(0.32),
    "bump": _bumps([(0.0, 0.0, 1.0)]),
    "bumps": _bumps([(0.0, 0.0, 1.0), (0.0, 1.0, 0.0)]),
}


def base_shape(cls: str, quick: bool, seed: int | None) -> tuple[np.ndarray, np.ndarray]:
    """One sample of a class: the icosphere (``seed`` None) or an independent Fibonacci one."""
    if seed is None:
        P, F = sphere(3 if quick else 4)
    else:
        rng = np.random.default_rng(seed)
        P, F = fibonacci_sphere(int(rng.integers(500, 800) if quick else rng.integers(2000, 3000)))
        P = P @ random_rotation(rng).T
    return CLASSES[cls](P), F


def make_member(cls: str, j: int, quick: bool, seed: int) -> tuple[np.ndarray, np.ndarray, str]:
    """Member ``j`` of class ``cls`` and its variant kind, deterministic in ``seed``."""
    kind = VARIANTS[j % len(VARIANTS)]
    s = member_seed(seed, CLASSES, cls, j)
    V, F = vary(lambda sd: base_shape(cls, quick, seed=sd), kind, s)
    return V, F, kind


def write_dataset(
    out: str | os.PathLike,
    quick: bool = False,
    seed: int = 0,
    members: int | None = None,
    classes=None,
) -> Path:
    """Write the genus-0 dataset as OFF files in ``out/<class>/`` and ``out/manifest.csv``.

    Parameters
    ----------
    out : path-like
    quick : bool
        Coarse meshes (642 vertices) and 5 members per class.
    seed : int
    members : int, optional
        Members per class (default 5 quick, 8 full).
    classes : sequence of str, optional
        Default: all of :data:`CLASSES`.

    Returns
    -------
    pathlib.Path
        The manifest (``path,label,genus,variant,vertices``; paths relative to ``out``).
    """
    classes = tuple(classes or CLASSES)
    for cls in classes:
        if cls not in CLASSES:
            raise ValueError(f"unknown class {cls!r}; choose from {', '.join(CLASSES)}")
    return write_members(
        Path(out),
        classes,
        members or (5 if quick else 8),
        lambda cls, j: make_member(cls, j, quick, seed),
        lambda cls: 0,
    )
