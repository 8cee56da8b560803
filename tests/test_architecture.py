"""The layout of docs/architecture.md holds: imports point down, no circles, short files."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("descriptors", "retrieval", "experiments", "bundledna")
# the packages, bottom first: a package imports only those before it
PACKAGE_ORDER = {name: i for i, name in enumerate(PACKAGES)}
# the layers of descriptors/, bottom first ("" is the public faces at the top level)
LAYERS = ("common", "topology", "linalg", "mesh", "discretization", "bundles", "signatures", "")
SURFACES_MAY_USE = {"common", "topology", "mesh", "surfaces"}
# where a function-level import of a project module is allowed: the command line loads a
# subcommand's needs when it runs; the benchmark worker's start-up is part of what it times
LAZY_ALLOWED = ("bundledna/", "experiments/bench/worker.py", "experiments/bench/meshes.py")
MAX_LINES = 600


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imports(module: str, path: Path) -> list[tuple[str, bool]]:
    """(imported project module, at module level) for every import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top = {id(n) for n in tree.body}
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = module.split(".") if is_pkg else module.split(".")[:-1]
                pkg = pkg[: len(pkg) - (node.level - 1)]
                base = ".".join(pkg + ([base] if base else []))
            names = [f"{base}.{a.name}" for a in node.names] or [base]
        else:
            continue
        for n in names:
            target = _resolve(n)
            if target and target != module and target.split(".")[0] in PACKAGES:
                out.append((target, id(node) in top))
    return out


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 else ""


def test_packages_import_only_downwards():
    bad = [
        (m, t)
        for m, deps in GRAPH.items()
        for t, _ in deps
        if PACKAGE_ORDER[t.split(".")[0]] > PACKAGE_ORDER[m.split(".")[0]]
    ]
    assert not bad


def test_descriptor_layers_import_only_downwards():
    bad = []
    for m, deps in GRAPH.items():
        if not m.startswith("descriptors.") or m.count(".") < 1:
            continue
        own = _layer(m)
        for t, _ in deps:
            if not t.startswith("descriptors"):
                continue
            theirs = _layer(t)
            if own == "surfaces":
                ok = theirs in SURFACES_MAY_USE
            elif theirs == "surfaces":
                ok = own == ""  # only tests, studies and docs use the test surfaces
            else:
                ok = (
                    own in LAYERS and theirs in LAYERS and LAYERS.index(theirs) <= LAYERS.index(own)
                )
            if not ok:
                bad.append((m, t))
    assert not bad


def test_no_import_circles():
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    circles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w, _ in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            # a package's __init__ naming its own submodules is its face, not a circle
            root = min(comp, key=len)
            if len(comp) > 1 and not all(c.startswith(root + ".") or c == root for c in comp):
                circles.append(sorted(comp))

    for v in GRAPH:
        if v not in index:
            visit(v)
    assert not circles


def test_project_imports_stand_at_module_level():
    lazy = [
        (m, t)
        for m, deps in GRAPH.items()
        for t, at_top in deps
        if not at_top and not str(MODULES[m].relative_to(ROOT)).startswith(LAZY_ALLOWED)
    ]
    assert not lazy


@pytest.mark.parametrize("module", sorted(MODULES))
def test_files_are_short(module):
    assert MODULES[module].read_text(encoding="utf-8").count("\n") <= MAX_LINES
