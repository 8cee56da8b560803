"""Benchmarks of bundledna against LaPy 1.7 (``python -m experiments.bench``, ``make bench``).

Every timed run is a fresh subprocess (:mod:`experiments.bench.worker`) with
``OPENBLAS_NUM_THREADS=1``; its whole-process wall time and peak RSS come from ``os.wait4``
and the worker's own VmHWM, the same way for both tools. Results: ``bench/results.json``,
``bench/results.md`` and PNG plots in ``bench/``.

:mod:`~experiments.bench.run` drives the whole benchmark, :mod:`~experiments.bench.targets`
the eigensolver targets (also alone), :mod:`~experiments.bench.studies` the other parts;
:mod:`~experiments.bench.runner` times one task, :mod:`~experiments.bench.meshes` makes the
meshes, :mod:`~experiments.bench.figures` writes the tables and plots, and
:mod:`~experiments.bench.phases` times reading and preparing in one process.
"""
