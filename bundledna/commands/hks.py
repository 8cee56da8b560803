"""``bundledna hks MESH``: heat kernel signatures of line bundles, as CSV or NPZ.

MESH may be a solid (a tetrahedral mesh file, or a closed surface with ``--tetrahedralize``):
its bundles are those of :mod:`descriptors.bundles.solid_solve`, the values are taken at every
vertex of the solid (interior ones too), the JSON's ``mesh`` object describes the tetrahedra
and ``--ply`` writes the boundary surface coloured by its vertices' values.
"""

from __future__ import annotations

import io
import sys
import time
from pathlib import Path

import numpy as np

from descriptors.common.files import write_npz_atomic, write_text_atomic

from ..output import write_json
from .common import add_jobs_option, add_mesh_options, read_problem_from_args
from .connection import add_connection_options, connection_hks_spectra, wants_connection
from .solid import (
    add_tetrahedralize_option,
    read_solid_problem_from_args,
    solid_boundary_faces,
    wants_solid,
)

FORMATS = (".csv", ".npz")


def register(sub) -> None:
    p = sub.add_parser(
        "hks",
        help="heat kernel signatures on the line bundles of a mesh",
        description="Heat kernel signature HKS(x, t) = sum_k exp(-t lambda_k) f_k(x)^2 of the "
        "selected real line bundles at every vertex, written as CSV (one column per bundle and "
        "time) or NPZ (arrays hks (bundles, vertices, times), times, chis), chosen by the --out "
        "extension. Times are common to all bundles; --auto N spans the union of the bundles' "
        "Sun-Ovsjanikov-Guibas ranges [4 ln10/lambda_max, 4 ln10/lambda_min] (lambda_min the "
        "first nonzero eigenvalue). A tetrahedral mesh (Gmsh, Medit, VTK, TetGen) gives the "
        "HKS at every vertex of the solid.",
    )
    p.add_argument("mesh", metavar="MESH", help="mesh file (triangles or tetrahedra)")
    p.add_argument(
        "--bundle", default="all", help="'all' (default), 'trivial', or comma-separated CHI strings"
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--times", default=None, metavar="T1,T2,...", help="comma-separated positive times"
    )
    g.add_argument(
        "--auto",
        type=int,
        default=None,
        metavar="N",
        help="N log-spaced automatic times (default 10)",
    )
    p.add_argument(
        "--holonomy",
        default=None,
        metavar="A0,A1,...",
        help="the HKS sum_k exp(-t lambda_k) |f_k(x)|^2 of one flat U(1) bundle instead of "
        "--bundle: a holonomy phase per generator (fraction of a turn, modulo 1)",
    )
    add_connection_options(p)
    p.add_argument("--k", type=int, default=100, help="eigenpairs per bundle (default 100)")
    p.add_argument(
        "--order",
        type=int,
        choices=(1, 2, 3),
        default=1,
        help="Lagrange element order (default 1; 1 or 2 on a solid); values are taken at the "
        "vertices",
    )
    add_tetrahedralize_option(p)
    p.add_argument("--scaled", action="store_true", help="divide by the heat trace Z(t)")
    add_mesh_options(p)
    add_jobs_option(p)
    p.add_argument("--out", required=True, metavar="FILE", help="output .csv or .npz")
    p.add_argument(
        "--ply",
        default=None,
        metavar="PLYFILE",
        help="also write an ASCII PLY with vertex colours (log HKS, viridis)",
    )
    p.add_argument(
        "--time-index",
        type=int,
        default=None,
        metavar="I",
        help="time coloured in the PLY (default the middle one)",
    )
    p.add_argument(
        "--ply-bundle",
        default=None,
        metavar="CHI",
        help="bundle coloured in the PLY (default the first selected)",
    )
    p.add_argument(
        "--json",
        default=None,
        metavar="OUT",
        help="also write a JSON summary (times, bundles, convergence), '-' = stdout",
    )
    p.set_defaults(func=run)


def _parse_times(text: str) -> np.ndarray:
    try:
        t = np.array([float(s) for s in text.split(",") if s.strip()], dtype=np.float64)
    except ValueError:
        raise ValueError(f"--times must be comma-separated numbers, got {text!r}") from None
    if t.size == 0 or not np.all(np.isfinite(t)) or np.any(t <= 0):
        raise ValueError(f"--times must be finite positive numbers, got {text!r}")
    return t


def _check_args(args) -> str:
    if args.k < 1:
        raise ValueError(f"--k must be positive, got {args.k}")
    if args.auto is not None and args.auto < 1:
        raise ValueError(f"--auto must be positive, got {args.auto}")
    ext = Path(args.out).suffix.lower()
    if ext not in FORMATS:
        raise ValueError(f"--out must end in .csv or .npz, got {args.out!r}")
    if args.ply is not None and Path(args.ply).suffix.lower() != ".ply":
        raise ValueError(f"--ply must end in .ply, got {args.ply!r}")
    return ext


def common_auto_times(spectra, n: int) -> np.ndarray:
    """``n`` log-spaced times over the union of the bundles' automatic ranges."""
    from descriptors.signatures.heat import auto_times

    ends = np.array([auto_times(b.eigenvalues, 2) for b in spectra.bundles])
    lo, hi = ends[:, 0].min(), ends[:, 1].max()
    return np.array([np.sqrt(lo * hi)]) if n == 1 else np.geomspace(lo, hi, n)


def column_names(chis, times) -> list[str]:
    """CSV column names ``CHI@t=TIME`` in bundle-major order."""
    return [f"{c}@t={t:.6g}" for c in chis for t in times]


def write_csv(path: Path, H: np.ndarray, chis, times) -> None:
    """Write (bundles, vertices, times) values as CSV: ``vertex`` then one column per pair."""
    nb, n, nt = H.shape
    table = H.transpose(1, 0, 2).reshape(n, nb * nt)
    buf = io.StringIO()
    buf.write(",".join(["vertex"] + column_names(chis, times)) + "\n")
    data = np.column_stack([np.arange(n), table])
    np.savetxt(buf, data, delimiter=",", fmt=["%d"] + ["%.10g"] * (nb * nt))
    write_text_atomic(path, buf.getvalue())


def vertex_colors(values: np.ndarray) -> np.ndarray:
    """(n,) positive values -> (n, 3) uint8 viridis colours of log(values), min-max scaled."""
    from matplotlib import colormaps

    v = np.log(np.maximum(values, np.finfo(float).tiny))
    span = v.max() - v.min()
    u = (v - v.min()) / span if span > 0 else np.full_like(v, 0.5)
    return np.round(colormaps["viridis"](u)[:, :3] * 255).astype(np.uint8)


def write_ply(
    path: Path, V: np.ndarray, F: np.ndarray, colors: np.ndarray, quality: np.ndarray | None = None
) -> None:
    """ASCII PLY with per-vertex ``red green blue`` (uchar) and optional ``quality`` (double).

    libigl 2.6.3's reader aborts the process (double free) on a vertex ``quality`` property
    next to these, so the command writes colours only; the values are in the CSV/NPZ.
    """
    n, m = len(V), len(F)
    head = [
        "ply",
        "format ascii 1.0",
        "comment bundledna hks",
        f"element vertex {n}",
        "property double x",
        "property double y",
        "property double z",
        "property uchar red",
        "property uchar green",
        "property uchar blue",
    ]
    if quality is not None:
        head.append("property double quality")
    head += [f"element face {m}", "property list uchar int vertex_indices", "end_header"]
    buf = io.StringIO()
    buf.write("\n".join(head) + "\n")
    cols = [V, colors]
    fmt = ["%.17g"] * 3 + ["%d"] * 3
    if quality is not None:
        cols.append(quality[:, None])
        fmt.append("%.10g")
    np.savetxt(buf, np.column_stack(cols), fmt=fmt, delimiter=" ")
    np.savetxt(buf, np.column_stack([np.full(m, 3), F]), fmt="%d", delimiter=" ")
    write_text_atomic(path, buf.getvalue())


def _surface_spectra(args, progress):
    """The prepared surface, its selected bundles and a function solving them."""
    from descriptors.bundles.selection import MAX_ALL_BETA, select_bundles
    from descriptors.bundles.solve import solve_bundles

    problem = read_problem_from_args(args, bc=False)
    info = problem.info
    line = f"{info.vertices} vertices, {info.faces} faces, beta {info.beta}"
    if wants_connection(args):
        spectra, chis = connection_hks_spectra(args, problem)
        return problem, chis, line, lambda: spectra
    if args.holonomy is not None:
        spectra, chis = _holonomy_spectra(args, problem)
        return problem, chis, line, lambda: spectra
    chis = select_bundles(args.bundle, info.beta, MAX_ALL_BETA)
    return (
        problem,
        chis,
        line,
        lambda: solve_bundles(problem, args.k, chis, progress=progress, workers=args.jobs),
    )


def _solid_spectra(args, progress):
    """The prepared solid, its selected bundles and a function solving them."""
    from descriptors.bundles.selection import MAX_ALL_BETA, select_bundles
    from descriptors.bundles.solid_solve import solve_solid_bundles

    if wants_connection(args):
        raise ValueError(
            "--tangent and --degree are for triangle meshes (surfaces); a solid has the real "
            "bundles of --bundle"
        )
    problem = read_solid_problem_from_args(args, bc=False)
    info = problem.info
    line = f"{info.vertices} vertices, {info.tetrahedra} tetrahedra, beta {info.beta}"
    chis = select_bundles(args.bundle, info.beta, MAX_ALL_BETA)
    return (
        problem,
        chis,
        line,
        lambda: solve_solid_bundles(problem, args.k, chis, progress=progress, workers=args.jobs),
    )


def run(args) -> int:
    from descriptors.signatures.heat import heat_kernel_signature, problem_measure

    ext = _check_args(args)
    times = _parse_times(args.times) if args.times is not None else None
    t0 = time.perf_counter()

    def progress(i, n, chi):
        print(f"  bundle {i + 1}/{n} chi={chi or '(none)'}", file=sys.stderr)

    solid = wants_solid(args)
    problem, chis, line, solve = (_solid_spectra if solid else _surface_spectra)(args, progress)
    info = problem.info
    if args.ply_bundle is not None and args.ply_bundle not in chis:
        raise ValueError(f"--ply-bundle {args.ply_bundle!r} is not among the selected bundles")
    print(
        f"{args.mesh}: {line}; {len(chis)} bundle(s), P{args.order}, k={args.k}",
        file=sys.stderr,
    )
    spectra = solve()
    if times is None:
        times = common_auto_times(spectra, 10 if args.auto is None else args.auto)
    if args.time_index is not None and not -len(times) <= args.time_index < len(times):
        raise ValueError(f"--time-index {args.time_index} out of range for {len(times)} times")
    # a solid's eigenvectors are orthonormal in L² over its volume: the same sums, with the
    # three-dimensional truncation estimates
    measure = problem_measure(problem)
    sigs = [
        heat_kernel_signature(b, times, info.vertices, args.scaled, **measure)
        for b in spectra.bundles
    ]
    H = np.stack([s.values for s in sigs])  # (bundles, vertices, times)
    chi_arr = np.array(chis, dtype=f"<U{max(1, max(len(c) for c in chis))}")
    out = Path(args.out)
    if ext == ".csv":
        write_csv(out, H, chis, times)
    else:
        write_npz_atomic(
            out,
            hks=H,
            times=times,
            chis=chi_arr,
            trace=np.stack([s.trace for s in sigs]),
            eigenvalues=np.stack([b.eigenvalues for b in spectra.bundles]),
            scaled=np.array(bool(args.scaled)),
        )
    converged = np.all([s.converged(1e-6) for s in sigs], axis=0)
    if args.ply is not None:
        ti = len(times) // 2 if args.time_index is None else args.time_index
        bi = chis.index(args.ply_bundle) if args.ply_bundle is not None else 0
        vals = H[bi, :, ti]
        faces = solid_boundary_faces(problem) if solid else problem.F
        write_ply(Path(args.ply), problem.V, faces, vertex_colors(vals))
        print(
            f"  PLY: bundle {chis[bi] or '-'} at t={times[ti]:.6g} -> {args.ply}", file=sys.stderr
        )
    seconds = time.perf_counter() - t0
    if args.json is not None:
        write_json(
            {
                "mesh": {"path": str(args.mesh), **info.as_dict()},
                "order": args.order,
                "k": args.k,
                "scaled": bool(args.scaled),
                "times": times.tolist(),
                "chis": list(chis),
                "converged": converged.tolist(),
                "out": str(out),
                "ply": args.ply,
                "seconds": seconds,
            },
            args.json,
        )
    print(
        f"done in {seconds:.2f} s: {len(chis)} bundle(s) x {len(times)} times "
        f"[{times.min():.4g}, {times.max():.4g}] -> {out}; truncation converged (1e-6) at "
        f"{int(converged.sum())}/{len(times)} times",
        file=sys.stderr,
    )
    return 0


def _holonomy_spectra(args, problem):
    """The one flat U(1) bundle of ``--holonomy``, shaped like ``Spectra`` for the HKS.

    The HKS needs |f_k|² only, which does not depend on the gauge: the bundle's entry holds
    the moduli of the complex eigenvectors, whose squares are those densities.
    """
    from types import SimpleNamespace

    from descriptors.bundles.holonomy import check_phases, holonomy_spectrum

    phases = check_phases(problem, args.holonomy)
    s = holonomy_spectrum(problem, phases, args.k)
    label = "holonomy=" + ",".join(f"{a:.6g}" for a in phases)
    bundle = SimpleNamespace(
        chi=label, trivial=False, eigenvalues=s.eigenvalues, eigenvectors=np.abs(s.eigenvectors)
    )
    return SimpleNamespace(bundles=(bundle,)), [label]
