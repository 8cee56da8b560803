"""A prepared solid: everything the bundles of a tetrahedral mesh share, built once.

The counterpart of :mod:`descriptors.bundles.problem` for tetrahedral meshes: :func:`prepare_solid`
validates a solid and builds its topology, generators, FE space with the trivial matrices, and
the boundary conditions (one per boundary component); :func:`read_solid_problem` starts from a
file. The bundles' spectra are computed on the result by :mod:`descriptors.bundles.solid_solve`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from descriptors.bundles.problem import DirichletNodes, parse_boundary_condition
from descriptors.discretization.solid_assembly import SolidDiscretization, discretize_solid
from descriptors.mesh.solid_readers import read_solid
from descriptors.mesh.solid_validate import SolidInfo, solid_info, validate_solid
from descriptors.topology.solid_generators import (
    SolidGenerators,
    solid_transition_set,
    solid_tree_cotree,
)


@dataclass(frozen=True)
class SolidProblem(DirichletNodes):
    """A validated tetrahedral mesh with everything its bundles share.

    Attributes
    ----------
    V, T, L : arrays
        Validated vertices, cells and edge lengths.
    info : SolidInfo
    generators : SolidGenerators
    discretization : SolidDiscretization
    boundary_condition : tuple of str
        One of ``"neumann"``/``"dirichlet"`` per boundary component (empty when closed).
    dirichlet_dofs : (d,) int array
        Global nodes removed by Dirichlet conditions.
    """

    V: np.ndarray
    T: np.ndarray
    L: np.ndarray
    info: SolidInfo
    generators: SolidGenerators
    discretization: SolidDiscretization
    boundary_condition: tuple[str, ...]
    dirichlet_dofs: np.ndarray

    @property
    def order(self) -> int:
        return self.discretization.order

    @property
    def beta(self) -> int:
        return self.generators.beta

    def transition_set(self, chi: str) -> np.ndarray:
        """Triangles where a section of bundle χ changes sign.

        See :func:`descriptors.topology.solid_generators.solid_transition_set`.
        """
        return solid_transition_set(self.generators, chi)


def prepare_solid(
    V: np.ndarray,
    T: np.ndarray,
    order: int = 1,
    lengths: np.ndarray | None = None,
    generators: str = "shortest",
    root: int | None = None,
    bc: str | Sequence[str] = "neumann",
    largest_component: bool = False,
) -> SolidProblem:
    """Validate a tetrahedral mesh and build what all its bundles share.

    Parameters
    ----------
    V : (n, 3) array
    T : (m, 4) int array
    order : {1, 2}
        Lagrange element order.
    lengths : (m, 6) array, optional
        Intrinsic edge lengths (``lengths[c, k]`` of the edge joining corners
        ``LOCAL_EDGES[k]`` of :mod:`descriptors.topology.tetrahedra`), for abstract
        triangulations such as a periodic cube; default: from ``V``.
    generators : {"shortest", "bfs"}
        Spanning tree of the generators.
    root : int, optional
        Root vertex of the tree.
    bc : str or sequence of str
        ``"neumann"``, ``"dirichlet"``, or one per boundary component (numbered by smallest
        vertex index).
    largest_component : bool
        Keep the largest component instead of refusing several.

    Returns
    -------
    SolidProblem
    """
    V, T, L, topo, volume = validate_solid(V, T, lengths, largest_component)
    gens = solid_tree_cotree(T, L, topo, method=generators, root=root)
    info = solid_info(T, L, topo, volume, gens.beta)
    disc = discretize_solid(T, L, order, topo, volume=volume)
    bcs = parse_boundary_condition(bc, info.boundary_components)
    dirichlet = [i for i, c in enumerate(bcs) if c == "dirichlet"]
    ddofs = disc.boundary_dofs(dirichlet) if dirichlet else np.zeros(0, np.int64)
    return SolidProblem(V, T, L, info, gens, disc, bcs, ddofs)


def read_solid_problem(
    path: str | os.PathLike,
    order: int = 1,
    generators: str = "shortest",
    bc: str | Sequence[str] = "neumann",
    largest_component: bool = False,
) -> SolidProblem:
    """Read a tetrahedral mesh file (:func:`descriptors.mesh.solid_readers.read_solid`) and
    :func:`prepare_solid` it."""
    V, T = read_solid(path)
    return prepare_solid(V, T, order, generators=generators, bc=bc,
                         largest_component=largest_component)  # fmt: skip
