"""The work of an index for one mesh file: its spectra, descriptors and row of the shapes table.

:func:`compute_shape` reads one file, which is a surface (OBJ, OFF, PLY, STL) or a solid (a
tetrahedral mesh, :data:`descriptors.mesh.solid_readers.SOLID_FORMATS`; or a closed surface
filled with tetrahedra when the parameters say ``tetrahedralize``), solves the bundles the
descriptor needs and returns the row; it never raises (a failure comes back as a record).
:func:`surface_shape` and :func:`solid_shape` are its two branches; the descriptors of both are
made by :func:`bundle_descriptors` from a prepared problem and its solver, the connection
descriptor of a surface (``descriptor="connection"``) by :func:`connection_columns`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from descriptors.bundles.problem import BundleProblem, prepare
from descriptors.bundles.solid_problem import prepare_solid
from descriptors.bundles.solid_solve import solve_solid_bundles
from descriptors.bundles.solve import solve_bundles
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.solid_readers import is_solid_path, read_solid
from descriptors.mesh.tetrahedralize import tetrahedralize
from descriptors.mesh.weld import weld_vertices
from descriptors.signatures.connection_dna import connection_dna, connection_spectra
from descriptors.signatures.lowest_bundles import lowest_bundles, lowest_descriptor
from descriptors.signatures.shape_dna import required_k, shape_dna

from .store import IndexParams


@dataclass(frozen=True)
class ShapeResult:
    """One shape's raw spectra and the columns of its row that do not depend on its kind.

    ``eigenvalues`` maps the ``chi`` of the spectra table to the raw eigenvalues: a χ string
    per real bundle, and ``T<N>`` / ``L<D>`` for the blocks of the connection descriptor.
    """

    eigenvalues: dict[str, np.ndarray]
    columns: dict
    notes: tuple[str, ...]


def _one_line(exc: BaseException) -> str:
    text = " ".join((str(exc).strip() or type(exc).__name__).split())
    return f"{type(exc).__name__}: {text}"


def bundle_descriptors(
    problem, p: IndexParams, solve: Callable, workers: int | None, search_lowest: bool
) -> ShapeResult:
    """Solve the bundles the index's descriptor needs and make the descriptors.

    Parameters
    ----------
    problem : BundleProblem or SolidProblem
    p : IndexParams
    solve : callable
        :func:`descriptors.bundles.solve.solve_bundles` or its solid counterpart.
    workers : int or None
        Processes solving the shape's bundles.
    search_lowest : bool
        Past ``max_beta``, pool the ``lowest`` bundles of smallest λ₀ (surfaces); otherwise
        the trivial descriptor only.
    """
    beta = problem.beta
    capped = p.descriptor == "multi" and beta > p.max_beta
    multi = p.descriptor == "multi" and not capped
    # past the cap: the bundles of lowest λ₀ are a basis-independent choice that costs
    # O(lowest · β) small solves instead of 2^β full ones
    search = lowest_bundles(problem, p.lowest) if capped and search_lowest and p.lowest else None
    if multi:
        bundles = "all"
    elif search is not None:
        bundles = ["0" * beta, *search.chis]
    else:
        bundles = "trivial"
    spectra = solve(
        problem,
        required_k(p.k),
        bundles,
        max_beta=max(p.max_beta, beta if multi else 0),
        keep_eigenvectors=False,  # descriptors need the eigenvalues only
        workers=workers,
    )
    opts = dict(k=p.k, normalization=p.normalization, reweight=p.reweight)
    trivial = shape_dna(spectra, form="trivial", **opts).values
    ranked = shape_dna(spectra, form="ranked", **opts).values if multi else None
    if multi:
        main, form = shape_dna(spectra, form="pooled", **opts).values, "pooled"
    elif search is not None:
        low = lowest_descriptor(spectra, search.chis, **opts)
        main, form = low.values, low.params.form
    else:
        main, form = trivial, "trivial"
    notes = []
    if search is not None:
        notes.append(
            f"beta {beta} > max_beta {p.max_beta}: 2^{beta} bundles not computed, "
            f"{form} descriptor from the {len(search.chis)} nontrivial bundles of lowest "
            f"lambda_0 ({search.evaluations} lambda_0 solves"
            f"{'' if search.converged else ', search stopped at max_expansions'})"
        )
    elif capped:
        notes.append(
            f"beta {beta} > max_beta {p.max_beta}: 2^{beta} bundles not computed, "
            "trivial descriptor only"
        )
    columns = {
        "beta": int(beta),
        "bundles": len(spectra.bundles),
        "form": form,
        "descriptor": main,
        "descriptor_trivial": trivial,
        "descriptor_ranked": ranked,
    }
    eigenvalues = {b.chi: np.asarray(b.eigenvalues) for b in spectra.bundles}
    return ShapeResult(eigenvalues, columns, tuple(notes))


def connection_columns(problem: BundleProblem, p: IndexParams) -> ShapeResult:
    """The connection descriptor of a prepared surface (trivial, TM and, where β = 0, L_1, L_2).

    The blocks are those of :func:`descriptors.signatures.connection_dna.connection_spectra`
    with its defaults and ``flat="canonical"``, solved one after another in this process; on
    β ≥ 1 the note says that the degree blocks were left out.

    Raises
    ------
    BundleDegreeError
        A non-orientable surface (it carries no complex line bundle of nonzero degree).
    """
    spectra = connection_spectra(problem, p.k)
    main = connection_dna(spectra, p.k, p.normalization, p.reweight)
    trivial = main.values[: p.k]
    notes = []
    if spectra.omitted:
        degrees = ", ".join(f"L{d}" for d in spectra.omitted)
        notes.append(
            f"beta {spectra.beta} >= 1: {degrees} left out (connections of one curvature differ "
            "by a flat part, none canonical); descriptor = trivial + tangent blocks"
        )
    columns = {
        "beta": int(spectra.beta),
        "bundles": 1 + len(spectra.blocks),
        "form": main.params.form,
        "descriptor": main.values,
        "descriptor_trivial": trivial,
        "descriptor_ranked": None,
    }
    eigenvalues = {"0" * spectra.beta: spectra.trivial}
    eigenvalues.update({b.label: b.eigenvalues for b in spectra.blocks})
    return ShapeResult(eigenvalues, columns, tuple(notes))


def solid_shape(
    V: np.ndarray, T: np.ndarray, p: IndexParams, workers: int | None, notes: tuple = ()
) -> tuple[dict, dict[str, np.ndarray]]:
    """The row and raw spectra of a solid given by its vertices and tetrahedra."""
    if p.descriptor == "connection":
        raise ValueError(
            "the connection descriptor is defined on surfaces (complex line bundles of a "
            "surface); a solid cannot be indexed with it (use --descriptor trivial or multi)"
        )
    problem = prepare_solid(
        V,
        T,
        order=p.order,
        generators=p.generators,
        bc=p.bc,
        largest_component=p.largest_component,
    )
    # the lowest-bundle search is written for surfaces: a solid past max_beta gets the
    # trivial descriptor
    res = bundle_descriptors(problem, p, solve_solid_bundles, workers, search_lowest=False)
    info = problem.info
    row = {
        **res.columns,
        "kind": "solid",
        "genus": None,
        "boundary_loops": None,
        "area": float(info.boundary_area),
        "vertices": int(info.vertices),
        "faces": None,
        "volume": float(info.volume),
        "tetrahedra": int(info.tetrahedra),
        "boundary_components": int(info.boundary_components),
        "note": "; ".join((*notes, *res.notes)) or None,
    }
    return row, res.eigenvalues


def surface_shape(
    path: str, p: IndexParams, workers: int | None
) -> tuple[dict, dict[str, np.ndarray]]:
    """The row and raw spectra of a surface file, or of the solid it bounds
    (``tetrahedralize``)."""
    V, F = read_mesh(path)
    notes = []
    if p.weld is not None:
        welded = weld_vertices(V, F, p.weld, name=path)
        V, F = welded.V, welded.F
        if welded.merged or welded.collapsed:
            notes.append(
                f"welded: {welded.merged} vertices merged, {welded.collapsed} faces dropped"
            )
    problem = prepare(
        V,
        F,
        order=p.order,
        generators=p.generators,
        bc=p.bc,
        largest_component=p.largest_component,
    )
    info = problem.info
    if p.tetrahedralize is not None and info.boundary_loops == 0:
        VT, TT = tetrahedralize(problem.V, problem.F, p.tetrahedralize)
        notes.append(
            f"tetrahedralized (edge {p.tetrahedralize:g}) from a closed surface of "
            f"{info.vertices} vertices, {info.faces} faces"
        )
        return solid_shape(VT, TT, p, workers, tuple(notes))
    if p.tetrahedralize is not None:
        notes.append(
            f"not tetrahedralized: {info.boundary_loops} boundary loops, indexed as a surface"
        )
    if p.descriptor == "connection":
        res = connection_columns(problem, p)
    else:
        res = bundle_descriptors(problem, p, solve_bundles, workers, search_lowest=True)
    row = {
        **res.columns,
        "kind": "surface",
        "genus": info.genus,
        "boundary_loops": int(info.boundary_loops),
        "area": float(info.area),
        "vertices": int(info.vertices),
        "faces": int(info.faces),
        "volume": None,
        "tetrahedra": None,
        "boundary_components": None,
        "note": "; ".join((*notes, *res.notes)) or None,
    }
    return row, res.eigenvalues


def compute_shape(key: str, path: str, params: dict) -> dict:
    """Spectra and descriptors of one mesh file (a surface or a solid); never raises.

    Parameters
    ----------
    key : str
        Returned unchanged (the caller's id of the task).
    path : str
        Mesh file.
    params : dict
        :meth:`IndexParams.as_dict` (a plain dict, so the task travels cheaply to workers),
        and optionally ``"bundle_workers"``: processes solving the shape's bundles (the
        ``workers`` of :func:`descriptors.bundles.solve.solve_bundles`; default 1, serial).

    Returns
    -------
    dict
        ``{"key", "ok": True, "row": {...shape columns...}, "spectra": {chi: array}}`` (χ
        strings; ``T<N>``, ``L<D>`` for connection blocks) or
        ``{"key", "ok": False, "error": "Type: message"}``.
    """
    from threadpoolctl import threadpool_limits

    p = IndexParams.from_dict(params)
    workers = params.get("bundle_workers", 1)
    t0 = time.perf_counter()
    try:
        # one BLAS thread per worker: with several processes on few cores, more threads only
        # oversubscribe them (ARPACK ran 3-10x slower with 2 OpenBLAS threads on 2 busy cores)
        with threadpool_limits(1):
            if is_solid_path(path):
                row, spectra = solid_shape(*read_solid(path), p, workers)
            else:
                row, spectra = surface_shape(path, p, workers)
        row["seconds"] = time.perf_counter() - t0
        return {
            "key": key,
            "ok": True,
            "row": row,
            "spectra": spectra,
        }
    except Exception as exc:  # one bad mesh must not stop the run: it becomes a failure record
        return {"key": key, "ok": False, "error": _one_line(exc)}
