"""The validation table of the connection Laplacians: every case against a reference, with orders.

``python -m experiments.connection_validation [--out DIR]`` writes ``connection_validation.md``
and ``.json`` (default ``docs/``). Errors are the largest relative error of the first ``k``
eigenvalues (``|λ − ref| / max(|ref|, 1)``); orders are ``log2(e_h / e_{h/2})`` between
successive meshes. References (:mod:`descriptors.surfaces.connection_references`): the monopole
harmonics of the unit sphere, the Landau levels of a flat torus, separation of variables on a
torus of revolution; and, for the flat part and the gauge, bundledna's own U(1) solver and the
same problem in other frames. The icosphere is a polyhedral approximation of the sphere, so
every element order converges at O(h²) there; the flat tori have exact geometry.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from descriptors.bundles.connection_spectrum import connection_spectrum, problem_connection
from descriptors.bundles.holonomy import holonomy_spectrum
from descriptors.bundles.problem import prepare
from descriptors.discretization.connection_assembly import connection_matrices
from descriptors.linalg.eigen import eigensolve
from descriptors.surfaces.connection_references import (
    landau_levels,
    revolution_connection_eigenvalues,
    sphere_bundle_eigenvalues,
)
from descriptors.surfaces.flat_orientable import flat_torus
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from experiments.outputs import markdown_table, write_json

REPO = Path(__file__).resolve().parents[1]


def rel_err(lam: np.ndarray, ref: np.ndarray) -> float:
    """Largest ``|λ − ref| / max(|ref|, 1)``."""
    return float(np.max(np.abs(lam - ref) / np.maximum(np.abs(ref), 1.0)))


def _row(mesh: str, case: str, element: str, meshes: list[str], errors: list[float]) -> dict:
    e = np.asarray(errors)
    orders = np.log2(e[:-1] / e[1:]) if len(e) > 1 else np.zeros(0)
    return {
        "mesh": mesh,
        "case": case,
        "element": element,
        "meshes": " → ".join(meshes),
        "errors": " → ".join(f"{x:.2g}" for x in e),
        "orders": ", ".join(f"{o:.2f}" for o in orders) or "—",
    }


def sphere_rows(k: int = 16) -> list[dict]:
    """The unit sphere, P1 on icospheres of 642, 2562 and 10242 vertices."""
    rows = []
    meshes = [sphere(level) for level in (2, 3, 4)]
    for N, D in ((1, 0), (2, 0), (4, 0), (0, 1), (0, -1), (0, 3), (1, -2)):
        ref = sphere_bundle_eigenvalues(2 * N + D, k)
        errors = [rel_err(connection_spectrum(prepare(V, F), N, D, k=k).eigenvalues, ref)
                  for V, F in meshes]  # fmt: skip
        case = f"TM^{N} ⊗ L_{D}: l(l+1) − ({2 * N + D}/2)²"
        rows.append(_row("unit sphere", case, "P1", [str(len(V)) for V, _ in meshes], errors))
    return rows


def landau_rows(k: int = 6) -> list[dict]:
    """Flat torus 1 × 1.3 (intrinsic lengths), degree 2 with flat holonomy (0.3, 0.7)."""
    rows = []
    for order, sizes in ((1, (8, 16, 32)), (2, (6, 12, 24)), (3, (4, 8, 16))):
        errors, names = [], []
        for n in sizes:
            V, F, L = flat_torus(1.0, 1.3, n, int(round(n * 1.3)))
            p = prepare(V, F, order=order, lengths=L)
            s = connection_spectrum(p, 0, 2, "0.3,0.7", k=k)
            errors.append(rel_err(s.eigenvalues, landau_levels(2, 1.3, k)))
            names.append(f"{n}×{int(round(n * 1.3))}")
        case = "L_2 ⊗ flat(0.3, 0.7): Landau levels"
        rows.append(_row("flat torus 1 × 1.3", case, f"P{order}", names, errors))
    return rows


def revolution_rows(k: int = 20) -> list[dict]:
    """Torus of revolution R = 1, r = 0.4, P1, against separation of variables."""
    rows = []
    for N in (1, 2, 4):
        ref = revolution_connection_eigenvalues(1.0, 0.4, N, k)
        errors, names = [], []
        for nu in (40, 80, 160):
            nv = int(nu * 0.4)
            s = connection_spectrum(prepare(*torus_of_revolution(1.0, 0.4, nu, nv)), N, 0, k=k)
            errors.append(rel_err(s.eigenvalues, ref))
            names.append(f"{nu}×{nv}")
        case = f"TM^{N}: separation of variables"
        rows.append(_row("torus of revolution 1, 0.4", case, "P1", names, errors))
    return rows


def identity_rows(k: int = 12) -> list[dict]:
    """N = D = 0 with a holonomy against the U(1) solver; frames turned at random."""
    rows = []
    V, F = torus_of_revolution(1.0, 0.4, 24, 12)
    for order in (1, 2, 3):
        p = prepare(V, F, order=order)
        worst = 0.0
        for phases in ([0.2, 0.35], [0.5, 0.0]):
            s = connection_spectrum(p, 0, 0, phases, k=k).eigenvalues
            h = holonomy_spectrum(p, phases, k, force_complex=True).eigenvalues
            worst = max(worst, float(np.abs(s - h).max() / h.max()))
        case = "N = D = 0, holonomy (0.2, 0.35), (0.5, 0): = U(1) solver"
        rows.append(_row("torus of revolution 24 × 12", case, f"P{order}", ["576"], [worst]))
    rng = np.random.default_rng(7)
    for order in (1, 2):
        p = prepare(V, F, order=order)
        conn = problem_connection(p, 1, 3, np.array([0.2, 0.35]))
        turned = conn.gauge_transform(
            p.discretization.topo.edges, rng.uniform(0, 2 * np.pi, len(V))
        )
        lam = [eigensolve(*connection_matrices(p.discretization, c), k, -0.1).eigenvalues
               for c in (conn, turned)]  # fmt: skip
        err = float(np.abs(lam[0] - lam[1]).max() / lam[0].max())
        case = "TM ⊗ L_3 ⊗ flat, random vertex frames: gauge invariance"
        rows.append(_row("torus of revolution 24 × 12", case, f"P{order}", ["576"], [err]))
    return rows


def run(out: Path) -> list[dict]:
    """Every row of the table; writes it as Markdown and JSON into ``out``."""
    t0 = time.perf_counter()
    rows = sphere_rows() + landau_rows() + revolution_rows() + identity_rows()
    cols = ["mesh", "case", "element", "meshes", "errors", "orders"]
    text = [
        "# Connection Laplacians: validation table",
        "",
        "Made by `python -m experiments.connection_validation` "
        f"({time.perf_counter() - t0:.0f} s). "
        "Errors: the largest relative error of the first k eigenvalues, |λ − ref| / "
        "max(|ref|, 1); orders: log2(e_h / e_h/2) between successive meshes. References "
        "(`descriptors.surfaces.connection_references`): the monopole harmonics of the unit "
        "sphere (k = 16), the Landau levels of a flat torus (k = 6), separation of variables "
        "on a torus of revolution (k = 20); for the flat part and the gauge, the U(1) solver "
        "and the same problem in randomly turned vertex frames (k = 12). The icosphere is a "
        "polyhedral approximation of the sphere, so P1 converges at O(h²) there; the flat "
        "torus has exact geometry (intrinsic lengths), where P2 and P3 reach O(h⁴) and O(h⁶).",
        "",
        markdown_table(pd.DataFrame(rows, columns=cols)),
        "",
    ]
    out.mkdir(parents=True, exist_ok=True)
    (out / "connection_validation.md").write_text("\n".join(text))
    write_json(out / "connection_validation.json", {"rows": rows})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.connection_validation")
    ap.add_argument("--out", default=str(REPO / "docs"), help="output folder (default docs/)")
    args = ap.parse_args(argv)
    for r in run(Path(args.out)):
        sys.stdout.write(f"{r['mesh']:28s} {r['case'][:48]:48s} {r['element']} {r['errors']}  "
                         f"orders {r['orders']}\n")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
