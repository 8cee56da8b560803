"""Options shared by several subcommands."""

from __future__ import annotations


def add_mesh_options(p) -> None:
    """``--generators`` and ``--largest-component``: how a mesh is prepared."""
    p.add_argument(
        "--generators",
        choices=("shortest", "bfs"),
        default="shortest",
        help="tree-cotree variant (default shortest)",
    )
    p.add_argument(
        "--largest-component",
        action="store_true",
        help="keep the largest connected component instead of refusing several",
    )


def add_descriptor_options(p, verb: str) -> None:
    """``--descriptor`` and ``--metric`` of an index's stored descriptors."""
    p.add_argument(
        "--descriptor",
        choices=("trivial", "multi", "ranked"),
        default=None,
        help=f"stored descriptor to {verb} (default: the index's own)",
    )
    p.add_argument(
        "--metric",
        choices=("euclidean", "log"),
        default="euclidean",
        help="distance on the values or on their logarithms (default euclidean)",
    )
