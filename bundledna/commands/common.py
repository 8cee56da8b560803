"""Options shared by several subcommands."""

from __future__ import annotations

import argparse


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


def positive_jobs(text: str) -> int:
    """``--jobs`` value: a positive integer (argparse turns the error into ``error: …``)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {n}")
    return n


def add_jobs_option(p) -> None:
    """``--jobs N``: processes solving the bundles of the mesh at the same time."""
    p.add_argument(
        "--jobs",
        type=positive_jobs,
        default=None,
        metavar="N",
        help="processes solving bundles at the same time (default: all cores when more than "
        "one bundle is solved; 1 = serial, in this process)",
    )
