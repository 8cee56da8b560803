"""The robustness benchmark's dataset: real base meshes and their transformed versions.

Each base shape is one of the real meshes of ``data/meshes`` (:data:`FULL`: every mesh with
β ≥ 1 that is affordable, and genus-0 distractors), oriented consistently and decimated to about
``target_vertices`` vertices when larger. Every transformation of :mod:`experiments.transforms`
is applied to it at every strength, with a generator seeded by ``(seed, base, transformation,
strength)``. A transformation that fails is recorded and skipped.
"""

from __future__ import annotations

import csv
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import igl
import numpy as np
import pandas as pd

from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import validate_mesh
from experiments.data import MESHES
from experiments.mesh_edits import STRENGTHS, oriented
from experiments.transforms import TRANSFORMS, apply

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Config:
    """What one run of the benchmark covers."""

    bases: tuple[str, ...]
    strengths: tuple[int, ...] = STRENGTHS
    transforms: tuple[str, ...] = TRANSFORMS
    target_vertices: int = 2500
    k_max: int = 30
    max_beta: int = 6
    lowest: int = 8
    notes: dict = field(default_factory=dict)


FULL = Config(
    bases=(
        "torus.obj",
        "knot.obj",
        "rocker-arm2500.obj",
        "kitten.off",
        "bob.obj",
        "chipped-torus.obj",
        "train-station.off",
        "eight.off",
        "eight-hole.off",
        "cup.off",
        "genus3.off",
        "lionstatue.obj",
        "fertility.obj",
        "casting.off",
        "bunny.obj",
        "spot.obj",
    ),
    notes={
        "wallplate.obj": "left out: beta 48; its base takes 49 s to index at 2454 vertices "
        "(lowest-8 search and solves, one core), 41 shapes would about triple the run",
    },
)
QUICK = Config(
    bases=("torus.obj", "knot.obj", "eight-hole.off", "spot.obj"),
    strengths=(1, 3, 5),
    target_vertices=800,
    k_max=10,
)


def base_mesh(path: str | os.PathLike, target_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """Read, validate, orient and (when larger) decimate a base mesh to ~``target_vertices``."""
    V, F = read_mesh(path)
    V, F, _ = validate_mesh(V, F)
    F = oriented(F)
    if len(V) > target_vertices:
        # decimation keeps the Euler characteristic; faces ≈ 2 × vertices
        faces = 2 * target_vertices
        U, G, _, _ = igl.decimate(np.asfortranarray(V), np.asfortranarray(F, dtype=np.int32), faces)
        V, F, _ = validate_mesh(np.asarray(U, dtype=float), np.asarray(G, dtype=np.int64))
        F = oriented(F)
    return np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int64)


def _write(path: Path, V: np.ndarray, F: np.ndarray) -> None:
    igl.write_triangle_mesh(
        str(path),
        np.ascontiguousarray(V, dtype=np.float64),
        np.ascontiguousarray(F, dtype=np.int64),
        igl.FileEncoding.Binary if path.suffix == ".ply" else igl.FileEncoding.Ascii,
    )


def write_dataset(
    out: str | os.PathLike,
    config: Config,
    seed: int = 0,
    meshes: Path = MESHES,
    progress=None,
) -> tuple[Path, pd.DataFrame, list[dict]]:
    """Write the bases and their transformed versions, and a manifest.

    Returns
    -------
    manifest : Path
    records : pandas.DataFrame
        One row per written shape: ``id, label, transformation, strength`` (``base`` and 0 for
        a base), ``vertices, faces``.
    failures : list of dict
        Transformations that raised: ``base, transformation, strength, error``.
    """
    say = progress or (lambda msg: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, failures = [], []
    for b, fname in enumerate(config.bases):
        path = meshes / fname
        label = Path(fname).stem
        try:
            V, F = base_mesh(path, config.target_vertices)
        except (OSError, ValueError) as exc:
            failures.append(
                {"base": label, "transformation": "base", "strength": 0, "error": str(exc)}
            )
            log.warning("base %s skipped: %s", fname, exc)
            continue
        (out / label).mkdir(exist_ok=True)
        rel = f"{label}/{label}_base.off"
        _write(out / rel, V, F)
        rows.append(_record(rel, label, "base", 0, V, F))
        for name in config.transforms:
            for s in config.strengths:
                rng = np.random.default_rng([seed, b, TRANSFORMS.index(name), s])
                try:
                    W, G = apply(name, V, F, s, rng)
                except Exception as exc:  # a failed transformation is recorded, not fatal
                    failures.append(
                        {
                            "base": label,
                            "transformation": name,
                            "strength": int(s),
                            "error": f"{type(exc).__name__}: {exc}",
                        }
                    )
                    continue
                rel = f"{label}/{label}_{name}_{s}.off"
                _write(out / rel, W, G)
                rec = _record(rel, label, name, s, W, G)
                if name == "isometry":  # how isometric the bending is: edge lengths kept
                    rec["edge_stretch"] = edge_stretch(V, F, W)
                rows.append(rec)
        say(f"robustness: dataset {label} written ({len(V)} vertices)")
    records = pd.DataFrame(rows)
    manifest = out / "manifest.csv"
    with open(manifest, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=["path", "label", "transformation", "strength"])
        w.writeheader()
        for r in rows:
            w.writerow(
                {
                    "path": r["id"],
                    "label": r["label"],
                    "transformation": r["transformation"],
                    "strength": r["strength"],
                }
            )
    return manifest, records, failures


def edge_stretch(V: np.ndarray, F: np.ndarray, W: np.ndarray) -> float:
    """Median relative change of the edge lengths when the positions ``V`` become ``W``."""
    L0 = igl.edge_lengths(V, F)
    return float(np.median(np.abs(igl.edge_lengths(W, F) / L0 - 1)))


def _record(rel, label, name, s, V, F) -> dict:
    return {
        "id": rel,
        "label": label,
        "transformation": name,
        "strength": int(s),
        "vertices": int(len(V)),
        "faces": int(len(F)),
    }
