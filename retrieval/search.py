"""Nearest-neighbour search over Shape-DNA descriptors (scikit-learn style).

How shapes of different β are compared (the β rule)
-----------------------------------------------------
Multi-bundle descriptors of shapes with different first Betti number β have different lengths
(k·2^β values) and are not comparable: a distance between them would be made up. So, with
``group_by_beta=True`` (the default for multi-bundle descriptors):

1. the index keeps one :class:`sklearn.neighbors.NearestNeighbors` per β group, fitted on the
   full descriptors of that group;
2. a query is answered from its own β group first, by the distance between full descriptors;
3. shapes of any other β rank **after all** same-β shapes, ordered by the distance between the
   common prefix of the descriptors — the trivial block (the first ``k`` values, with which
   every form starts, see :mod:`descriptors.signatures.shape_dna`), i.e. classic Shape-DNA.

Each result says whether it is a same-β match (``same_beta``), and its ``distance`` is the one
that ranked it (full descriptor or trivial block). With ``group_by_beta=False`` (the default for
the trivial descriptor, whose length does not depend on β) there is a single group: classic
Shape-DNA compares shapes of every topology, and the ``beta`` column shows what was mixed.

The connection descriptor (:mod:`descriptors.signatures.connection_dna`) is grouped by β too:
its degree blocks exist on β = 0 only, and across β groups the common prefix is the trivial
block followed by the tangent block, which every orientable surface has.

Surfaces and solids
-------------------
A solid's eigenvalues are those of a three-dimensional Laplacian, normalized by its volume: no
distance between them and a surface's means anything, whatever the descriptor. An index may
hold both kinds (``kind`` column), but a query is ranked against the shapes of its own kind
only: the others never appear in its results, the β rule applies within the kind, and the
query document says how many shapes of the other kind were left out. A query of a kind the
index does not hold is a :class:`QueryError`.

Distance
--------
Stored descriptors are searched with :data:`DEFAULT_METRIC` (``"log"``: Euclidean distance of
the logarithms) unless told otherwise: the retrieval study's cross-validation selects it for
every descriptor (numbers in ``docs/retrieval.md``). Eigenvalues grow like k, so on the values
themselves the last few dominate the Euclidean distance; their logarithms weigh every band
alike. The bare constructor keeps ``"euclidean"``: it takes any vectors, and logarithms need
positive ones.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from sklearn.neighbors import NearestNeighbors

from descriptors.mesh.solid_readers import is_solid_path
from descriptors.mesh.weld import weld_tolerance
from descriptors.signatures.connection_dna import TANGENT
from descriptors.signatures.shape_dna import METRICS, transform

from .shape_compute import compute_shape
from .store import IndexParams, IndexStore, IndexStoreError

log = logging.getLogger(__name__)

DEFAULT_METRIC = "log"

# column of the shapes table for each descriptor choice
DESCRIPTOR_COLUMNS = {
    "trivial": "descriptor_trivial",
    "multi": "descriptor",
    "pooled": "descriptor",
    "ranked": "descriptor_ranked",
    "connection": "descriptor",
}
# the index descriptor each searchable descriptor needs (trivial: any index holds it)
NEEDS_INDEX = {"multi": "multi", "pooled": "multi", "ranked": "multi", "connection": "connection"}


class QueryError(ValueError):
    """A query that cannot be answered (empty index, failed descriptor, bad option)."""


# what a shape is when the shapes table does not say (indexes written before solids)
DEFAULT_KIND = "surface"


@dataclass(frozen=True)
class QueryShape:
    """The descriptor of a query mesh, with what decides which shapes it is compared with."""

    values: np.ndarray
    beta: int
    kind: str


@dataclass(frozen=True)
class Neighbors:
    """Ranked neighbours of one query: positions in the fitted data, distances, β rule flag."""

    indices: np.ndarray
    distances: np.ndarray
    same_beta: np.ndarray


class ShapeIndex:
    """Nearest-neighbour index of shape descriptors with the β rule (module docstring).

    Parameters
    ----------
    metric : {"euclidean", "log"}
        Euclidean distance of the values or of their logarithms.
    group_by_beta : bool
        Apply the β rule. Required (and forced) when descriptors have different lengths.
    common_length : int, optional
        Length of the common prefix used across β groups (default: the shortest descriptor).
    algorithm : str
        Passed to :class:`~sklearn.neighbors.NearestNeighbors`.

    Attributes (after :meth:`fit` / :meth:`load`)
    ----------
    n_samples_ : int
    beta_ : (n,) int array
    kind_ : (n,) str array
        ``"surface"`` or ``"solid"``: a query is ranked against its own kind only.
    shapes_ : pandas.DataFrame or None
        ``id, path, label, beta, kind`` per fitted row when loaded from an index folder.
    params_ : IndexParams or None
    descriptor_ : str or None
    """

    def __init__(
        self,
        metric: str = "euclidean",
        group_by_beta: bool = True,
        common_length: int | None = None,
        algorithm: str = "brute",
    ):
        if metric not in METRICS:
            raise ValueError(f"unknown metric {metric!r}; choose from {', '.join(METRICS)}")
        self.metric = metric
        self.group_by_beta = group_by_beta
        self.common_length = common_length
        self.algorithm = algorithm
        self.shapes_ = None
        self.params_ = None
        self.descriptor_ = None

    # -- fitting ----------------------------------------------------------------------------
    def fit(
        self,
        X: Sequence[np.ndarray] | np.ndarray,
        beta: Sequence[int] | None = None,
        kind: Sequence[str] | None = None,
    ):
        """Fit on descriptors.

        Parameters
        ----------
        X : (n, d) array or sequence of n 1-D arrays (lengths may differ between β groups)
        beta : (n,) ints, optional
            β of each shape (default: all 0).
        kind : (n,) strs, optional
            ``"surface"`` or ``"solid"`` per shape (default: all surfaces); shapes of one kind
            are never ranked for a query of the other.

        Returns
        -------
        self
        """
        rows = [np.asarray(x, dtype=np.float64).ravel() for x in X]
        if not rows:
            raise QueryError("cannot fit an index on zero descriptors")
        n = len(rows)
        beta = np.zeros(n, np.int64) if beta is None else np.asarray(beta, dtype=np.int64)
        if beta.shape != (n,):
            raise ValueError(f"beta has shape {beta.shape}, expected ({n},)")
        kind = np.full(n, DEFAULT_KIND, object) if kind is None else np.asarray(kind, object)
        if kind.shape != (n,):
            raise ValueError(f"kind has shape {kind.shape}, expected ({n},)")
        lengths = np.array([len(r) for r in rows])
        grouped = self.group_by_beta
        if not grouped and any(len(set(lengths[kind == k])) > 1 for k in np.unique(kind)):
            log.info("descriptors of different lengths: grouping by beta")
            grouped = True
        keys = beta if grouped else np.zeros(n, np.int64)
        self.groups_ = {}
        for k, b in sorted({(str(k), int(b)) for k, b in zip(kind, keys, strict=True)}):
            members = np.flatnonzero((kind == k) & (keys == b))
            if len(set(lengths[members])) > 1:
                raise ValueError(f"descriptors of the {k}s of beta {b} have different lengths")
            data = transform(np.vstack([rows[i] for i in members]), self.metric)
            nn = NearestNeighbors(algorithm=self.algorithm).fit(data)
            self.groups_[(k, b)] = (members, nn)
        self.grouped_ = grouped
        self.common_length_ = int(self.common_length or lengths.min())
        # the tail of every β rule ranking: other-β shapes of the kind by the trivial block
        self.common_ = {}
        for k in np.unique(kind) if grouped else ():
            members = np.flatnonzero(kind == k)
            common = np.vstack([rows[i][: self.common_length_] for i in members])
            nn = NearestNeighbors(algorithm=self.algorithm).fit(transform(common, self.metric))
            self.common_[str(k)] = (members, nn)
        self.beta_ = beta
        self.kind_ = kind
        kinds, counts = np.unique(kind, return_counts=True)
        self.kind_counts_ = {str(k): int(c) for k, c in zip(kinds, counts, strict=True)}
        self.descriptor_values_ = rows
        self.n_samples_ = n
        return self

    def kind_counts(self) -> dict[str, int]:
        """Fitted shapes of each kind."""
        return dict(self.kind_counts_)

    # -- queries ----------------------------------------------------------------------------
    def rank(
        self,
        x: np.ndarray,
        beta: int = 0,
        n_neighbors: int | None = None,
        exclude: int | None = None,
        kind: str = DEFAULT_KIND,
    ) -> Neighbors:
        """Ranked neighbours of one descriptor under the β rule, among the shapes of its kind.

        Parameters
        ----------
        x : (d,) array
        beta : int
        n_neighbors : int, optional
            Default: every fitted shape of the kind.
        exclude : int, optional
            Fitted position to leave out (leave-one-out evaluation).
        kind : {"surface", "solid"}
            The query's kind; shapes of the other kind are not ranked.
        """
        x = np.asarray(x, dtype=np.float64).ravel()
        counts = self.kind_counts_
        if kind not in counts:
            held = ", ".join(f"{c} {k}s" for k, c in counts.items())
            raise QueryError(
                f"the index holds no {kind}s ({held}): a {kind} is compared with {kind}s only"
            )
        n_avail = counts[kind] - (exclude is not None and self.kind_[exclude] == kind)
        n = n_avail if n_neighbors is None else min(int(n_neighbors), n_avail)
        if n < 1:
            raise QueryError(f"the index has no {kind}s to rank")
        key = (kind, int(beta) if self.grouped_ else 0)
        idx, dist = [], []
        members = np.zeros(0, np.int64)
        if key in self.groups_:
            members, nn = self.groups_[key]
            q = transform(x, self.metric)[None]
            if q.shape[1] != nn.n_features_in_:
                raise QueryError(
                    f"query descriptor has {q.shape[1]} values, the beta {beta} {kind}s of the "
                    f"index have {nn.n_features_in_}"
                )
            m = min(n + (exclude is not None), len(members))
            d, i = nn.kneighbors(q, m)
            pos = members[i[0]]
            keep = pos != exclude
            idx.append(pos[keep][:n])
            dist.append(d[0][keep][:n])
        n_same = sum(len(i) for i in idx)
        need = n - n_same
        if need > 0 and kind in self.common_:
            pool, nn = self.common_[kind]
            q = transform(x[: self.common_length_], self.metric)[None]
            m = min(need + len(members) + 1, len(pool))
            d, i = nn.kneighbors(q, m)
            pos = pool[i[0]]
            out = ~np.isin(pos, members) & (pos != exclude)
            idx.append(pos[out][:need])
            dist.append(d[0][out][:need])
        indices = np.concatenate(idx) if idx else np.zeros(0, np.int64)
        distances = np.concatenate(dist) if dist else np.zeros(0)
        same = np.arange(len(indices)) < n_same
        return Neighbors(indices.astype(np.int64), distances, same)

    def kneighbors(
        self,
        X,
        n_neighbors: int = 5,
        beta: Sequence[int] | None = None,
        return_distance: bool = True,
        kind: Sequence[str] | None = None,
    ):
        """scikit-learn style: ``(distances, indices)`` of shape ``(n_queries, n_neighbors)``.

        Rows follow the β rule (same-β shapes first) among the shapes of the query's kind;
        ``beta`` defaults to 0 and ``kind`` to surface for every query.
        """
        X = [np.asarray(x, dtype=np.float64).ravel() for x in X]
        beta = [0] * len(X) if beta is None else list(beta)
        kind = [DEFAULT_KIND] * len(X) if kind is None else list(kind)
        ranks = [
            self.rank(x, b, n_neighbors, kind=k) for x, b, k in zip(X, beta, kind, strict=True)
        ]
        ind = np.vstack([r.indices for r in ranks])
        if not return_distance:
            return ind
        return np.vstack([r.distances for r in ranks]), ind

    # -- index folders ----------------------------------------------------------------------
    @classmethod
    def load(
        cls,
        folder: str | os.PathLike,
        descriptor: str | None = None,
        metric: str = DEFAULT_METRIC,
        group_by_beta: bool | None = None,
    ) -> ShapeIndex:
        """Load an index folder written by :func:`retrieval.indexing.build_index`.

        Parameters
        ----------
        folder : path-like
        descriptor : {"trivial", "multi", "ranked", "connection"}, optional
            Which stored descriptor to search (default: the index's own; ``multi``/``ranked``
            need an index built with ``descriptor="multi"``, ``connection`` one built with
            ``descriptor="connection"``).
        metric : {"log", "euclidean"}
            Default :data:`DEFAULT_METRIC` (``"log"``), the distance the retrieval study
            selects.
        group_by_beta : bool, optional
            Default: True for multi-bundle and connection descriptors, False for the trivial
            one.
        """
        store = IndexStore(folder)
        params = store.params()
        descriptor = descriptor or params.descriptor
        if descriptor not in DESCRIPTOR_COLUMNS:
            raise QueryError(
                f"unknown descriptor {descriptor!r}; choose from {', '.join(DESCRIPTOR_COLUMNS)}"
            )
        need = NEEDS_INDEX.get(descriptor)
        if need is not None and params.descriptor != need:
            have = f"--descriptor {params.descriptor}"
            if params.descriptor == "trivial":
                have = "the trivial descriptor only"
            raise QueryError(
                f"{folder} was indexed with {have}; "
                f"{descriptor!r} needs an index built with --descriptor {need}"
            )
        shapes = store.read_table("shapes")
        if shapes.empty:
            raise IndexStoreError(f"{folder} holds no indexed shapes")
        col = shapes[DESCRIPTOR_COLUMNS[descriptor]]
        # ranked is stored only where all bundles were computed; beyond max_beta it falls back
        # to the trivial descriptor (the main one holds the lowest-M form, or with lowest = 0
        # the trivial one too; see the shapes' note)
        col = col.where(col.notna(), shapes["descriptor_trivial"])
        _check_shapes(store.table_path("shapes"), shapes, col, params.k)
        if group_by_beta is None:
            group_by_beta = descriptor != "trivial"
        kind = shapes["kind"].astype(object).where(shapes["kind"].notna(), DEFAULT_KIND)
        shapes = shapes.assign(kind=kind)
        # the trivial block, and for the connection descriptor the tangent block after it
        common = params.k * (1 + len(TANGENT)) if descriptor == "connection" else params.k
        self = cls(metric=metric, group_by_beta=group_by_beta, common_length=common)
        self.fit(list(col), beta=shapes["beta"].to_numpy(), kind=kind.to_numpy(object))
        self.shapes_ = shapes[["id", "path", "label", "beta", "kind"]].reset_index(drop=True)
        self.params_ = params
        self.descriptor_ = descriptor
        self.folder_ = str(folder)
        return self

    def describe(self, beta: int | None = None, kind: str | None = None) -> dict:
        """Parameters of the searched descriptor (the ``descriptor`` object of the JSON)."""
        doc = {
            **(self.params_.as_dict() if self.params_ else {}),
            "form": self.descriptor_,
            "metric": self.metric,
            "group_by_beta": self.grouped_,
            "kinds": self.kind_counts(),
        }
        if self.params_ is not None:
            doc["index_descriptor"] = doc.pop("descriptor")
        if beta is not None:
            doc["beta"] = int(beta)
        if kind is not None:
            doc["kind"] = kind
        return doc

    def descriptor_of(
        self,
        mesh: str | os.PathLike,
        weld: float | bool | None = None,
        tetrahedralize: float | None = None,
    ) -> QueryShape:
        """Descriptor of a mesh file computed with the index's own parameters, its β and kind.

        ``weld`` (``True`` or a tolerance) welds the query mesh even when the index's shapes
        were not welded: welding changes the vertex list, not the surface, so the descriptor
        stays comparable; a tetrahedral mesh is never welded. ``tetrahedralize`` (an edge
        length) fills a closed surface with tetrahedra and queries the solid, whatever the
        index did with its surfaces. ``None`` keeps the index's own setting.
        """
        if self.params_ is None:
            raise QueryError("descriptor_of needs an index loaded from a folder")
        params = self.params_
        if weld_tolerance(weld) is not None:
            if is_solid_path(mesh):
                raise QueryError(
                    f"{mesh}: welding applies to triangle meshes; a tetrahedral mesh is read as is"
                )
            params = replace(params, weld=weld_tolerance(weld))
        if tetrahedralize is not None:
            if is_solid_path(mesh):
                raise QueryError(
                    f"{mesh}: is a tetrahedral mesh already; nothing to tetrahedralize"
                )
            params = replace(params, tetrahedralize=tetrahedralize)
        res = compute_shape(str(mesh), str(mesh), params.as_dict())
        if not res["ok"]:
            raise QueryError(f"{mesh}: {res['error']}")
        row = res["row"]
        value = row[DESCRIPTOR_COLUMNS[self.descriptor_]]
        if value is None:
            value = row["descriptor_trivial"]
        return QueryShape(np.asarray(value), int(row["beta"]), str(row["kind"]))

    def query(
        self,
        mesh: str | os.PathLike,
        top: int = 10,
        weld: float | bool | None = None,
        tetrahedralize: float | None = None,
    ) -> pd.DataFrame:
        """Ranked neighbours of a mesh file among the shapes of its kind (``weld``,
        ``tetrahedralize``: see :meth:`descriptor_of`).

        Returns
        -------
        pandas.DataFrame
            Columns ``rank`` (1-based), ``id``, ``label``, ``distance``, ``beta``,
            ``same_beta`` (the result's β equals the query's), ``kind``, ``path``.
            The query's β and kind are in ``.attrs["beta"]`` and ``.attrs["kind"]``.
        """
        shape = self.descriptor_of(mesh, weld, tetrahedralize)
        table = self.query_descriptor(shape.values, shape.beta, top, shape.kind)
        table.attrs["beta"] = shape.beta
        table.attrs["kind"] = shape.kind
        return table

    def query_descriptor(
        self, x: np.ndarray, beta: int = 0, top: int = 10, kind: str = DEFAULT_KIND
    ) -> pd.DataFrame:
        """Like :meth:`query` for a descriptor already computed."""
        if top < 1:
            raise QueryError(f"top must be positive, got {top}")
        nb = self.rank(x, beta, top, kind=kind)
        meta = (
            self.shapes_
            if self.shapes_ is not None
            else pd.DataFrame(
                {
                    "id": [str(i) for i in range(self.n_samples_)],
                    "path": None,
                    "label": None,
                    "beta": self.beta_,
                    "kind": self.kind_,
                }
            )
        )
        sel = meta.iloc[nb.indices]
        return pd.DataFrame(
            {
                "rank": np.arange(1, len(nb.indices) + 1),
                "id": sel["id"].to_numpy(),
                "label": sel["label"].to_numpy(),
                "distance": nb.distances,
                "beta": sel["beta"].to_numpy(),
                "same_beta": sel["beta"].to_numpy() == int(beta),
                "kind": sel["kind"].to_numpy(),
                "path": sel["path"].to_numpy(),
            }
        )

    def other_kind_note(self, kind: str) -> str | None:
        """The note of a query of ``kind`` in an index that also holds the other kind."""
        others = {k: c for k, c in self.kind_counts().items() if k != kind}
        if not others:
            return None
        held = ", ".join(f"{c} {k}(s)" for k, c in others.items())
        return f"{held} of the index not compared: a {kind} is compared with {kind}s only"

    def query_document(
        self,
        mesh: str | os.PathLike,
        top: int = 10,
        weld: float | bool | None = None,
        tetrahedralize: float | None = None,
    ) -> dict:
        """The JSON document of ``bundledna query``."""
        table = self.query(mesh, top, weld, tetrahedralize)
        kind = table.attrs["kind"]
        results = [
            {
                "rank": int(r.rank),
                "id": str(r.id),
                "path": str(r.path),
                "label": None if pd.isna(r.label) else str(r.label),
                "distance": float(r.distance),
                "beta": int(r.beta),
                "same_beta": bool(r.same_beta),
                "kind": str(r.kind),
            }
            for r in table.itertuples(index=False)
        ]
        return {
            "query": str(mesh),
            "index": self.folder_,
            "descriptor": self.describe(table.attrs["beta"], kind),
            "note": self.other_kind_note(kind),
            "results": results,
        }


def _check_shapes(path, shapes: pd.DataFrame, col: pd.Series, k: int) -> None:
    """Refuse a shapes table whose types are right but whose values cannot be searched."""
    for name in ("id", "beta"):
        if shapes[name].isna().any():
            raise IndexStoreError(f"{path}: damaged table, column {name} has null values")
    if not shapes["id"].is_unique:
        dup = shapes["id"][shapes["id"].duplicated()].iloc[0]
        raise IndexStoreError(f"{path}: damaged table, shape {dup!r} appears more than once")
    for sid, value in zip(shapes["id"], col, strict=True):
        if value is None or (not isinstance(value, np.ndarray) and pd.isna(value)):
            raise IndexStoreError(f"{path}: damaged table, shape {sid!r} has no descriptor")
        value = np.asarray(value, dtype=np.float64)
        if len(value) < k or not np.all(np.isfinite(value)):
            raise IndexStoreError(
                f"{path}: damaged table, the descriptor of shape {sid!r} has {len(value)} "
                f"values{'' if np.all(np.isfinite(value)) else ' with NaN/Inf'}, expected "
                f"at least k = {k} finite values"
            )


def load_index(
    folder: str | os.PathLike, descriptor: str | None = None, metric: str = DEFAULT_METRIC
) -> ShapeIndex:
    """Shorthand for :meth:`ShapeIndex.load`."""
    return ShapeIndex.load(folder, descriptor=descriptor, metric=metric)


__all__ = ["ShapeIndex", "Neighbors", "QueryShape", "QueryError", "load_index", "IndexParams"]
