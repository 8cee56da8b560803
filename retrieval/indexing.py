"""Building an index: per-shape spectra and descriptors, cached, flushed in batches, parallel.

:func:`~retrieval.shape_compute.compute_shape` does the work for one mesh file (a surface or a
solid) and never raises (a failure comes back as a record); :func:`build_index` runs it over a
dataset serially, in local processes (joblib, ``jobs > 1``) or on a Dask cluster
(``scheduler``), and keeps the index folder consistent:

- a shape whose file content (SHA-256) is already in the index, with the same
  :class:`~retrieval.store.IndexParams`, is not recomputed; renamed or moved files keep their
  rows (path, id and label are refreshed); rows of files no longer in the dataset are dropped;
- a file recorded in ``failures`` with the same content is not retried unless
  ``retry_failed=True``;
- results are written every ``batch_size`` completed shapes (or ``flush_seconds``), each table
  atomically, so an interrupted run loses at most the unflushed batch and the next run resumes;
- a lock file keeps a second indexer off the same folder;
- a file listed in the dataset that does not exist (or cannot be read) is a failure row, like a
  file that cannot be parsed; it is retried on every run (it has no content hash);
- with ``jobs > 1``, a worker process that dies (killed, segfault, out of memory) does not stop
  the run (:func:`retrieval.parallel.process_map`): joblib/loky then loses every task in flight,
  so each worker marks the task it is running in a small file; after the crash the marked tasks
  are rerun one by one, each in a fresh single-worker pool, and the one whose worker dies again
  is recorded as a failure (``worker died while computing this shape ...``); the others go back
  to a fresh pool. On a Dask cluster the scheduler retries a task whose worker died and then
  reports it (``KilledWorker``), which is recorded the same way. A serial run (``jobs=1``)
  computes in the indexing process itself: a crash there ends the run, and the next run resumes.
"""

from __future__ import annotations

import logging
import os
import re
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from descriptors.common.extras import require
from descriptors.linalg.runtime import configure_process

from .dataset import load_dataset
from .parallel import process_map
from .shape_compute import compute_shape
from .store import IndexParams, IndexStore, IndexStoreError, empty_table, remove_stale_temporaries

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class IndexSummary:
    """What a :func:`build_index` run did.

    Attributes
    ----------
    folder : str
    total : int
        Meshes in the dataset.
    computed : int
        Shapes computed in this run (successes and new failures).
    cached : int
        Shapes (and known failures) taken from the existing index.
    indexed : int
        Rows in the shapes table at the end.
    failed : int
        Rows in the failures table at the end.
    removed : int
        Rows dropped because their file left the dataset.
    seconds : float
    failures : tuple of (id, error)
    """

    folder: str
    total: int
    computed: int
    cached: int
    indexed: int
    failed: int
    removed: int
    seconds: float
    failures: tuple[tuple[str, str], ...] = field(default_factory=tuple)

    def as_dict(self) -> dict:
        return {
            "index": self.folder,
            "total": self.total,
            "computed": self.computed,
            "cached": self.cached,
            "indexed": self.indexed,
            "failed": self.failed,
            "removed": self.removed,
            "seconds": self.seconds,
            "failures": [{"id": i, "error": e} for i, e in self.failures],
        }


Compute = Callable[[str, str, dict], dict]


def _worker_death(detail: str) -> str:
    codes = re.search(r"exit codes? of the workers? (?:are|is) \{([^}]*)\}", detail)
    how = f" (exit {codes.group(1)})" if codes else ""
    return (
        f"WorkerDied: worker died while computing this shape{how}: killed, crashed "
        "(segfault) or out of memory; rerun with --jobs 1 to see the crash"
    )


def _local(
    tasks: list[tuple[str, str]], params: dict, jobs: int, compute: Compute
) -> Iterator[dict]:
    """The shapes in this process (``jobs=1``) or in local worker processes."""

    def died(key: str, detail: str) -> dict:
        return {"key": key, "ok": False, "error": _worker_death(detail)}

    work = [(key, (key, path, params)) for key, path in tasks]
    for _, res in process_map(compute, work, jobs, on_death=died):
        yield res


def _configured(compute: Compute, key: str, path: str, params: dict) -> dict:
    """``compute`` on a Dask worker, tuned as the command line's process is (see there)."""
    configure_process()
    return compute(key, path, params)


def _dask(
    tasks: list[tuple[str, str]], params: dict, scheduler, compute: Compute
) -> Iterator[dict]:
    distributed = require("distributed", "distributed", "indexing on a Dask cluster (--scheduler)")
    Client, as_completed = distributed.Client, distributed.as_completed

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        keys = [k for k, _ in tasks]
        paths = [p for _, p in tasks]
        futures = client.map(
            _configured, [compute] * len(tasks), keys, paths, [params] * len(tasks), pure=False
        )
        key_of = {fut.key: k for fut, k in zip(futures, keys, strict=True)}
        try:
            for fut in as_completed(futures):
                try:
                    res = fut.result()
                except Exception as exc:  # KilledWorker: its workers kept dying on this task
                    name = type(exc).__name__
                    if name == "KilledWorker":
                        error = _worker_death(str(exc))
                    else:
                        error = f"{name}: {' '.join(str(exc).split())}"
                    res = {"key": key_of[fut.key], "ok": False, "error": error}
                yield res
        finally:
            client.cancel(futures)
    finally:
        if client is not scheduler:
            client.close()


def _results(tasks, params: dict, jobs: int, scheduler, compute: Compute) -> Iterable[dict]:
    if not tasks:
        return iter(())
    # parallel shapes solve their bundles serially (jobs x cores processes would only
    # oversubscribe the cores); one shape at a time solves its bundles on all cores
    if scheduler is not None:
        return _dask(tasks, {**params, "bundle_workers": 1}, scheduler, compute)
    if jobs != 1:
        return _local(tasks, {**params, "bundle_workers": 1}, jobs, compute)
    return _local(tasks, {**params, "bundle_workers": None}, 1, compute)


def _sync_with_dataset(ds, shapes, spectra, failures, retry_failed):
    """Rows of the existing index that still belong to the dataset, and the shapes to compute.

    Matching is by content hash, so a renamed or relabelled file keeps its computed row.
    """
    by_hash = shapes.dropna(subset=["sha256"]).drop_duplicates("sha256").set_index("sha256")
    # a failure without a hash (file missing or unreadable) is retried on every run
    failed_by_hash = (
        failures.dropna(subset=["sha256"]).drop_duplicates("sha256").set_index("sha256")
    )
    spectra_by_id = dict(tuple(spectra.groupby("shape", sort=False)))
    keep_rows, keep_spectra, keep_fail, todo = [], [], [], []
    for rec in ds.itertuples(index=False):
        if pd.isna(rec.sha256):
            todo.append(rec)
        elif rec.sha256 in by_hash.index:
            old = by_hash.loc[rec.sha256]
            row = old.to_dict()
            row.update(id=rec.id, path=rec.path, label=rec.label, sha256=rec.sha256)
            keep_rows.append(row)
            spec = spectra_by_id.get(old["id"])
            if spec is not None:
                keep_spectra.append(spec.assign(shape=rec.id))
        elif rec.sha256 in failed_by_hash.index and not retry_failed:
            keep_fail.append(
                {
                    "id": rec.id,
                    "path": rec.path,
                    "sha256": rec.sha256,
                    "error": failed_by_hash.loc[rec.sha256, "error"],
                }
            )
        else:
            todo.append(rec)
    shapes2 = pd.DataFrame(keep_rows) if keep_rows else empty_table("shapes")
    spectra2 = (
        pd.concat(keep_spectra, ignore_index=True) if keep_spectra else empty_table("spectra")
    )
    fail2 = pd.DataFrame(keep_fail) if keep_fail else empty_table("failures")
    return shapes2, spectra2, fail2, todo


def _spectra_rows(shape_id: str, spectra: dict) -> pd.DataFrame:
    chis, idx, vals = [], [], []
    for chi, lam in spectra.items():
        chis += [chi] * len(lam)
        idx.append(np.arange(len(lam), dtype=np.int32))
        vals.append(np.asarray(lam, dtype=np.float64))
    return pd.DataFrame(
        {
            "shape": shape_id,
            "chi": chis,
            "i": np.concatenate(idx),
            "eigenvalue": np.concatenate(vals),
        }
    )


def build_index(
    dataset: str | os.PathLike,
    out: str | os.PathLike,
    params: IndexParams | None = None,
    jobs: int = 1,
    scheduler=None,
    batch_size: int = 8,
    flush_seconds: float = 30.0,
    retry_failed: bool = False,
    progress: Callable[[int, int, dict], None] | None = None,
    compute: Compute = compute_shape,
) -> IndexSummary:
    """Index every mesh of a dataset (see the module docstring for caching and resume).

    Parameters
    ----------
    dataset : path-like
        Folder tree or CSV manifest (:func:`retrieval.dataset.load_dataset`).
    out : path-like
        Index folder (created if needed).
    params : IndexParams, optional
        Must equal the parameters of an existing index in ``out``.
    jobs : int
        Shapes computed at the same time in local worker processes (joblib/loky); ``-1`` =
        all cores. With more than one, each shape's bundles are solved serially in its
        worker; with 1, shapes are computed one by one and each shape's bundles are solved
        in parallel on all cores (:func:`descriptors.bundles.solve.solve_bundles`).
    scheduler : str or distributed.Client, optional
        Address of a Dask scheduler (``tcp://host:8786``) or a client; overrides ``jobs``.
        Workers must see the mesh files at the same paths.
    batch_size : int
        Completed shapes between two flushes to disk.
    flush_seconds : float
        Also flush when this long has passed since the last flush.
    retry_failed : bool
        Recompute files recorded as failures.
    progress : callable, optional
        ``progress(done, total, result)`` after each computed shape.
    compute : callable, optional
        The per-shape work function, default :func:`compute_shape`; a replacement must have
        its signature and return contract and be picklable for ``jobs > 1`` or a scheduler
        (a module-level function). Meant for tests (fault injection) and custom pipelines.

    Returns
    -------
    IndexSummary

    Raises
    ------
    IndexLockedError
        Another indexer holds the folder.
    IndexStoreError
        ``out`` holds an index made with other parameters.
    """
    params = params or IndexParams()
    if jobs == 0 or jobs < -1:
        raise ValueError(f"jobs must be a positive number or -1, got {jobs}")
    if batch_size < 1:
        raise ValueError(f"batch_size must be positive, got {batch_size}")
    t0 = time.perf_counter()
    ds = load_dataset(dataset, missing="keep")
    store = IndexStore(out)
    with store.lock():
        for tmp in remove_stale_temporaries(store.folder):
            log.info("removed %s, left by an interrupted writer", tmp)
        if store.exists():
            old = store.params()
            if old != params:
                diff = [
                    f"{k} {v!r} (index) vs {params.as_dict()[k]!r}"
                    for k, v in old.as_dict().items()
                    if params.as_dict()[k] != v
                ]
                raise IndexStoreError(
                    f"{out} was built with other parameters ({'; '.join(diff)}); "
                    "use another --out folder"
                )
            shapes, spectra, failures = store.read()
        else:
            shapes, spectra, failures = (empty_table(n) for n in ("shapes", "spectra", "failures"))
        n_before = len(shapes) + len(failures)
        old_failed_ids = set(failures["id"][failures["sha256"].isna()])
        old_failed_hashes = set(failures["sha256"].dropna())
        shapes, spectra, failures, todo = _sync_with_dataset(
            ds, shapes, spectra, failures, retry_failed
        )
        cached = len(shapes) + len(failures)
        # failures recomputed in this run (hashless, or --retry-failed) did not leave
        retried = sum(
            (pd.isna(rec.sha256) and rec.id in old_failed_ids)
            or (not pd.isna(rec.sha256) and rec.sha256 in old_failed_hashes)
            for rec in todo
        )
        removed = n_before - cached - retried
        dataset_label = str(Path(dataset).resolve())

        def flush(new_rows, new_spectra, new_fail):
            # the in-memory tables change only once the files are written: a flush interrupted
            # by Ctrl-C is simply redone by the final flush, without adding its rows twice
            nonlocal shapes, spectra, failures
            sh, sp, fa = shapes, spectra, failures
            if new_rows:
                sh = pd.concat([sh, pd.DataFrame(new_rows)], ignore_index=True)
            if new_spectra:
                sp = pd.concat([sp, *new_spectra], ignore_index=True)
            if new_fail:
                fa = pd.concat([fa, pd.DataFrame(new_fail)], ignore_index=True)
            # (and should Ctrl-C land between the commit and the caller clearing its lists, the
            # rows come again: keep one of each)
            sh = sh.drop_duplicates("id", keep="last")
            sp = sp.drop_duplicates(["shape", "chi", "i"], keep="last")
            fa = fa.drop_duplicates("id", keep="last")
            # sorted by id so that serial, joblib and Dask runs write identical tables
            sh = sh.sort_values("id", kind="stable").reset_index(drop=True)
            sp = sp.sort_values(["shape", "chi", "i"], kind="stable").reset_index(drop=True)
            fa = fa.sort_values("id", kind="stable").reset_index(drop=True)
            store.write(sh, sp, fa)
            store.write_manifest(params, dataset_label, {"shapes": len(sh), "failures": len(fa)})
            shapes, spectra, failures = sh, sp, fa

        flush([], [], [])  # commit the synchronisation (renames, removals) before computing
        by_key = {rec.id: rec for rec in todo}
        tasks = [(rec.id, rec.path) for rec in todo]
        log.info("%s: %d cached, %d to compute, %d removed", out, cached, len(tasks), removed)
        rows, specs, fails = [], [], []
        last = time.monotonic()
        done = 0
        try:
            for res in _results(tasks, params.as_dict(), jobs, scheduler, compute):
                rec = by_key[res["key"]]
                base = {"id": rec.id, "path": rec.path, "sha256": rec.sha256}
                if res["ok"]:
                    rows.append({**base, "label": rec.label, **res["row"]})
                    specs.append(_spectra_rows(rec.id, res["spectra"]))
                else:
                    fails.append({**base, "error": res["error"]})
                    log.warning("%s: %s", rec.id, res["error"])
                done += 1
                if progress is not None:
                    progress(done, len(tasks), res)
                if len(rows) + len(fails) >= batch_size or time.monotonic() - last > flush_seconds:
                    flush(rows, specs, fails)
                    rows, specs, fails = [], [], []
                    last = time.monotonic()
        finally:  # also on Ctrl-C: keep every completed shape
            if rows or fails:
                flush(rows, specs, fails)
    return IndexSummary(
        folder=str(out),
        total=len(ds),
        computed=done,
        cached=cached,
        indexed=len(shapes),
        failed=len(failures),
        removed=removed,
        seconds=time.perf_counter() - t0,
        failures=tuple(zip(failures["id"], failures["error"], strict=True)),
    )
