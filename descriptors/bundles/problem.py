"""A prepared mesh: everything its bundles share, built once.

:func:`prepare` validates a mesh and builds its topology, generators, FE space with the trivial
matrices, and the boundary conditions; :func:`load_mesh` and :func:`read_problem` start from a
file. The bundles' spectra are computed on the result by :mod:`descriptors.bundles.solve`.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from descriptors.discretization.assembly import Discretization, discretize
from descriptors.mesh.readers import display_path, read_mesh
from descriptors.mesh.validate import MeshInfo, mesh_info, validate_and_measure, validate_mesh
from descriptors.mesh.weld import weld_tolerance, weld_vertices
from descriptors.topology.generators import GENERATOR_METHODS, Generators, tree_cotree

BOUNDARY_CONDITIONS = ("neumann", "dirichlet")


class DirichletNodes:
    """What a prepared problem (surface or solid) does with its boundary conditions.

    Needs ``discretization.n_dofs``, ``dirichlet_dofs`` and ``boundary_condition``.
    """

    def restrict(self, A: sp.spmatrix, B: sp.spmatrix):
        """``A``, ``B`` without the Dirichlet nodes, and the kept nodes (None: all kept)."""
        if not self.dirichlet_dofs.size:
            return A, B, None
        keep = np.setdiff1d(np.arange(self.discretization.n_dofs), self.dirichlet_dofs)
        return A[keep][:, keep], B[keep][:, keep], keep

    @property
    def boundary_condition_label(self) -> str:
        """``"neumann"``, ``"dirichlet"``, or the per-loop (per-component) list joined
        by commas."""
        bc = set(self.boundary_condition)
        if len(bc) <= 1:
            return next(iter(bc)) if bc else "neumann"
        return ",".join(self.boundary_condition)


@dataclass(frozen=True)
class BundleProblem(DirichletNodes):
    """A validated mesh with everything its bundles share.

    Attributes
    ----------
    V, F, L : arrays
        Validated vertices, faces and edge lengths.
    info : MeshInfo
    discretization : Discretization
    boundary_condition : tuple of str
        One of ``"neumann"``/``"dirichlet"`` per boundary loop (empty for a closed surface).
    dirichlet_dofs : (d,) int array
        Global nodes removed by Dirichlet conditions.
    generator_method : {"shortest", "bfs"}
        Tree–cotree variant of :attr:`generators`.
    generator_root : int or None
        Base vertex of the trees on a closed surface.
    """

    V: np.ndarray
    F: np.ndarray
    L: np.ndarray
    info: MeshInfo
    discretization: Discretization
    boundary_condition: tuple[str, ...]
    dirichlet_dofs: np.ndarray
    generator_method: str = "shortest"
    generator_root: int | None = None

    @functools.cached_property
    def generators(self) -> Generators:
        """The tree–cotree generators, built on first use and kept.

        A solve of the trivial bundle alone (classic Shape-DNA, ``index``'s default) never
        needs them; at 640k vertices they cost about as much as validating the mesh.
        """
        return tree_cotree(
            self.F,
            self.L,
            self.discretization.topo,
            method=self.generator_method,
            root=self.generator_root,
            connected_beta=self.info.beta,
        )

    @property
    def order(self) -> int:
        return self.discretization.order

    @property
    def beta(self) -> int:
        return self.info.beta


def parse_boundary_condition(bc: str | Sequence[str], n_loops: int) -> tuple[str, ...]:
    """One condition per boundary loop from ``"neumann"``, ``"dirichlet"`` or a per-loop list.

    A per-loop list is a sequence or a comma-separated string in loop order (loops are
    numbered by their smallest vertex index).
    """
    items = bc.split(",") if isinstance(bc, str) else list(bc)
    items = [s.strip().lower() for s in items]
    bad = [s for s in items if s not in BOUNDARY_CONDITIONS]
    if bad:
        raise ValueError(
            f"unknown boundary condition {bad[0]!r}; choose from {', '.join(BOUNDARY_CONDITIONS)}"
        )
    if len(items) == 1:
        return tuple(items * n_loops)
    if len(items) != n_loops:
        raise ValueError(
            f"{len(items)} boundary conditions given for a mesh with {n_loops} boundary loops"
        )
    return tuple(items)


def load_mesh(
    path: str | os.PathLike, largest_component: bool = False, weld: float | bool | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Read, optionally weld, and validate a mesh file.

    See :func:`descriptors.mesh.validate.validate_mesh`; ``weld`` (``True`` for the default
    tolerance,
    or a fraction of the bounding-box diagonal) merges coincident vertices first, see
    :func:`descriptors.mesh.weld.weld_vertices`.
    """
    V, F = _read_welded(path, weld)
    V, F, _ = validate_mesh(V, F, largest_component=largest_component)
    return V, F


def _read_welded(path: str | os.PathLike, weld: float | bool | None):
    V, F = read_mesh(path)
    if weld_tolerance(weld) is not None:
        w = weld_vertices(V, F, weld_tolerance(weld), name=display_path(path))
        V, F = w.V, w.F
    return V, F


def read_problem(
    path: str | os.PathLike,
    order: int = 1,
    generators: str = "shortest",
    bc: str | Sequence[str] = "neumann",
    largest_component: bool = False,
    weld: float | bool | None = None,
) -> BundleProblem:
    """Read a mesh file and :func:`prepare` it: ``load_mesh`` then ``prepare``, validating once.

    Validation at 100k vertices costs about 0.1 s; ``load_mesh`` followed by ``prepare``
    pays it twice.
    """
    V, F = _read_welded(path, weld)
    return prepare(V, F, order, generators=generators, bc=bc, largest_component=largest_component)


def prepare(
    V: np.ndarray,
    F: np.ndarray,
    order: int = 1,
    lengths: np.ndarray | None = None,
    generators: str = "shortest",
    root: int | None = None,
    bc: str | Sequence[str] = "neumann",
    largest_component: bool = False,
    weld: float | bool | None = None,
) -> BundleProblem:
    """Validate a mesh and build what all its bundles share.

    Parameters
    ----------
    V : (n, 3) array
    F : (m, 3) int array
    order : {1, 2, 3}
        Lagrange element order.
    lengths : (m, 3) array, optional
        Intrinsic edge lengths (``lengths[f, i]`` opposite corner ``i``), for abstract
        triangulations such as flat tori; default: from ``V``.
    generators : {"shortest", "bfs"}
        Tree–cotree variant.
    root : int, optional
        Base vertex of the trees on a closed surface.
    bc : str or sequence of str
        ``"neumann"``, ``"dirichlet"``, or one per boundary loop.
    largest_component : bool
        Keep the largest component instead of refusing several.
    weld : bool or float, optional
        Merge vertices closer than this fraction of the bounding-box diagonal first (``True``:
        :data:`descriptors.mesh.weld.DEFAULT_WELD_TOLERANCE`); not with ``lengths``.

    Returns
    -------
    BundleProblem
    """
    if weld_tolerance(weld) is not None:
        if lengths is not None:
            raise ValueError("weld cannot be combined with intrinsic edge lengths")
        w = weld_vertices(V, F, weld_tolerance(weld))
        V, F = w.V, w.F
    if generators not in GENERATOR_METHODS:
        # tree_cotree's own message: the trees are built later, on first use
        raise ValueError(
            f"unknown generator method {generators!r}; choose from {GENERATOR_METHODS}"
        )
    V, F, L, topo, area = validate_and_measure(V, F, lengths, largest_component)
    # validation refuses or drops all but one component
    info = mesh_info(F, L, topo, components=1, area=area)
    disc = discretize(F, L, order, topo, area=area)
    bcs = parse_boundary_condition(bc, info.boundary_loops)
    dirichlet_loops = [i for i, c in enumerate(bcs) if c == "dirichlet"]
    ddofs = disc.boundary_dofs(dirichlet_loops) if dirichlet_loops else np.zeros(0, np.int64)
    return BundleProblem(V, F, L, info, disc, bcs, ddofs, generators, root)
