"""Generated labelled datasets: mesh files plus a CSV manifest, deterministic under a seed.

Classes (several per genus; each class is one geometry, its members are variants of it):

=================  ===========================================================================
``torus_r30``      torus of revolution R = 1, r = 0.30
``torus_r34``      torus of revolution R = 1, r = 0.34
``ring_stretched`` ``genus_surface(1)`` (R = 1, r = 0.35) stretched by 1.15 along y
``g2_plain``       ``genus_surface(2)``
``g2_thick``       ``genus_surface(2)`` with one handle locally thickened (the bump of
                   :func:`experiments.thickening.genus_case`, offset 0.08)
``g2_stretched``   ``genus_surface(2)`` stretched by 1.1 along y
``g3_plain``       ``genus_surface(3)`` (full dataset only: 64 bundles per shape)
``g3_thick``       ``genus_surface(3)`` with its last handle thickened (full dataset only)
=================  ===========================================================================

The classes of one genus are deliberately close (a few per cent in the spectra), so that the
variants below make retrieval imperfect and the descriptors can be told apart.

Variants (member ``j`` of a class uses kind ``VARIANTS[j % len(VARIANTS)]``): ``resample`` (an
independent marching-cubes grid, or for tori a rotated sampling grid), ``bend`` (near-isometric
bend), ``noise`` (normal noise of 0.25 mean edge length), ``remesh`` (independent remeshing) and
``moved`` (random rigid motion and a scale factor in [0.7, 1.4], which the area normalization of
the descriptors removes). Every member also gets a rigid motion so that no descriptor can use
the pose.
"""

from __future__ import annotations

import csv
import logging
import os
import sys
from pathlib import Path

import igl
import numpy as np

from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import validate_mesh
from descriptors.surfaces.genus_surface import genus_surface
from descriptors.surfaces.perturbations import add_noise, bend, remesh, rigid_motion, scale
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments.data import MESHES
from experiments.thickening import bump_weights

log = logging.getLogger(__name__)

VARIANTS = ("resample", "bend", "noise", "remesh", "moved")
QUICK_CLASSES = ("torus_r30", "torus_r34", "ring_stretched", "g2_plain", "g2_thick", "g2_stretched")
FULL_CLASSES = QUICK_CLASSES + ("g3_plain", "g3_thick")
GENUS = {
    "torus_r30": 1,
    "torus_r34": 1,
    "ring_stretched": 1,
    "g2_plain": 2,
    "g2_thick": 2,
    "g2_stretched": 2,
    "g3_plain": 3,
    "g3_thick": 3,
}
NOISE = 0.25


def _torus(r: float, nu: int, nv: int, phase: float):
    """Torus of revolution with the sampling grid shifted by ``phase`` cells (same surface)."""
    V, F = torus_of_revolution(1.0, r, nu, nv)
    # shift the sampling along both angles: a new vertex set on the same surface
    u = np.arctan2(V[:, 1], V[:, 0]) + phase * 2 * np.pi / nu
    rho = np.hypot(V[:, 0], V[:, 1])
    v = np.arctan2(V[:, 2], rho - 1.0) + phase * 2 * np.pi / nv
    rho = 1.0 + r * np.cos(v)
    return np.column_stack([rho * np.cos(u), rho * np.sin(u), r * np.sin(v)]), F


def base_shape(cls: str, quick: bool, seed: int | None):
    """One sample of a class (``seed`` selects an independent sampling; None: the reference).

    Returns
    -------
    V : (n, 3) array
    F : (m, 3) int array
    """
    res = {1: 16, 2: 12, 3: 10} if quick else {1: 24, 2: 18, 3: 14}
    nu, nv = (36, 12) if quick else (60, 20)
    phase = 0.0 if seed is None else float(np.random.default_rng(seed).uniform(0, 1))
    if cls == "torus_r30":
        return _torus(0.30, nu, nv, phase)
    if cls == "torus_r34":
        return _torus(0.34, nu, nv, phase)
    g = GENUS[cls]
    V, F = genus_surface(g, res[g], seed=seed)
    if cls.endswith("stretched"):
        V = V * np.array([1.0, 1.15 if g == 1 else 1.1, 1.0])
    elif cls.endswith("thick"):
        c = (g - 1) * 0.9
        w = bump_weights(V, np.array([c + 1.0, 0.0, 0.0]), 0.8)
        V = V + 0.08 * w[:, None] * igl.per_vertex_normals(V, F)
    return V, F


def vary(base, kind: str, s: int):
    """A variant of kind ``kind`` (:data:`VARIANTS`) of a class's base shape, seeded by ``s``.

    ``base(seed)`` gives the class's shape: the common sample for ``None``, an independent
    one for a seed (``resample``). Every variant is then moved rigidly.

    Returns
    -------
    V, F : arrays
    """
    rng = np.random.default_rng(s)
    V, F = base(s if kind == "resample" else None)
    if kind == "bend":
        ext = np.ptp(V[:, 0])
        V = bend(V, rng.uniform(0.4, 0.8) / ext * np.pi / 2, axis=0, normal=2)
    elif kind == "noise":
        V = add_noise(V, F, NOISE, seed=s)
    elif kind == "remesh":
        V, F = remesh(V, F, seed=s)
    elif kind == "moved":
        V = scale(V, float(rng.uniform(0.7, 1.4)))
    return rigid_motion(V, seed=s + 7), F


def member_seed(seed: int, classes, cls: str, j: int) -> int:
    """The seed of member ``j`` of class ``cls`` among ``classes``."""
    return seed * 100_003 + sorted(classes).index(cls) * 1009 + j


def make_member(cls: str, j: int, quick: bool, seed: int):
    """Member ``j`` of class ``cls`` (see the module docstring), deterministic in ``seed``.

    Returns
    -------
    V, F : arrays
    kind : str
        The variant kind.
    """
    kind = VARIANTS[j % len(VARIANTS)]
    s = member_seed(seed, GENUS, cls, j)
    V, F = vary(lambda sd: base_shape(cls, quick, seed=sd), kind, s)
    return V, F, kind


def write_members(out: Path, classes, members: int, make, genus) -> Path:
    """Write ``members`` meshes of every class as ``out/<class>/<class>_<j>_<kind>.off`` and
    the manifest (``path,label,genus,variant,vertices``); ``make(cls, j)`` gives
    ``V, F, kind`` and ``genus(cls)`` the class's genus.
    """
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for cls in classes:
        (out / cls).mkdir(exist_ok=True)
        for j in range(members):
            V, F, kind = make(cls, j)
            rel = f"{cls}/{cls}_{j:02d}_{kind}.off"
            _write_off(out / rel, V, F)
            rows.append(
                {
                    "path": rel,
                    "label": cls,
                    "genus": genus(cls),
                    "variant": kind,
                    "vertices": len(V),
                }
            )
        print(f"dataset: class {cls} ({members} meshes)", file=sys.stderr, flush=True)
    return _write_manifest(out, rows)


def _write_off(path: Path, V: np.ndarray, F: np.ndarray) -> None:
    # libigl's ASCII OFF keeps every digit (its ASCII PLY would round to ~5e-6)
    igl.write_triangle_mesh(
        str(path),
        np.ascontiguousarray(V),
        np.ascontiguousarray(F, dtype=np.int64),
        igl.FileEncoding.Ascii,
    )


def _write_manifest(out: Path, rows: list[dict]) -> Path:
    """``out/manifest.csv`` of the dataset's ``rows`` (columns: the keys of the first row)."""
    manifest = out / "manifest.csv"
    with open(manifest, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return manifest


def write_dataset(
    out: str | os.PathLike,
    quick: bool = False,
    seed: int = 0,
    members: int | None = None,
    classes=None,
) -> Path:
    """Write a labelled dataset as OFF files in ``out/<class>/`` and ``out/manifest.csv``.

    Parameters
    ----------
    out : path-like
        Folder (created).
    quick : bool
        Genus 1 and 2 classes only, coarse meshes, 5 members per class.
    seed : int
        Seed of everything random.
    members : int, optional
        Members per class (default 5 quick, 8 full).
    classes : sequence of str, optional
        Class names (default: :data:`QUICK_CLASSES` or :data:`FULL_CLASSES`).

    Returns
    -------
    pathlib.Path
        The manifest (columns ``path,label,genus,variant``; paths relative to ``out``).
    """
    classes = tuple(classes or (QUICK_CLASSES if quick else FULL_CLASSES))
    for cls in classes:
        if cls not in GENUS:
            raise ValueError(f"unknown class {cls!r}; choose from {', '.join(sorted(GENUS))}")
    return write_members(
        Path(out),
        classes,
        members or (5 if quick else 8),
        lambda cls, j: make_member(cls, j, quick, seed),
        GENUS.get,
    )


SHARED_CHOICE = (
    "kitten.off",
    "torus.obj",
    "bob.obj",
    "rocker-arm2500.obj",
    "eight.off",
    "knot.obj",
    "spot.obj",
    "bunny.obj",
)


def write_shared_dataset(
    out: str | os.PathLike,
    members: int = 5,
    target_faces: int = 3000,
    seed: int = 0,
    meshes: Path = MESHES,
) -> Path | None:
    """Classes from the real meshes: each mesh (decimated to ``target_faces``) is a class.

    Members: the decimated mesh, remeshings, bends and noisy copies (kinds cycle as in
    :func:`write_dataset`). Returns the manifest, or None when the folder is absent.
    """
    if not meshes.is_dir():
        return None
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n, fname in enumerate(SHARED_CHOICE):
        path = meshes / fname
        if not path.is_file():
            continue
        try:
            V, F = read_mesh(path)
            V, F, _ = validate_mesh(V, F)
            if len(F) > target_faces:
                U, G, _, _ = igl.decimate(
                    np.asfortranarray(V), np.asfortranarray(F, dtype=np.int32), target_faces
                )
                V, F, _ = validate_mesh(np.asarray(U, float), np.asarray(G, np.int64))
        except ValueError as exc:
            log.warning("shared mesh %s skipped: %s", fname, exc)
            continue
        cls = Path(fname).stem
        (out / cls).mkdir(exist_ok=True)
        for j in range(members):
            kind = ("original", "remesh", "bend", "noise", "remesh")[j % 5]
            s = seed * 10007 + n * 101 + j
            if kind == "remesh":
                W, G = remesh(V, F, seed=s)
            elif kind == "bend":
                W, G = bend(V, 0.5 / np.ptp(V[:, 0]), axis=0, normal=2), F
            elif kind == "noise":
                W, G = add_noise(V, F, 0.1, seed=s), F
            else:
                W, G = V, F
            W = rigid_motion(W, seed=s)
            rel = f"{cls}/{cls}_{j:02d}_{kind}.off"
            _write_off(out / rel, W, G)
            rows.append({"path": rel, "label": cls, "variant": kind})
    if not rows:
        return None
    return _write_manifest(out, rows)
