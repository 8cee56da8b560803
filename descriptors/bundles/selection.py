"""Which bundles of a mesh to solve: ``"all"``, ``"trivial"`` or a list of χ strings."""

from __future__ import annotations

from collections.abc import Sequence

from descriptors.topology.classes import all_chis, parse_chi

# "all" bundles is refused past this beta (2**12 = 4096 eigenproblems).
MAX_ALL_BETA = 12


class BundleSelectionError(ValueError):
    """A bundle selection that does not fit the mesh."""


def select_bundles(bundles: str | Sequence[str], beta: int, max_beta: int = MAX_ALL_BETA) -> list:
    """χ strings for ``"all"``, ``"trivial"``, a comma-separated string or a list of χ."""
    if isinstance(bundles, str) and bundles == "all":
        if beta > max_beta:
            raise BundleSelectionError(
                f"this mesh has beta = {beta}, i.e. 2^{beta} bundles; 'all' is limited to "
                f"beta <= {max_beta}: choose bundles explicitly (e.g. 'trivial' or a "
                f"comma-separated list of {beta}-character 0/1 strings)"
            )
        return all_chis(beta)
    if isinstance(bundles, str) and bundles == "trivial":
        return ["0" * beta]
    items = bundles.split(",") if isinstance(bundles, str) else list(bundles)
    chis = []
    for c in items:
        c = c.strip()
        if c == "trivial":
            c = "0" * beta
        try:
            parse_chi(c, beta)
        except ValueError as exc:
            raise BundleSelectionError(str(exc)) from None
        if c not in chis:
            chis.append(c)
    if not chis:
        raise BundleSelectionError("no bundles selected")
    return chis
