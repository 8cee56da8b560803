"""Triangulated rectangle grids whose sides are identified.

The flat shapes (torus, cylinder, Klein bottle, Möbius strip) and the torus of revolution are
all an ``nx × ny`` grid of a rectangle with sides glued. Every grid cell
``(i, j), (i+1, j), (i+1, j+1), (i, j+1)`` (taken in the rectangle, before gluing) is split along
the diagonal ``(i, j)–(i+1, j+1)`` into the faces ``[00, 10, 11]`` and ``[00, 11, 01]``; each
shape then maps the unwrapped grid nodes to its vertices by its own gluing.

``L[f, i]`` is the length of the edge opposite corner ``i`` of face ``f`` (between
``F[f, (i+1) % 3]`` and ``F[f, (i+2) % 3]``, the ``igl.edge_lengths`` convention) measured in
the rectangle.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["grid_cells", "rectangle_lengths", "display_vertices", "check_grid", "glued_grid"]


def grid_cells(ncx: int, ncy: int) -> tuple[np.ndarray, np.ndarray]:
    """Unwrapped grid-node indices (I, J), each (2·ncx·ncy, 3), of the two triangles per cell."""
    i, j = np.meshgrid(np.arange(ncx), np.arange(ncy), indexing="ij")
    i = i.ravel()
    j = j.ravel()
    # Corner patterns of the faces [00, 10, 11] and [00, 11, 01].
    di = np.array([[0, 1, 1], [0, 1, 0]])
    dj = np.array([[0, 0, 1], [0, 1, 1]])
    I = (i[:, None, None] + di[None]).reshape(-1, 3)
    J = (j[:, None, None] + dj[None]).reshape(-1, 3)
    return I, J


def rectangle_lengths(I: np.ndarray, J: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """Edge lengths opposite each corner, measured in the unwrapped rectangle."""
    P = np.stack([I * dx, J * dy], axis=-1).astype(float)
    return np.linalg.norm(np.roll(P, -1, axis=1) - np.roll(P, -2, axis=1), axis=-1)


def display_vertices(nx: int, nrow: int, dx: float, dy: float) -> np.ndarray:
    """(nx·nrow, 3) rectangle coordinates ``(i dx, j dy, 0)`` of vertex ``i*nrow + j``."""
    i, j = np.meshgrid(np.arange(nx), np.arange(nrow), indexing="ij")
    return np.column_stack([i.ravel() * dx, j.ravel() * dy, np.zeros(i.size)])


def check_grid(nx: int, ny: int, even_ny: bool = False) -> None:
    """Raise ``ValueError`` unless the grid gives a valid triangulation (``ny`` even if asked)."""
    if nx < 3 or ny < 3:
        raise ValueError(f"need nx, ny >= 3 for a valid triangulation, got {nx}, {ny}")
    if even_ny and ny % 2:
        raise ValueError(f"ny must be even (the flip y -> h - y needs a middle row), got {ny}")


def glued_grid(
    width: float,
    height: float,
    nx: int,
    ny: int,
    nrow: int,
    vertex: Callable[[np.ndarray, np.ndarray], np.ndarray],
    even_ny: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(V, F, L)`` of the ``nx × ny`` grid of ``[0, width] × [0, height]`` glued by ``vertex``.

    Parameters
    ----------
    width, height : float
        Side lengths of the rectangle.
    nx, ny : int
        Cells along x and y (checked by :func:`check_grid`).
    nrow : int
        Vertices per column (``ny``, or ``ny + 1`` where the y sides are not glued).
    vertex : callable
        The gluing: maps the unwrapped grid-node indices ``(I, J)`` of :func:`grid_cells` to
        the vertex indices ``i*nrow + j``.
    even_ny : bool, optional
        Require an even ``ny``.

    Returns
    -------
    V, F, L : numpy.ndarray
        Display coordinates (:func:`display_vertices`), int64 faces and intrinsic lengths.
    """
    check_grid(nx, ny, even_ny=even_ny)
    I, J = grid_cells(nx, ny)
    dx, dy = width / nx, height / ny
    F = vertex(I, J).astype(np.int64)
    return display_vertices(nx, nrow, dx, dy), F, rectangle_lengths(I, J, dx, dy)
