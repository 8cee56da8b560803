"""retrieval: dataset indexing, nearest-neighbour queries and evaluation of Shape-DNA descriptors.

Public API::

    from retrieval import build_index, IndexParams, ShapeIndex, load_index, evaluate_index
"""

from .evaluate import evaluate_index, plot_precision_recall, query_metrics
from .indexing import IndexSummary, build_index, compute_shape
from .search import QueryError, ShapeIndex, load_index
from .store import IndexLockedError, IndexParams, IndexStore, IndexStoreError

__all__ = [
    "IndexLockedError",
    "IndexParams",
    "IndexStore",
    "IndexStoreError",
    "IndexSummary",
    "QueryError",
    "ShapeIndex",
    "build_index",
    "compute_shape",
    "evaluate_index",
    "load_index",
    "plot_precision_recall",
    "query_metrics",
]
