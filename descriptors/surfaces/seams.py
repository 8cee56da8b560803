"""Bundle labels of the flat shapes: reference loops and transition sets.

The label χ of a bundle on a flat shape (:mod:`descriptors.surfaces.flat_orientable`,
:mod:`descriptors.surfaces.flat_nonorientable`) is its holonomy along the loops of
:func:`seam_loops`; :func:`seam_edges` gives, for each label bit, a transition set: a set of
primal edges across which a section changes sign.
"""

from __future__ import annotations

import numpy as np

from descriptors.surfaces.grid import check_grid

__all__ = ["FLAT_KINDS", "seam_loops", "seam_edges"]

FLAT_KINDS = ("torus", "cylinder", "klein", "moebius")


def seam_loops(kind: str, nx: int, ny: int) -> list[np.ndarray]:
    """Reference loops that define the bundle labels χ of a flat shape.

    Each loop is a closed vertex sequence (the last vertex is adjacent to the first, which is
    not repeated). χ[i] is the holonomy bit of the bundle along loop i.

    Parameters
    ----------
    kind : {"torus", "cylinder", "klein", "moebius"}
        Which flat shape (same ``nx``, ``ny`` as used to build it).
    nx, ny : int
        Grid size.

    Returns
    -------
    list of numpy.ndarray
        torus: [row j = ny//2 (x loop), column i = nx//2 (y loop)];
        cylinder: [row j = ny//2 (around)];
        klein: [core row j = ny/2 (x: 0 → a), column i = nx//2 (y: 0 → b)];
        moebius: [core row j = ny/2].
    """
    i = np.arange(nx)
    if kind == "torus":
        return [i * ny + ny // 2, (nx // 2) * ny + np.arange(ny)]
    if kind == "cylinder":
        return [i * (ny + 1) + ny // 2]
    if kind == "klein":
        check_grid(nx, ny, even_ny=True)
        return [i * ny + ny // 2, (nx // 2) * ny + np.arange(ny)]
    if kind == "moebius":
        check_grid(nx, ny, even_ny=True)
        return [i * (ny + 1) + ny // 2]
    raise ValueError(f"unknown flat shape {kind!r}; expected one of {FLAT_KINDS}")


def seam_edges(kind: str, nx: int, ny: int) -> list[np.ndarray]:
    """Transition sets, one per bundle label of a flat shape.

    A transition set is a set of primal edges across which a section changes sign.

    Edge set ``i`` crosses reference loop ``i`` of :func:`seam_loops` once and the other
    loops not at all, so the transition set of the bundle χ is the XOR of the sets with
    χ[i] = 1.

    Parameters
    ----------
    kind : {"torus", "cylinder", "klein", "moebius"}
        Which flat shape.
    nx, ny : int
        Grid size.

    Returns
    -------
    list of numpy.ndarray
        (k, 2) int64 vertex pairs: the glued side x = 0 (all kinds; a closed loop on the
        torus and Klein bottle, a boundary-to-boundary path on the cylinder and Möbius strip)
        and, for the torus and Klein bottle, the glued side y = 0 as well.
    """
    if kind in ("torus", "klein"):
        j = np.arange(ny)
        col = np.column_stack([j, (j + 1) % ny])
        i = np.arange(nx)
        # On the Klein bottle the node (nx, 0) is (0, ny) ~ (0, 0), so the row closes as well.
        row = np.column_stack([i * ny, ((i + 1) % nx) * ny])
        if kind == "klein":
            check_grid(nx, ny, even_ny=True)
        return [col.astype(np.int64), row.astype(np.int64)]
    if kind in ("cylinder", "moebius"):
        if kind == "moebius":
            check_grid(nx, ny, even_ny=True)
        j = np.arange(ny)
        return [np.column_stack([j, j + 1]).astype(np.int64)]
    raise ValueError(f"unknown flat shape {kind!r}; expected one of {FLAT_KINDS}")
