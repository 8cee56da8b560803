"""The descriptors the connection descriptor study compares, from mesh files.

Every shape is solved once (:func:`shape_spectra`): the trivial bundle and the connection
blocks ``T1`` (the tangent bundle) and ``L1``, ``L2`` (degrees 1 and 2) of
:mod:`descriptors.signatures.connection_dna`, with the solver's flat-part convention so that
both the canonical and the convention variants can be cut from the same solves. The variants
(:data:`BLOCKS`; values area-normalized, ``k`` per block):

``trivial``                classic Shape-DNA, λ_1..λ_k
``tangent``                the TM block alone
``trivial+tangent``        both
``trivial+magnetic``       trivial, L_1, L_2 (the L blocks where β = 0 only)
``connection-only``        TM, L_1, L_2 (the L blocks where β = 0 only)
``connection``             trivial, TM, L_1, L_2 (the L blocks where β = 0 only): the descriptor
                           of :func:`~descriptors.signatures.connection_dna.connection_descriptor`
``connection-convention``  trivial, TM, L_1, L_2 on every shape, the L blocks of β ≥ 1 with the
                           solver's mesh-dependent flat part

Every variant starts with a block that all shapes have, the common prefix with which the
studies' ranking rules compare shapes of different β.
"""

from __future__ import annotations

import logging

import numpy as np

from descriptors.bundles.problem import prepare
from descriptors.mesh.readers import read_mesh
from descriptors.signatures.connection_dna import (
    DEGREES,
    TANGENT,
    ConnectionSpectra,
    block_values,
    connection_spectra,
)
from retrieval.parallel import process_map

BLOCKS = {
    "trivial": ("trivial",),
    "tangent": ("T1",),
    "trivial+tangent": ("trivial", "T1"),
    "trivial+magnetic": ("trivial", "L1", "L2"),
    "connection-only": ("T1", "L1", "L2"),
    "connection": ("trivial", "T1", "L1", "L2"),
    "connection-convention": ("trivial", "T1", "L1", "L2"),
}
VARIANTS = tuple(BLOCKS)
CANONICAL = ("trivial+magnetic", "connection-only", "connection")
BLOCK_LABELS = ("trivial", "T1", "L1", "L2")


def shape_spectra(path: str, k: int) -> ConnectionSpectra | str:
    """The study's spectra of one mesh file, or the one-line error that stopped them."""
    from threadpoolctl import threadpool_limits

    # the datasets' writers already reported each mesh's validation warnings
    mesh_log = logging.getLogger("descriptors.mesh.validate")
    level = mesh_log.level
    mesh_log.setLevel(logging.ERROR)
    try:
        with threadpool_limits(1):
            problem = prepare(*read_mesh(path))
            return connection_spectra(problem, k, TANGENT, DEGREES, flat="convention")
    except Exception as exc:  # one bad shape is recorded and left out, not fatal
        return f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    finally:
        mesh_log.setLevel(level)


def spectra_of_files(paths: list[str], k: int, jobs: int = 1) -> list[ConnectionSpectra | str]:
    """:func:`shape_spectra` of every file, in the order of ``paths``, in ``jobs`` processes."""
    tasks = [(str(i), (str(p), k)) for i, p in enumerate(paths)]
    done = dict(process_map(shape_spectra, tasks, jobs))
    return [done[key] for key, _ in tasks]


def variant(spectra: ConnectionSpectra, name: str, k: int) -> np.ndarray:
    """The values of variant ``name`` (:data:`BLOCKS`) of one shape, ``k`` per block."""
    labels = BLOCKS[name]
    if name in CANONICAL and spectra.beta > 0:
        labels = tuple(lab for lab in labels if not lab.startswith("L"))
    return np.concatenate([block_values(spectra, lab, k) for lab in labels])


def candidates(spectra: list[ConnectionSpectra], kgrid: list[int], metrics) -> dict:
    """``variant -> {(k, metric): list of arrays}`` for every shape (the studies' grid)."""
    out = {}
    for name in VARIANTS:
        out[name] = {}
        for k in kgrid:
            X = [variant(s, name, k) for s in spectra]
            for m in metrics:
                out[name][(k, m)] = X
    return out
